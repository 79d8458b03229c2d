// Spheroid x^2/a^2 + y^2/a^2 + z^2/b^2 = 1 in the body frame, aspect ratio alpha = a/b: prolate
// for alpha < 1 (b the long semi-axis), a sphere at 1, oblate for alpha > 1 (b the short one).
// Body z is the symmetry axis u in both cases (docs/PHYSICS.md section 2).
//
// Everything a grain's shape contributes to the engine and the analysis: volume, area, inertia,
// the shape matrix Q = R diag(a^2, a^2, b^2) R^T and its inverse M, horizontal slab volumes,
// projected areas, support points and bounding volumes. A spheroid's matrices are
// a^2 I + (b^2 - a^2) u u^T, so every function here works from the symmetry axis u alone.
#pragma once

#include <algorithm>
#include <cmath>

#include "sedpack/geometry/types.hpp"

namespace sedpack {

struct Spheroid {
  double a = 1.0;  ///< equatorial semi-axis [m]
  double b = 1.0;  ///< polar semi-axis, along the symmetry axis [m]

  /// Grain with the volume of a sphere of radius r_v and aspect ratio alpha = a/b > 0.
  [[nodiscard]] static Spheroid from_equivalent_radius(double r_v, double alpha) {
    return {r_v * std::cbrt(alpha), r_v / std::cbrt(alpha * alpha)};
  }

  [[nodiscard]] double aspect_ratio() const { return a / b; }
  [[nodiscard]] double volume() const { return 4.0 / 3.0 * kPi * a * a * b; }
  /// Radius of the sphere of equal volume.
  [[nodiscard]] double equivalent_radius() const { return std::cbrt(a * a * b); }
  /// Closed-form surface area (4 pi a^2 for a sphere; prolate and oblate formulas otherwise).
  [[nodiscard]] double surface_area() const;
  /// Sphericity phi = pi d_v^2 / surface area.
  [[nodiscard]] double sphericity() const;
  /// Body-frame principal moments (I_perp, I_perp, I_par) for a grain of mass m.
  [[nodiscard]] Vec3 body_inertia(double mass) const {
    const double ip = mass * (a * a + b * b) / 5.0;
    return {ip, ip, 2.0 * mass * a * a / 5.0};
  }
  [[nodiscard]] bool is_oblate() const { return a > b; }
  /// Radius of the bounding sphere about the centre (the largest semi-axis).
  [[nodiscard]] double bounding_radius() const { return std::max(a, b); }
  /// Radius of the largest ball about the centre inside the grain (the smallest semi-axis).
  [[nodiscard]] double inscribed_radius() const { return std::min(a, b); }
  /// Bounding capsule: the segment c +- capsule_half_length() u swept by a ball of radius
  /// capsule_radius(). For a prolate grain it is exact (the segment c +- (b - a) u, radius a:
  /// every point of the spheroid is within a of it); for a sphere and an oblate grain it is the
  /// bounding sphere (half-length 0, radius a), which the pair search tightens with the slab
  /// |u . (x - c)| <= b (neighbor/pair_list.hpp).
  [[nodiscard]] double capsule_half_length() const { return std::max(b - a, 0.0); }
  [[nodiscard]] double capsule_radius() const { return a; }
  /// Largest distance between the centre and the line of a surface normal: |b - a| (the lever
  /// arm of a normal contact force; for an ellipse of semi-axes p >= q it is p - q).
  [[nodiscard]] double normal_lever() const { return std::fabs(b - a); }

  /// Q = a^2 I + (b^2 - a^2) u u^T.
  [[nodiscard]] Mat3 shape_matrix(const Vec3& u) const {
    return a * a * Mat3::Identity() + (b * b - a * a) * (u * u.transpose());
  }
  /// M = Q^-1 = I / a^2 + (1/b^2 - 1/a^2) u u^T.
  [[nodiscard]] Mat3 inverse_shape_matrix(const Vec3& u) const {
    return Mat3::Identity() / (a * a) + (1.0 / (b * b) - 1.0 / (a * a)) * (u * u.transpose());
  }
  /// d^T Q d for any vector d (the squared support distance along unit d).
  [[nodiscard]] double quad_Q(const Vec3& u, const Vec3& d) const {
    const double ud = u.dot(d);
    return a * a * d.squaredNorm() + (b * b - a * a) * ud * ud;
  }
  /// d^T M d.
  [[nodiscard]] double quad_M(const Vec3& u, const Vec3& d) const {
    const double ud = u.dot(d);
    return d.squaredNorm() / (a * a) + (1.0 / (b * b) - 1.0 / (a * a)) * ud * ud;
  }
  /// Q d.
  [[nodiscard]] Vec3 apply_Q(const Vec3& u, const Vec3& d) const {
    return a * a * d + (b * b - a * a) * u.dot(d) * u;
  }
  /// M d.
  [[nodiscard]] Vec3 apply_M(const Vec3& u, const Vec3& d) const {
    return d / (a * a) + (1.0 / (b * b) - 1.0 / (a * a)) * u.dot(d) * u;
  }

  /// Half-height H = sqrt(Q_33): the grain spans [c_z - H, c_z + H].
  [[nodiscard]] double half_height(const Vec3& u) const {
    return std::sqrt(a * a + (b * b - a * a) * u.z() * u.z());
  }
  /// Exact volume between the horizontal planes z_lo < z_hi for a grain centred at height cz.
  /// The horizontal section at height t from the centre has area (pi a^2 b / H)(1 - t^2/H^2).
  [[nodiscard]] double slab_volume(const Vec3& u, double cz, double z_lo, double z_hi) const;

  /// Area of the grain's shadow on a plane normal to the unit direction n: pi a a b sqrt(n^T M n).
  [[nodiscard]] double projected_area(const Vec3& u, const Vec3& n) const {
    return kPi * a * a * b * std::sqrt(quad_M(u, n));
  }
  /// Point of the surface furthest along d (d need not be unit): c + Q d / sqrt(d^T Q d).
  [[nodiscard]] Vec3 support_point(const Vec3& c, const Vec3& u, const Vec3& d) const {
    return c + apply_Q(u, d) / std::sqrt(quad_Q(u, d));
  }
  /// Inside-or-on test: (p - c)^T M (p - c) <= 1.
  [[nodiscard]] bool contains(const Vec3& c, const Vec3& u, const Vec3& p) const {
    return quad_M(u, p - c) <= 1.0;
  }
};

/// Uniform random rotation from four standard normal deviates (normalised Gaussian quaternion).
[[nodiscard]] inline Quat quaternion_from_gaussians(double g0, double g1, double g2, double g3) {
  Quat q(g0, g1, g2, g3);
  const double n = q.norm();
  if (!(n > 1e-300)) {
    return Quat::Identity();
  }
  q.coeffs() /= n;
  return q;
}

/// Quaternion whose long axis (body z) points along the unit vector u (minimal rotation from e_z).
[[nodiscard]] Quat quaternion_with_axis(const Vec3& u);

}  // namespace sedpack
