#include "sedpack/engine/engine.hpp"

#include <algorithm>

namespace sedpack {

TimeStepInfo auto_time_step(const Grains& g, const ContactParams& c, int steps_per_collision) {
  // Smallest effective mass of a grain-grain contact: each grain contributes
  // 1/m + l^2 / I_perp with the largest normal lever arm l = |b - a| (docs/PHYSICS.md section 9).
  double inv_sum_max = 0.0;
  for (std::size_t k = 0; k < g.size(); ++k) {
    if (g.fixed[k]) continue;
    double lever = g.shape[k].normal_lever();
    double inertia = g.inertia[k].x();
    if (g.is_triaxial(k)) {
      // A triaxial grain: the largest normal lever is that of its most eccentric principal
      // section, max - min of the semi-axes, about the smallest moment.
      const Ellipsoid e = g.ellipsoid(k);
      lever = e.bounding_radius() - e.inscribed_radius();
      inertia = g.inertia[k].minCoeff();
    }
    const double inv = 1.0 / g.mass[k] + lever * lever / inertia;
    inv_sum_max = std::max(inv_sum_max, inv);
  }
  TimeStepInfo out;
  if (inv_sum_max <= 0.0) {
    return out;
  }
  const double meff = 1.0 / (2.0 * inv_sum_max);  // two such grains
  const double le = std::log(c.restitution);
  const double zeta = -le / std::sqrt(kPi * kPi + le * le);
  const double omega0 = std::sqrt(c.normal_stiffness / meff);
  out.contact_time = kPi / (omega0 * std::sqrt(1.0 - zeta * zeta));
  out.dt = out.contact_time / steps_per_collision;
  return out;
}

}  // namespace sedpack
