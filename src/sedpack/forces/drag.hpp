// Fluid drag on a spheroid (paper eq. 3 and the rotational term; docs/PHYSICS.md section 7).
//  F_D = 1/2 rho_f C_D A |u - v| (u - v) = beta (u - v),
//  C_D Hoelzer & Sommerfeld (Powder Technol. 184 (2008) 361):
//    C_D = 8/(Re sqrt(phi_perp)) + 16/(Re sqrt(phi)) + 3/(sqrt(Re) phi^(3/4))
//          + 0.42 * 10^(0.4 (-log10 phi)^0.2) / phi_perp,
//  Re = rho_f |u - v| d_v / eta. beta is written so it stays finite as eta -> 0 (Re -> inf) and as
//  |u - v| -> 0 (Stokes limit).
//  Rotational drag tau_D = gamma (curl u / 2 - omega), gamma = 8 pi eta r_v^3.
#pragma once

#include <cmath>

#include "sedpack/geometry/forced_inline.hpp"
#include "sedpack/geometry/spheroid.hpp"

namespace sedpack {

/// Per-shape constants of the drag law, computed once per grain shape.
struct DragShape {
  double dv = 0.0;            ///< equivalent diameter [m]
  double sqrt_phi_inv = 0.0;  ///< 1 / sqrt(phi)
  double phi_34_inv = 0.0;    ///< 1 / phi^(3/4)
  double newton_term = 0.0;   ///< 0.42 * 10^(0.4 (-log10 phi)^0.2)
  double ref_area = 0.0;      ///< pi dv^2 / 4

  /// From any shape with an equivalent radius and a sphericity (Spheroid, Ellipsoid).
  template <class Shape>
  static DragShape make(const Shape& s) {
    DragShape d;
    d.dv = 2.0 * s.equivalent_radius();
    const double phi = s.sphericity();
    d.sqrt_phi_inv = 1.0 / std::sqrt(phi);
    d.phi_34_inv = std::pow(phi, -0.75);
    const double lg = -std::log10(phi);
    d.newton_term = 0.42 * std::pow(10.0, 0.4 * std::pow(std::fmax(lg, 0.0), 0.2));
    d.ref_area = kPi * d.dv * d.dv / 4.0;
    return d;
  }
};

/// Hoelzer-Sommerfeld drag coefficient (Re > 0).
[[nodiscard]] inline double holzer_sommerfeld_cd(double re, const DragShape& d, double phi_perp) {
  return 8.0 / (re * std::sqrt(phi_perp)) + 16.0 / re * d.sqrt_phi_inv +
         3.0 / std::sqrt(re) * d.phi_34_inv + d.newton_term / phi_perp;
}

/// beta in F_D = beta (u - v) for relative speed `speed` = |u - v| >= 0 and projected area a_perp
/// (perpendicular to the relative flow); `area` is the area the drag force is referred to
/// (a_perp for fluid.drag_area = "projected", pi dv^2/4 for "equivalent").
[[nodiscard]] SEDPACK_ALWAYS_INLINE inline double drag_beta(double rho_f, double eta, double speed,
                                                            double a_perp, double area,
                                                            const DragShape& d) {
  const double phi_perp = d.ref_area / a_perp;
  // 1/2 rho A |w| C_D, with the 1/Re terms multiplied out: finite for eta -> 0 and |w| -> 0.
  const double viscous = (8.0 / std::sqrt(phi_perp) + 16.0 * d.sqrt_phi_inv) * eta / d.dv;
  const double mixed = 3.0 * d.phi_34_inv * std::sqrt(rho_f * speed * eta / d.dv);
  const double inertial = d.newton_term / phi_perp * rho_f * speed;
  return 0.5 * area * (viscous + mixed + inertial);
}

/// The Di Felice (Int. J. Multiphase Flow 20 (1994) 153) voidage correction of the drag in a
/// suspension of fluid volume fraction eps: F = 1/2 rho_f C_D(Re_eps) A (eps |w|) (eps w)
/// eps^(-chi), Re_eps = rho_f eps |w| d_v / eta, chi = 3.7 - 0.65 exp(-(1.5 - log10 Re_eps)^2 / 2).
/// As F = beta (u - v): beta = eps^(1 - chi) beta_0(eps |w|), beta_0 the single-grain drag_beta.
/// In the Stokes regime it gives Richardson-Zaki hindered settling with n = chi + 1 = 4.7
/// (docs/FLUID.md); eps = 1 gives drag_beta exactly.
[[nodiscard]] inline double di_felice_beta(double rho_f, double eta, double speed, double a_perp,
                                           double area, const DragShape& d, double eps) {
  const double se = eps * speed;
  const double re = rho_f * se * d.dv / eta;
  double chi = 3.7;
  if (re > 0.0 && std::isfinite(re)) {
    const double l = 1.5 - std::log10(re);
    chi = 3.7 - 0.65 * std::exp(-0.5 * l * l);
  }
  return std::pow(eps, 1.0 - chi) * drag_beta(rho_f, eta, se, a_perp, area, d);
}

/// (1 - exp(-x)) / x, = 1 at x = 0: the exact factor for a linear-drag kick (Engine::kick in
/// engine/engine.hpp).
[[nodiscard]] inline double relax_factor(double x) {
  return x > 1e-8 ? -std::expm1(-x) / x : 1.0 - 0.5 * x;
}

}  // namespace sedpack
