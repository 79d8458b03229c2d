// The grain shape as a compile-time policy of the engine (ARCHITECTURE.md, "Adding a grain
// shape"): what the step asks of a grain's shape, in one place, chosen once per run as the
// Engine's Shape template argument. The engine never calls a shape's geometry directly; it asks
// its Shape for:
//
// - `Oriented`: the per-grain form the narrow phase reads, rebuilt every step from the grain's
//   centre and orientation (`body` once, then `place` with the orientation q and its tracked
//   axis);
// - `tracked_axis(q)`: the body axis whose turning the pair list's staleness test and the
//   separation certificates bound (neighbor/pair_list.hpp, `grain_motion`);
// - `contact(A, B, lambda, settings)`: the narrow phase of one pair (docs/PHYSICS.md section 3),
//   warm-started from the pair's last lambda;
// - `contact_two(...)`: two pairs at once, each result that of `contact` bit for bit (a shape
//   without a vector path calls `contact` twice);
// - `floor(o, z)`: the contact with the floor plane (docs/PHYSICS.md section 4);
// - `floor_reach(s)`: a height above the floor beyond which the grain's centre cannot touch it;
// - `geometry(g, k)`: grain k's shape as its geometry type (volume, equivalent radius, bounds,
//   drag shape);
// - `drag_beta(closure, rel, s, o, ds, eps)`: the drag coefficient of the grain at relative
//   velocity rel (fluid/drag_closure.hpp), from its projected area normal to rel;
// - `kSeparationCertificates`: whether the pair loop may skip a pair by its separation
//   certificate, which bounds a grain's motion by its centre and tracked axis (PairShapes).
//
// The bounding sphere, capsule and inscribed radius of a grain (PairShapes), and its inertia
// (Grains::inertia) are set from the grain state.
//
// Two policies: SpheroidShape (a run of spheroids; the prolate fast path) and EllipsoidShape
// (triaxial grains, Grains::c; the 3x3 solver, no separation certificates), which a run takes for
// a state that holds a triaxial grain (EllipsoidEngine, engine/factory.hpp; particles.shape =
// "ellipsoid", docs/CONFIG.md).
#pragma once

#include <concepts>
#include <string_view>

#include "sedpack/contact/floor.hpp"
#include "sedpack/contact/oriented.hpp"
#include "sedpack/contact/perram_wertheim.hpp"
#include "sedpack/contact/perram_wertheim_3x3.hpp"
#include "sedpack/contact/perram_wertheim_x2.hpp"
#include "sedpack/fluid/drag_closure.hpp"
#include "sedpack/geometry/ellipsoid.hpp"
#include "sedpack/geometry/forced_inline.hpp"
#include "sedpack/geometry/spheroid.hpp"
#include "sedpack/state/grains.hpp"

namespace sedpack {

/// Two pairs' narrow-phase results.
struct ContactPair {
  PWContact c[2];
};

template <class S>
concept ShapePolicy = requires(const typename S::Geometry& s, const typename S::Oriented& A,
                               typename S::Oriented& o, const Vec3& x, const Vec3& axis,
                               const Quat& q, double lambda, const PWSettings& pw, const Grains& g,
                               std::size_t k, const DragClosure& closure, const DragShape& ds) {
  typename S::Geometry;
  typename S::Oriented;
  { S::kName } -> std::convertible_to<std::string_view>;
  { S::body(s) } -> std::same_as<typename S::Oriented>;
  { S::tracked_axis(q) } -> std::same_as<Vec3>;
  { S::place(o, A, x, q, axis) } -> std::same_as<void>;
  { S::contact(A, A, lambda, pw) } -> std::same_as<PWContact>;
  { S::contact_two(A, A, lambda, A, A, lambda, pw) } -> std::same_as<ContactPair>;
  { S::floor(A, lambda) } -> std::same_as<FloorContact>;
  { S::floor_reach(s) } -> std::convertible_to<double>;
  { S::geometry(g, k) } -> std::convertible_to<const typename S::Geometry&>;
  { S::drag_beta(closure, x, s, A, ds, lambda) } -> std::same_as<double>;
  { S::kSeparationCertificates } -> std::convertible_to<bool>;
};

/// Spheroids (prolate a < b, oblate a > b, spheres): Q = a^2 I + (b^2 - a^2) u u^T, the
/// Perram-Wertheim solver on 2x2 scalar algebra (contact/perram_wertheim.hpp) with its two-lane
/// twin (contact/perram_wertheim_x2.hpp), the symmetry axis u = body z as the tracked axis.
struct SpheroidShape {
  using Geometry = Spheroid;
  using Oriented = OrientedSpheroid;
  static constexpr std::string_view kName = "spheroid";
  static constexpr bool kSeparationCertificates = true;

