// Broad phase: a cell list on bounding spheres builds a half Verlet list (pairs i < j whose
// bounding spheres are within `skin` of each other, minimum image in x and y). The list is
// rebuilt when any grain has moved more than skin/2 since the last build; bounding spheres are
// rotation invariant, so rotation never invalidates it.
//
// The pair list also owns the per-pair contact history (PW warm-start lambda and the tangential
// spring), kept in flat arrays parallel to the pairs and carried across rebuilds by a merge of
// the two sorted lists. Each grain's incident pairs, in increasing pair order, are what the force
// gather sums over: a fixed order, so forces are bitwise independent of the thread count.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "sedpack/contact/periodic.hpp"
#include "sedpack/state/grains.hpp"

namespace sedpack {

/// Candidate pairs (i < j, sorted) whose bounding spheres of radius `radius[k]` are closer than
/// `skin`. Pairs of two fixed grains are left out. Cell-list search, parallel, thread-count
/// independent output.
std::vector<std::pair<std::int32_t, std::int32_t>> cell_list_pairs(const Grains& g,
                                                                   const PeriodicXY& box,
                                                                   std::span<const double> radius,
                                                                   double skin);

/// The O(N^2) reference for cell_list_pairs (same contract); tests compare the two.
std::vector<std::pair<std::int32_t, std::int32_t>> brute_force_pairs(const Grains& g,
                                                                     const PeriodicXY& box,
                                                                     std::span<const double> radius,
                                                                     double skin);

class PairList {
 public:
  // --- pairs, sorted by (i, j) ---
  std::vector<std::int32_t> i, j;
  // --- history, one entry per pair ---
  std::vector<double> lambda;  ///< last PW maximiser, <= 0 when none (cold start)
  std::vector<Vec3> spring;    ///< tangential spring xi_t [m], zero when not in contact
  // --- incidence: pairs of grain g are incident[offset[g] .. offset[g+1]) ---
  std::vector<std::int32_t> offset, incident;
  // --- rebuild bookkeeping ---
  std::vector<Vec3> x_ref;  ///< positions at the last build
  std::int64_t builds = 0;

  [[nodiscard]] std::size_t size() const { return i.size(); }
  /// True when some grain moved more than skin/2 since the last build (or there was none).
  [[nodiscard]] bool stale(const Grains& g, const PeriodicXY& box, double skin) const;
  /// Rebuilds the list, keeping the history of pairs present before and after.
  void rebuild(const Grains& g, const PeriodicXY& box, std::span<const double> radius, double skin);
  /// Rebuilds incidence arrays from i and j (after loading a checkpoint).
  void build_incidence(std::size_t n_grains);
};

}  // namespace sedpack
