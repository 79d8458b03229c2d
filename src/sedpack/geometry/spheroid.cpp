#include "sedpack/geometry/spheroid.hpp"

namespace sedpack {

double Spheroid::surface_area() const {
  const double ratio = a / b;
  if (std::fabs(ratio - 1.0) <= 1e-12) {
    return 4.0 * kPi * a * a;  // sphere (and the limit of both formulas below)
  }
  if (ratio < 1.0) {
    // Prolate: e the eccentricity of the meridian ellipse, e^2 = 1 - a^2/b^2.
    const double e = std::sqrt(1.0 - ratio * ratio);
    return 2.0 * kPi * a * a * (1.0 + std::asin(e) / (ratio * e));
  }
  // Oblate: e^2 = 1 - b^2/a^2; S = 2 pi a^2 (1 + (1 - e^2) atanh(e) / e).
  const double e = std::sqrt(1.0 - 1.0 / (ratio * ratio));
  return 2.0 * kPi * a * a * (1.0 + (1.0 - e * e) * std::atanh(e) / e);
}

double Spheroid::sphericity() const {
  const double dv = 2.0 * equivalent_radius();
  return kPi * dv * dv / surface_area();
}

double Spheroid::slab_volume(const Vec3& u, double cz, double z_lo, double z_hi) const {
  const double h = half_height(u);
  const double lo = std::clamp(z_lo - cz, -h, h);
  const double hi = std::clamp(z_hi - cz, -h, h);
  if (hi <= lo) {
    return 0.0;
  }
  // Antiderivative of the section area: (pi a^2 b / H) (t - t^3 / (3 H^2)).
  const auto prim = [h](double t) { return t - t * t * t / (3.0 * h * h); };
  return kPi * a * a * b / h * (prim(hi) - prim(lo));
}

Quat quaternion_with_axis(const Vec3& u) {
  Quat q;
  q.setFromTwoVectors(Vec3::UnitZ(), u.normalized());
  return q.normalized();
}

}  // namespace sedpack