  [[nodiscard]] static const Spheroid& geometry(const Grains& g, std::size_t k) {
    return g.shape[k];
  }
  /// The shape scalars of s, centred at the origin with its axis along z.
  [[nodiscard]] static Oriented body(const Spheroid& s) {
    return OrientedSpheroid(s, Vec3::Zero(), Vec3::UnitZ());
  }
  /// The symmetry axis of orientation q.
  [[nodiscard]] static Vec3 tracked_axis(const Quat& q) { return long_axis(q); }
  /// o = the grain of shape scalars `body` at centre x with symmetry axis `axis` (the tracked
  /// axis of its orientation q, which is all a spheroid needs of q).
  SEDPACK_ALWAYS_INLINE static void place(Oriented& o, const Oriented& body_scalars, const Vec3& x,
                                          const Quat& q, const Vec3& axis) {
    (void)q;
    o = body_scalars;
    o.c = x;
    o.u = axis;
  }
  SEDPACK_ALWAYS_INLINE static PWContact contact(const Oriented& A, const Oriented& B,
                                                 double lambda, const PWSettings& pw) {
    return perram_wertheim(A, B, lambda, pw);
  }
  /// The two-lane solver; a lane it does not finish takes the scalar solver.
  SEDPACK_ALWAYS_INLINE static ContactPair contact_two(const Oriented& A0, const Oriented& B0,
                                                       double lambda0, const Oriented& A1,
                                                       const Oriented& B1, double lambda1,
                                                       const PWSettings& pw) {
    const PWPair two = perram_wertheim_x2(A0, B0, lambda0, A1, B1, lambda1);
    return {{two.done[0] ? two.c[0] : contact(A0, B0, lambda0, pw),
             two.done[1] ? two.c[1] : contact(A1, B1, lambda1, pw)}};
  }
  SEDPACK_ALWAYS_INLINE static FloorContact floor(const Oriented& o, double z_floor) {
    return floor_contact(o, z_floor);
  }
  /// A centre 2 max(a, b) or more above the floor cannot touch it (its lowest point is at most
  /// max(a, b) below the centre).
  [[nodiscard]] static double floor_reach(const Spheroid& s) { return 2.0 * s.bounding_radius(); }
  SEDPACK_ALWAYS_INLINE static double drag_beta(const DragClosure& closure, const Vec3& rel,
                                                const Spheroid& s, const Oriented& o,
                                                const DragShape& ds, double eps) {
    return closure.beta(rel, s, o.u, ds, eps);
  }
};

static_assert(ShapePolicy<SpheroidShape>);

/// Triaxial ellipsoids (semi-axes ax, ay, az along body x, y, z; docs/PHYSICS.md, "Triaxial
/// ellipsoids"): Q = R diag(ax^2, ay^2, az^2) R^T, the 3x3 Perram-Wertheim solver
/// (contact/perram_wertheim_3x3.hpp), body z as the tracked axis. No vector path: contact_two is
/// two scalar solves.
struct EllipsoidShape {
  using Geometry = Ellipsoid;
  using Oriented = OrientedEllipsoid;
  static constexpr std::string_view kName = "ellipsoid";
  /// Off: a triaxial grain's twist about its tracked axis moves its surface, which the motion
  /// bound of the certificates (centre and tracked axis only) does not see.
  static constexpr bool kSeparationCertificates = false;

  [[nodiscard]] static Ellipsoid geometry(const Grains& g, std::size_t k) { return g.ellipsoid(k); }
  /// Q and M of e in its body frame (R = I), centred at the origin.
  [[nodiscard]] static Oriented body(const Ellipsoid& e) {
    return OrientedEllipsoid(e, Vec3::Zero(), Mat3::Identity());
  }
  [[nodiscard]] static Vec3 tracked_axis(const Quat& q) { return long_axis(q); }
  /// o = the body form rotated by q (Q = R Q_body R^T, M likewise) and centred at x.
  SEDPACK_ALWAYS_INLINE static void place(Oriented& o, const Oriented& body_form, const Vec3& x,
                                          const Quat& q, const Vec3& axis) {
    (void)axis;
    const Mat3 R = q.toRotationMatrix();
    o.c = x;
    o.Q = R * body_form.Q * R.transpose();
    o.M = R * body_form.M * R.transpose();
  }
  SEDPACK_ALWAYS_INLINE static PWContact contact(const Oriented& A, const Oriented& B,
                                                 double lambda, const PWSettings& pw) {
    return perram_wertheim_3x3(A, B, lambda, pw);
  }
  SEDPACK_ALWAYS_INLINE static ContactPair contact_two(const Oriented& A0, const Oriented& B0,
                                                       double lambda0, const Oriented& A1,
                                                       const Oriented& B1, double lambda1,
                                                       const PWSettings& pw) {
    return {{contact(A0, B0, lambda0, pw), contact(A1, B1, lambda1, pw)}};
  }
  /// The floor plane's contact by the support function, as for a spheroid (contact/floor.hpp):
  /// half-height H = sqrt(e_z^T Q e_z), overlap H - (c_z - z_floor), lowest point c - Q e_z / H.
  SEDPACK_ALWAYS_INLINE static FloorContact floor(const Oriented& o, double z_floor) {
    FloorContact out;
    const Vec3 Qez = o.Q.col(2);
    const double H = std::sqrt(Qez.z());
    out.overlap = H - (o.c.z() - z_floor);
    out.touching = out.overlap > 0.0;
    out.point = o.c - Qez / H;
    return out;
  }
  /// A centre 2 max(ax, ay, az) or more above the floor cannot touch it.
  [[nodiscard]] static double floor_reach(const Ellipsoid& e) { return 2.0 * e.bounding_radius(); }
  /// The projected area normal to the unit d is pi ax ay az sqrt(d^T M d).
  SEDPACK_ALWAYS_INLINE static double drag_beta(const DragClosure& closure, const Vec3& rel,
                                                const Ellipsoid& e, const Oriented& o,
                                                const DragShape& ds, double eps) {
    const double speed = rel.norm();
    const Vec3 dir = speed > 0.0 ? Vec3(rel / speed) : Vec3(Vec3::UnitZ());
    const double aperp = kPi * e.ax * e.ay * e.az * std::sqrt(dir.dot(o.M * dir));
    return closure.beta_at(speed, aperp, ds, eps);
  }
};

static_assert(ShapePolicy<EllipsoidShape>);

}  // namespace sedpack
