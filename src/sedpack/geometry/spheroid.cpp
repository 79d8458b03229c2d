#include "sedpack/geometry/spheroid.hpp"

namespace sedpack {

double Spheroid::surface_area() const {
  const double ratio = a / b;
  if (ratio >= 1.0 - 1e-12) {
    return 4.0 * kPi * a * a;  // sphere (and the limit of the formula below)
  }
  const double e = std::sqrt(1.0 - ratio * ratio);  // eccentricity of the meridian ellipse
  return 2.0 * kPi * a * a * (1.0 + std::asin(e) / (ratio * e));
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
