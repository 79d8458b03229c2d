// A grain's shape as the contact solver sees it: centre, symmetry axis, and the two scalars that
// make up Q = a2 I + k u u^T (and M = Q^-1 = ia2 I + km u u^T). Built once per grain per step.
#pragma once

#include "sedpack/geometry/spheroid.hpp"

namespace sedpack {

struct OrientedSpheroid {
  Vec3 c = Vec3::Zero();   ///< centre [m]
  Vec3 u = Vec3::UnitZ();  ///< unit symmetry axis (body z)
  double a2 = 1.0;         ///< a^2
  double k = 0.0;          ///< b^2 - a^2 (> 0 prolate, < 0 oblate)
  double ia2 = 1.0;        ///< 1 / a^2
  double km = 0.0;         ///< 1/b^2 - 1/a^2 (< 0 prolate, > 0 oblate)

  OrientedSpheroid() = default;
  OrientedSpheroid(const Spheroid& s, const Vec3& centre, const Vec3& axis)
      : c(centre),
        u(axis),
        a2(s.a * s.a),
        k(s.b * s.b - s.a * s.a),
        ia2(1.0 / (s.a * s.a)),
        km(1.0 / (s.b * s.b) - 1.0 / (s.a * s.a)) {}

  [[nodiscard]] Vec3 Q(const Vec3& d) const { return a2 * d + k * u.dot(d) * u; }
  [[nodiscard]] Vec3 M(const Vec3& d) const { return ia2 * d + km * u.dot(d) * u; }
  [[nodiscard]] double qQ(const Vec3& d) const {
    const double ud = u.dot(d);
    return a2 * d.squaredNorm() + k * ud * ud;
  }
  [[nodiscard]] double qM(const Vec3& d) const {
    const double ud = u.dot(d);
    return ia2 * d.squaredNorm() + km * ud * ud;
  }
};

}  // namespace sedpack
