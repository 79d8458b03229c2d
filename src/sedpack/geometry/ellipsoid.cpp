// Triaxial ellipsoid geometry (see ellipsoid.hpp).
#include "sedpack/geometry/ellipsoid.hpp"

namespace sedpack {

// Both integrals by Carlson's duplication theorem (B. C. Carlson, Numer. Algorithms 10 (1995)
// 13): each step replaces (x, y, z) by ((x + l) / 4, ...), l = sqrt(x y) + sqrt(y z) + sqrt(z x),
// which leaves R_F unchanged and moves the three arguments together; once their relative spread
// from the mean A is below 1e-4 the fifth-order series in the deviations X = 1 - x / A, ... is
// exact to rounding (its first neglected term is of order 1e-4^6).
double carlson_rf(double x, double y, double z) {
  for (int it = 0; it < 100; ++it) {
    const double A = (x + y + z) / 3.0;
    const double X = 1.0 - x / A, Y = 1.0 - y / A, Z = 1.0 - z / A;
    if (std::max({std::fabs(X), std::fabs(Y), std::fabs(Z)}) < 1e-4) {
      const double e2 = X * Y - Z * Z;
      const double e3 = X * Y * Z;
      return (1.0 - e2 / 10.0 + e3 / 14.0 + e2 * e2 / 24.0 - 3.0 * e2 * e3 / 44.0) / std::sqrt(A);
    }
    const double sx = std::sqrt(x), sy = std::sqrt(y), sz = std::sqrt(z);
    const double l = sx * sy + sy * sz + sz * sx;
    x = 0.25 * (x + l);
    y = 0.25 * (y + l);
    z = 0.25 * (z + l);
  }
  return 1.0 / std::sqrt((x + y + z) / 3.0);
}

double carlson_rd(double x, double y, double z) {
  double sum = 0.0;  // sum over the steps of 4^-m / (sqrt(z_m) (z_m + l_m))
  double scale = 1.0;
  for (int it = 0; it < 100; ++it) {
    const double A = (x + y + 3.0 * z) / 5.0;
    const double X = 1.0 - x / A, Y = 1.0 - y / A, Z = 1.0 - z / A;
    if (std::max({std::fabs(X), std::fabs(Y), std::fabs(Z)}) < 1e-4) {
      // X + Y + 3 Z = 0; the symmetric functions of (X, Y, Z, Z, Z) of Carlson's series.
      const double xy = X * Y, zz = Z * Z;
      const double e2 = xy - 6.0 * zz;
      const double e3 = (3.0 * xy - 8.0 * zz) * Z;
      const double e4 = 3.0 * (xy - zz) * zz;
      const double e5 = xy * zz * Z;
      const double series = 1.0 - 3.0 * e2 / 14.0 + e3 / 6.0 + 9.0 * e2 * e2 / 88.0 -
                            3.0 * e4 / 22.0 - 9.0 * e2 * e3 / 52.0 + 3.0 * e5 / 26.0;
      return 3.0 * sum + scale * series / (A * std::sqrt(A));
    }
    const double sx = std::sqrt(x), sy = std::sqrt(y), sz = std::sqrt(z);
    const double l = sx * sy + sy * sz + sz * sx;
    sum += scale / (sz * (z + l));
    scale *= 0.25;
    x = 0.25 * (x + l);
    y = 0.25 * (y + l);
    z = 0.25 * (z + l);
  }
  const double A = (x + y + 3.0 * z) / 5.0;
  return 3.0 * sum + scale / (A * std::sqrt(A));
}

double Ellipsoid::surface_area() const {
  std::array<double, 3> s = {ax, ay, az};
  std::sort(s.begin(), s.end());
  const double p = s[2], q = s[1], r = s[0];  // p >= q >= r
  if (p - r <= 1e-12 * p) return 4.0 * kPi * p * p;
  const double cos_phi = r / p;
  const double sin2 = 1.0 - cos_phi * cos_phi;
  const double sin_phi = std::sqrt(sin2);
  const double k2 = p * p * (q * q - r * r) / (q * q * (p * p - r * r));
  // F(phi, k) = sin(phi) R_F(cos^2, 1 - k^2 sin^2, 1);
  // E(phi, k) = F - k^2 sin^3(phi) R_D(cos^2, 1 - k^2 sin^2, 1) / 3.
  const double c2 = cos_phi * cos_phi, d2 = 1.0 - k2 * sin2;
  const double F = sin_phi * carlson_rf(c2, d2, 1.0);
  const double E = F - k2 * sin2 * sin_phi * carlson_rd(c2, d2, 1.0) / 3.0;
  return 2.0 * kPi * r * r + 2.0 * kPi * p * q * (E * sin2 + F * c2) / sin_phi;
}

double Ellipsoid::sphericity() const {
  const double rv = equivalent_radius();
  return 4.0 * kPi * rv * rv / surface_area();
}

double Ellipsoid::slab_volume(const Mat3& R, double cz, double z_lo, double z_hi) const {
  const double H = half_height(R);
  const double lo = std::clamp(z_lo - cz, -H, H), hi = std::clamp(z_hi - cz, -H, H);
  if (!(hi > lo)) return 0.0;
  // int (1 - t^2 / H^2) dt = t - t^3 / (3 H^2), times the central section 3 V / (4 H).
  const auto prim = [H](double t) { return t - t * t * t / (3.0 * H * H); };
  return 3.0 * volume() / (4.0 * H) * (prim(hi) - prim(lo));
}

std::optional<double> Ellipsoid::ray_entry(const Vec3& c, const Mat3& R, const Vec3& o,
                                           const Vec3& d) const {
  // In the body frame scaled to the unit sphere: |p + t e|^2 = 1.
  const Vec3 inv(1.0 / ax, 1.0 / ay, 1.0 / az);
  const Vec3 p = (R.transpose() * (o - c)).cwiseProduct(inv);
  const Vec3 e = (R.transpose() * d).cwiseProduct(inv);
  const double aa = e.squaredNorm(), bb = p.dot(e), cc = p.squaredNorm() - 1.0;
  if (cc <= 0.0) return 0.0;  // starts inside
  const double disc = bb * bb - aa * cc;
  if (disc < 0.0 || bb >= 0.0) return std::nullopt;  // misses, or points away
  // The near root (-bb - sqrt(disc)) / aa, in the cancellation-free form cc / (-bb + sqrt(disc)).
  return cc / (-bb + std::sqrt(disc));
}

}  // namespace sedpack
