// A triaxial ellipsoid: semi-axes ax, ay, az along the body x, y and z axes (docs/PHYSICS.md,
// "Triaxial ellipsoids"). Its orientation is a rotation matrix R whose columns are the body axes
// in the lab frame, so Q = R diag(ax^2, ay^2, az^2) R^T and the surface is
// (p - c)^T Q^-1 (p - c) = 1. A spheroid is the case ax = ay (= a, az = b the symmetry axis).
//
// The geometry here is the triaxial shape's: volume, inertia, bounding and inscribed radii, the
// surface area (Carlson's symmetric elliptic integrals), sphericity, the projected area, the
// support function, the slab volume and the ray intersection. The contact function of two of
// them is contact/perram_wertheim_3x3.hpp.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <optional>

#include "sedpack/geometry/types.hpp"

namespace sedpack {

/// Carlson's symmetric elliptic integral of the first kind,
/// R_F(x, y, z) = 1/2 int_0^inf dt / sqrt((t + x)(t + y)(t + z)); x, y, z >= 0, at most one 0.
[[nodiscard]] double carlson_rf(double x, double y, double z);
/// Carlson's symmetric elliptic integral of the second kind,
/// R_D(x, y, z) = 3/2 int_0^inf dt / ((t + z) sqrt((t + x)(t + y)(t + z))); x, y >= 0 (at most
/// one 0), z > 0.
[[nodiscard]] double carlson_rd(double x, double y, double z);

struct Ellipsoid {
  double ax = 1.0;  ///< semi-axis along body x [m]
  double ay = 1.0;  ///< semi-axis along body y [m]
  double az = 1.0;  ///< semi-axis along body z [m]

  /// The ellipsoid with semi-axes proportional to `ratios` (x, y, z; each > 0) and the volume of
  /// a sphere of radius r_v: ax ay az = r_v^3.
  [[nodiscard]] static Ellipsoid from_equivalent_radius(double r_v,
                                                        const std::array<double, 3>& ratios) {
    const double s = r_v / std::cbrt(ratios[0] * ratios[1] * ratios[2]);
    return {s * ratios[0], s * ratios[1], s * ratios[2]};
  }

  [[nodiscard]] Vec3 semi_axes() const { return {ax, ay, az}; }
  [[nodiscard]] double volume() const { return 4.0 / 3.0 * kPi * ax * ay * az; }
  [[nodiscard]] double equivalent_radius() const { return std::cbrt(ax * ay * az); }
  /// Body-frame principal moments for a grain of mass m: m (ay^2 + az^2) / 5, ...
  [[nodiscard]] Vec3 body_inertia(double mass) const {
    return {mass * (ay * ay + az * az) / 5.0, mass * (ax * ax + az * az) / 5.0,
            mass * (ax * ax + ay * ay) / 5.0};
  }
  /// Radius of the bounding sphere about the centre (the largest semi-axis).
  [[nodiscard]] double bounding_radius() const { return std::max({ax, ay, az}); }
  /// Radius of the largest ball about the centre inside the grain (the smallest semi-axis).
  [[nodiscard]] double inscribed_radius() const { return std::min({ax, ay, az}); }
  /// Surface area: for semi-axes p >= q >= s, 2 pi s^2 + 2 pi p q (E(phi, k) sin^2 phi +
  /// F(phi, k) cos^2 phi) / sin phi with cos phi = s / p and k^2 = p^2 (q^2 - s^2) /
  /// (q^2 (p^2 - s^2)), the incomplete elliptic integrals from Carlson's R_F and R_D; 4 pi p^2
  /// for a sphere.
  [[nodiscard]] double surface_area() const;
  /// Sphericity phi = pi d_v^2 / surface area.
  [[nodiscard]] double sphericity() const;

  /// Q = R diag(ax^2, ay^2, az^2) R^T; R's columns are the body axes in the lab frame.
  [[nodiscard]] Mat3 shape_matrix(const Mat3& R) const {
    return R * semi_axes().cwiseAbs2().asDiagonal() * R.transpose();
  }
  /// M = Q^-1 = R diag(1/ax^2, 1/ay^2, 1/az^2) R^T.
  [[nodiscard]] Mat3 inverse_shape_matrix(const Mat3& R) const {
    return R * semi_axes().cwiseAbs2().cwiseInverse().asDiagonal() * R.transpose();
  }
  /// sqrt(d^T Q d) for a unit d: the distance from the centre to the support plane normal to d
  /// (half the grain's extent along d).
  [[nodiscard]] double support_distance(const Mat3& R, const Vec3& d) const {
    const Vec3 b = R.transpose() * d;
    return std::sqrt(ax * ax * b.x() * b.x() + ay * ay * b.y() * b.y() + az * az * b.z() * b.z());
  }
  /// Point of the surface furthest along d (d need not be unit): c + Q d / sqrt(d^T Q d).
  [[nodiscard]] Vec3 support_point(const Vec3& c, const Mat3& R, const Vec3& d) const {
    const Vec3 Qd = shape_matrix(R) * d;
    return c + Qd / std::sqrt(d.dot(Qd));
  }
  /// Half-height H = sqrt(Q_33): the grain spans [c_z - H, c_z + H].
  [[nodiscard]] double half_height(const Mat3& R) const {
    return support_distance(R, Vec3::UnitZ());
  }
  /// Exact volume between the horizontal planes z_lo < z_hi for a grain centred at height cz.
  /// Sections normal to any direction are similar ellipses: the one at height t from the centre
  /// has area (3 V / 4 H)(1 - t^2 / H^2).
  [[nodiscard]] double slab_volume(const Mat3& R, double cz, double z_lo, double z_hi) const;
  /// Area of the grain's shadow on a plane normal to the unit direction n:
  /// pi sqrt(ay^2 az^2 n_x^2 + ax^2 az^2 n_y^2 + ax^2 ay^2 n_z^2), n in the body frame
  /// (= pi ax ay az sqrt(n^T M n)).
  [[nodiscard]] double projected_area(const Mat3& R, const Vec3& n) const {
    const Vec3 b = R.transpose() * n;
    return kPi * std::sqrt(ay * ay * az * az * b.x() * b.x() + ax * ax * az * az * b.y() * b.y() +
                           ax * ax * ay * ay * b.z() * b.z());
  }
  /// Inside-or-on test: (p - c)^T M (p - c) <= 1.
  [[nodiscard]] bool contains(const Vec3& c, const Mat3& R, const Vec3& p) const {
    const Vec3 b = R.transpose() * (p - c);
    const double s =
        (b.x() / ax) * (b.x() / ax) + (b.y() / ay) * (b.y() / ay) + (b.z() / az) * (b.z() / az);
    return s <= 1.0;
  }
  /// The smallest t >= 0 at which the ray o + t d (d unit) enters the grain, or nullopt when it
  /// misses (a ray starting inside returns 0).
  [[nodiscard]] std::optional<double> ray_entry(const Vec3& c, const Mat3& R, const Vec3& o,
                                                const Vec3& d) const;
};

}  // namespace sedpack
