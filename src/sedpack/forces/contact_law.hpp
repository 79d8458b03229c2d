// Contact force laws. A law is a compile-time policy chosen once per run (see the ContactLaw
// concept): the engine's pair loop is instantiated for it, so there is no virtual call per
// contact. To add a law (Hertz-Mindlin, say), write a struct with the same `evaluate` and
// instantiate the engine with it in engine/factory.{hpp,cpp} (and the run driver, run.cpp).
#pragma once

#include <cmath>
#include <concepts>

#include "sedpack/geometry/forced_inline.hpp"
#include "sedpack/geometry/types.hpp"

namespace sedpack {

/// What a law returns for one contact.
struct ContactForce {
  Vec3 on_b = Vec3::Zero();  ///< force on grain B (A receives the opposite) [N]
  double fn = 0.0;           ///< normal force magnitude, >= 0 [N]
  double ft = 0.0;           ///< tangential force magnitude [N]
  bool sliding = false;      ///< Coulomb limit reached
};

/// A contact law: given the unit normal n (A to B), the overlap, the velocity of B relative to A
/// at the contact point, the pair's constants and the step, returns the force and advances the
/// tangential spring held in the pair's history. The pair's constants (L::PairConstants, from
/// its effective mass m* = 1 / (1/m_A + 1/m_B) by law.pair_constants) are whatever the law
/// derives from m* alone: the engine computes them once per pair-list build, not per contact
/// per step.
template <class L>
concept ContactLaw = requires(const L law, const Vec3& n, double overlap, const Vec3& vrel,
                              double meff, const typename L::PairConstants& pc, double dt,
                              Vec3& spring) {
  { law.pair_constants(meff) } -> std::same_as<typename L::PairConstants>;
  { law.evaluate(n, overlap, vrel, pc, dt, spring) } -> std::same_as<ContactForce>;
};

/// Linear spring-dashpot normal force (paper eq. 1) with a Cundall-Strack tangential spring and
/// Coulomb limit (paper eq. 2); docs/PHYSICS.md sections 5 and 6.
///  F_n = k_n xi_n + C_n v_n (clamped at 0: no attraction), v_n > 0 when approaching;
///  C_n = 2 zeta sqrt(m* k_n), zeta = -ln e / sqrt(pi^2 + ln^2 e); C_t from the same zeta and k_t.
///  Tangential: the stored spring is rotated onto the new tangent plane (length kept), advanced by
///  v_t dt, F_t = -(k_t xi_t + C_t v_t); beyond mu F_n the force is capped and the spring reset so
///  that k_t |xi_t| = mu F_n (the damping part is dropped while sliding).
struct LinearSpringDashpot {
  double kn = 1e5;              ///< [N/m]
  double kt = 1e5 * 2.0 / 7.0;  ///< [N/m]
  double mu = 0.0;              ///< Coulomb friction coefficient
  double zeta = 0.0;            ///< damping ratio from the restitution

  static LinearSpringDashpot make(double kn, double kt_ratio, double restitution, double mu) {
    const double le = std::log(restitution);
    return {kn, kt_ratio * kn, mu, -le / std::sqrt(kPi * kPi + le * le)};
  }

  /// The dashpot coefficients of a pair of effective mass m* [kg]: C_n and C_t [N s/m].
  struct PairConstants {
    double cn = 0.0, ct = 0.0;
  };
  [[nodiscard]] PairConstants pair_constants(double meff) const {
    return {2.0 * zeta * std::sqrt(meff * kn), 2.0 * zeta * std::sqrt(meff * kt)};
  }

  /// The same for effective mass m* (pair_constants(m*) taken on the spot).
  [[nodiscard]] ContactForce evaluate(const Vec3& n, double overlap, const Vec3& vrel, double meff,
                                      double dt, Vec3& spring) const {
    return evaluate(n, overlap, vrel, pair_constants(meff), dt, spring);
  }

  [[nodiscard]] SEDPACK_ALWAYS_INLINE ContactForce evaluate(const Vec3& n, double overlap,
                                                            const Vec3& vrel,
                                                            const PairConstants& pc, double dt,
                                                            Vec3& spring) const {
    ContactForce out;
    const double vn_sep = vrel.dot(n);  // > 0 when separating
    const double cn = pc.cn;
    out.fn = std::max(kn * overlap - cn * vn_sep, 0.0);
    const Vec3 vt = vrel - vn_sep * n;
    // Rotate the spring onto the current tangent plane, keeping its length.
    const double len2 = spring.squaredNorm();
    if (len2 > 0.0) {
      Vec3 s = spring - spring.dot(n) * n;
      const double s2 = s.squaredNorm();
      spring = s2 > 0.0 ? Vec3(s * std::sqrt(len2 / s2)) : Vec3::Zero();
    }
    spring += vt * dt;
    Vec3 ft = Vec3::Zero();
    out.ft = 0.0;
    if (kt > 0.0) {
      const double ct = pc.ct;
      ft = -(kt * spring + ct * vt);
      const double cap = mu * out.fn;
      const double mag = ft.norm();
      out.ft = mag;  // |ft| unless capped below (the same sqrt, not taken twice)
      if (mag > cap) {
        out.sliding = true;
        ft = mag > 0.0 ? Vec3(ft * (cap / mag)) : Vec3::Zero();
        spring = -ft / kt;
        out.ft = ft.norm();
      }
    } else {
      spring.setZero();
    }
    out.on_b = out.fn * n + ft;
    return out;
  }
};

static_assert(ContactLaw<LinearSpringDashpot>);

}  // namespace sedpack
