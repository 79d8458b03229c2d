// Broad phase: a cell list on bounding spheres finds the pairs i < j whose bounding spheres are
// within `skin` of each other (minimum image in x and y); of those, the half Verlet list keeps
// the pairs whose bounding capsules (contact/capsule.hpp) are within `skin` too. For spheres the
// capsule is the bounding sphere, so the second test changes nothing; for prolate grains it
// halves the list (the bounding sphere of a long grain is mostly empty).
//
// The list is rebuilt when some grain's capsule may have moved by more than skin/2 since the
// last build: every point of the segment c + s h u (|s| <= 1) moves by at most
// |x - x_ref| + h |u - u_ref|, so while that bound stays below skin/2 for every grain, two
// capsules further apart than skin at the build cannot have come to overlap, and neither can the
// grains inside them. For spheres (h = 0) this is the plain displacement test.
//
// The pair list also owns the per-pair contact history (PW warm-start lambda and the tangential
// spring), kept in flat arrays parallel to the pairs and carried across rebuilds by a merge of
// the two sorted lists. Each grain's incident pairs, in increasing pair order, are what the force
// gather sums over: a fixed order, so forces are bitwise independent of the thread count.
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include "sedpack/contact/periodic.hpp"
#include "sedpack/state/grains.hpp"

namespace sedpack {

/// What the pair search needs of each grain's shape, one entry per grain [m]: the bounding-sphere
/// radius (cell size and first test), the bounding capsule (half-length h of its segment along
/// the symmetry axis, 0 for a sphere and an oblate grain, and its radius), the inscribed radius
/// (separation certificates), the turning lever of the staleness test (h for a prolate grain, 0
/// for a sphere, the bounding radius for an oblate grain, whose slab test depends on its axis)
/// and the semi-axes a (equatorial) and b (along the axis) for the oblate slab test. A triaxial
/// grain (Grains::c) is its bounding sphere here: half-length 0, turning lever 0, both semi-axes
/// the bounding radius. The separation certificates (GrainMotion::body) do not hold for it, since
/// its twist about the tracked axis moves its surface: the engine's EllipsoidShape runs without
/// them.
/// The turning lever of grain_motion's staleness test for one shape (PairShapes::turn_lever).
[[nodiscard]] inline double turn_lever(const Spheroid& s) {
  return s.is_oblate() ? s.bounding_radius() : s.capsule_half_length();
}

struct PairShapes {
  std::vector<double> radius, half_length, cap_radius, inner_radius, turn_lever, equatorial, axial;
  PairShapes() = default;
  explicit PairShapes(const Grains& g);
};

/// Candidate pairs (i < j, sorted) whose bounding spheres are closer than `skin` and whose
/// bounding capsules (axes long_axis(g.q)) are closer than `skin` as well; when a grain is oblate,
/// also its slab |u . (x - c)| <= b and the other grain's extent along u (slab_apart in
/// contact/capsule.hpp) must be closer than `skin`. Pairs of two fixed
/// grains are left out. Cell-list search, parallel, thread-count independent output.
std::vector<std::pair<std::int32_t, std::int32_t>> cell_list_pairs(const Grains& g,
                                                                   const PeriodicXY& box,
                                                                   const PairShapes& shapes,
                                                                   double skin);

/// The O(N^2) reference for cell_list_pairs (same contract); tests compare the two.
std::vector<std::pair<std::int32_t, std::int32_t>> brute_force_pairs(const Grains& g,
                                                                     const PeriodicXY& box,
                                                                     const PairShapes& shapes,
                                                                     double skin);

/// How far grain k may have moved since the list's build, from its minimum-image displacement
/// dx and the change of its symmetry axis u - u_ref: `stale` when its bounding volume may have
/// left the skin, |dx| + h |du| > skin / 2 with h the turning lever (PairShapes::turn_lever; see
/// the file comment; for h = 0, a sphere, exactly |dx|^2 > skin^2 / 4), and `body`, a bound on
/// how far any point of the spheroid itself has moved: |dx| + b |du| (b the bounding radius; a
/// point at distance rho <= b from the centre moves by at most rho |du| when the axis turns from
/// u_ref to u, the twist about u leaving the body unchanged), and |dx| for a sphere (h = 0),
/// which turning leaves unchanged.
struct GrainMotion {
  bool stale = false;
  double body = 0.0;  ///< [m]
};
[[nodiscard]] inline GrainMotion grain_motion(const Vec3& dx, const Vec3& u, const Vec3& u_ref,
                                              double h, double b, double skin) {
  const double dx2 = dx.squaredNorm();
  const double dxn = std::sqrt(dx2);
  if (h == 0.0) return {dx2 > 0.25 * skin * skin, dxn};
  const double dun = (u - u_ref).norm();
  return {dxn + h * dun > 0.5 * skin, dxn + b * dun};
}

class PairList {
 public:
  // --- pairs, sorted by (i, j) ---
  std::vector<std::int32_t> i, j;
  // --- history, one entry per pair ---
  std::vector<double> lambda;  ///< last PW maximiser, <= 0 when none (cold start)
  std::vector<Vec3> spring;    ///< tangential spring xi_t [m], zero when not in contact
  /// A separation certificate: a lower bound on the gap between the two grains' surfaces in the
  /// configuration of the last build (x_ref, u_ref) [m], or -1 when there is none. While the
  /// grains' GrainMotion::body bounds add up to less, the pair cannot touch (the engine then skips
  /// its PW solve). Every rebuild clears it (the reference changes).
  std::vector<double> gap;
  // --- incidence: pairs of grain g are incident[offset[g] .. offset[g+1]) ---
  std::vector<std::int32_t> offset, incident;
  // --- rebuild bookkeeping ---
  std::vector<Vec3> x_ref;  ///< positions at the last build
  std::vector<Vec3> u_ref;  ///< long axes at the last build
  std::int64_t builds = 0;

  [[nodiscard]] std::size_t size() const { return i.size(); }
  /// True when some grain's capsule may have moved by more than skin/2 since the last build
  /// (grain_motion), or there was no build.
  [[nodiscard]] bool stale(const Grains& g, const PeriodicXY& box, const PairShapes& shapes,
                           double skin) const;
  /// Rebuilds the list, keeping the history of pairs present before and after.
  void rebuild(const Grains& g, const PeriodicXY& box, const PairShapes& shapes, double skin);
  /// Rebuilds incidence arrays from i and j (after loading a checkpoint).
  void build_incidence(std::size_t n_grains);
};

}  // namespace sedpack
