// One or two grains against analytic expectations (docs/PHYSICS.md sections 5, 7 and 8).
#include <gtest/gtest.h>

#include <cmath>

#include "engine_fixture.hpp"

using namespace sedpack;
using namespace sedpack::test;

namespace {

/// Hoelzer & Sommerfeld (2008) drag coefficient, written out independently of forces/drag.hpp.
double cd_holzer_sommerfeld(double re, double phi, double phi_perp) {
  return 8.0 / (re * std::sqrt(phi_perp)) + 16.0 / (re * std::sqrt(phi)) +
         3.0 / (std::sqrt(re) * std::pow(phi, 0.75)) +
         0.42 * std::pow(10.0, 0.4 * std::pow(-std::log10(phi), 0.2)) / phi_perp;
}

/// Terminal speed from (m - rho_f V) g = 1/2 rho_f C_D A v^2 (A the projected area), by bisection.
double terminal_speed(const Spheroid& s, double rho_p, double rho_f, double eta, double g,
                      double area) {
  const double V = s.volume();
  const double dv = 2.0 * s.equivalent_radius();
  const double phi = kPi * dv * dv / s.surface_area();
  const double phi_perp = (kPi * dv * dv / 4.0) / area;
  const double weight = (rho_p - rho_f) * V * g;
  double lo = 1e-9, hi = 100.0;
  for (int it = 0; it < 200; ++it) {
    const double v = 0.5 * (lo + hi);
    const double re = rho_f * v * dv / eta;
    const double drag = 0.5 * rho_f * cd_holzer_sommerfeld(re, phi, phi_perp) * area * v * v;
    (drag > weight ? hi : lo) = v;
  }
  return 0.5 * (lo + hi);
}

/// Settles one grain of fixed orientation from rest in eta = 1 Pa s and returns (v_z, axis drift).
std::pair<double, double> settle_one(const Spheroid& s, const Vec3& axis, double eta) {
  Config c = isolated_config();
  c.fluid.density = 1000.0;
  c.fluid.viscosity = eta;
  c.fluid.gravity = 9.81;
  Grains g;
  g.add(0, s, c.particles.density, Vec3(0.1, 0.1, 0.5), quaternion_with_axis(axis), false);
  auto e = make_quiescent_engine(c, g, auto_dt(g, c));
  // Relaxation time m / beta is a few ms in 1 Pa s: 0.1 s is many of them.
  const auto steps = static_cast<int>(0.1 / e.settings().dt);
  for (int k = 0; k < steps; ++k) e.step();
  const Vec3 u = long_axis(e.grains().q[0]);
  return {e.grains().v[0].z(), (u - axis).norm()};
}

}  // namespace

TEST(TerminalVelocity, SphereInViscousFluidMatchesHolzerSommerfeldBalance) {
  const Spheroid s = paper_grain(1.0);
  const double expect = terminal_speed(s, 2700, 1000, 1.0, 9.81, kPi * s.a * s.a);
  const auto [vz, drift] = settle_one(s, Vec3::UnitZ(), 1.0);
  EXPECT_NEAR(-vz, expect, 0.005 * expect) << "expected " << expect << " m/s";
  EXPECT_LT(drift, 1e-12);
}

TEST(TerminalVelocity, SpheroidEndOnKeepsOrientationAndMatchesBalance) {
  const Spheroid s = paper_grain(0.5);
  const double expect = terminal_speed(s, 2700, 1000, 1.0, 9.81, kPi * s.a * s.a);
  const auto [vz, drift] = settle_one(s, Vec3::UnitZ(), 1.0);
  EXPECT_NEAR(-vz, expect, 0.005 * expect);
  EXPECT_LT(drift, 1e-9);
}

TEST(TerminalVelocity, SpheroidBroadsideKeepsOrientationAndMatchesBalance) {
  const Spheroid s = paper_grain(0.5);
  const double expect = terminal_speed(s, 2700, 1000, 1.0, 9.81, kPi * s.a * s.b);
  const auto [vz, drift] = settle_one(s, Vec3::UnitX(), 1.0);
  EXPECT_NEAR(-vz, expect, 0.005 * expect);
  EXPECT_LT(drift, 1e-9);
  // Broadside falls slower than end-on (larger projected area).
  EXPECT_LT(expect, terminal_speed(s, 2700, 1000, 1.0, 9.81, kPi * s.a * s.a));
}

TEST(TerminalVelocity, OblateGrainFlatAndOnEdgeMatchesBalance) {
  // A lens (alpha = 2) falling flat (axis vertical: projected area pi a^2, the largest) and on its
  // edge (axis horizontal: pi a b), each against the Holzer-Sommerfeld balance with the oblate
  // surface area in the sphericity.
  const Spheroid s = paper_grain(2.0);
  ASSERT_TRUE(s.is_oblate());
  const double flat = terminal_speed(s, 2700, 1000, 1.0, 9.81, kPi * s.a * s.a);
  const double edge = terminal_speed(s, 2700, 1000, 1.0, 9.81, kPi * s.a * s.b);
  const auto [vz_flat, drift_flat] = settle_one(s, Vec3::UnitZ(), 1.0);
  const auto [vz_edge, drift_edge] = settle_one(s, Vec3::UnitX(), 1.0);
  EXPECT_NEAR(-vz_flat, flat, 0.005 * flat);
  EXPECT_NEAR(-vz_edge, edge, 0.005 * edge);
  EXPECT_LT(drift_flat, 1e-9);
  EXPECT_LT(drift_edge, 1e-9);
  // Flat falls slower than on edge (larger projected area), the reverse of a prolate grain.
  EXPECT_LT(flat, edge);
}

TEST(TerminalVelocity, InviscidLimitIsFiniteNewtonDrag) {
  // eta -> 0: only the Newton term of C_D remains; the speed must be finite and large.
  const Spheroid s = paper_grain(1.0);
  const auto [vz, drift] = settle_one(s, Vec3::UnitZ(), 1e-12);
  EXPECT_TRUE(std::isfinite(vz));
  EXPECT_LT(vz, -0.1);
}

TEST(Buoyancy, GrainOfFluidDensityStaysPut) {
  Config c = isolated_config();
  c.fluid.density = 2700.0;  // = particles.density
  c.fluid.viscosity = 0.01;
  c.fluid.gravity = 9.81;
  Grains g;
  g.add(0, paper_grain(0.6), c.particles.density, Vec3(0.1, 0.1, 0.3),
        quaternion_with_axis(Vec3(1, 2, 3).normalized()), false);
  auto e = make_quiescent_engine(c, g, auto_dt(g, c));
  for (int k = 0; k < 20000; ++k) e.step();
  EXPECT_LT((e.grains().x[0] - Vec3(0.1, 0.1, 0.3)).norm(), 1e-12);
  EXPECT_LT(e.grains().v[0].norm(), 1e-12);
}

TEST(RigidRotation, TorqueFreeAsymmetricTopConservesEnergyAndAngularMomentum) {
  Config c = isolated_config();
  Grains g;
  g.add(0, paper_grain(0.5), c.particles.density, Vec3(0.1, 0.1, 0.3), Quat::Identity(), false);
  const double i0 = g.inertia[0].x();
  g.inertia[0] = Vec3(1.0, 2.0, 3.0) * i0;  // asymmetric top: I1 < I2 < I3
  // Close to rotation about the unstable middle axis: the hardest case (tumbling).
  g.angmom[0] = Vec3(0.05, 1.0, 0.05) * (2.0 * i0 * 50.0);  // ~50 rad/s
  const double dt = 1e-4;                                   // ~ 1/200 of a rotation period
  auto e = make_quiescent_engine(c, g, dt);
  const auto energy = [&] {
    const Vec3& L = e.grains().angmom[0];
    return 0.5 * L.dot(L.cwiseQuotient(e.grains().inertia[0]));
  };
  const auto lab_L = [&] { return Vec3(e.grains().q[0] * e.grains().angmom[0]); };
  const double e0 = energy();
  const Vec3 l0 = lab_L();
  double max_err_first = 0.0, max_err_second = 0.0;
  const int n = 100000;
  for (int k = 0; k < n; ++k) {
    e.step();
    const double err = std::fabs(energy() - e0) / e0;
    (k < n / 2 ? max_err_first : max_err_second) =
        std::fmax(k < n / 2 ? max_err_first : max_err_second, err);
  }
  // Angular momentum in the lab frame is conserved by each sub-rotation to rounding.
  EXPECT_LT((lab_L() - l0).norm() / l0.norm(), 1e-10);
  // Energy: bounded error (symplectic splitting), no drift between the two halves of the run.
  EXPECT_LT(max_err_first, 1e-3);
  EXPECT_LT(max_err_second, 1e-3);
  EXPECT_LT(max_err_second, 2.0 * max_err_first + 1e-12);
  // The grain did tumble (the test is not vacuous): the body axis moved.
  EXPECT_GT((long_axis(e.grains().q[0]) - Vec3::UnitZ()).norm(), 0.1);
}

TEST(RigidRotation, SymmetricTopDriftIsTheExactFreeMotion) {
  // A free prolate spheroid (I_1 = I_2): the lab-frame angular momentum L_s is constant, and the
  // exact motion is q(t) = exp(t L_s / (2 I_perp)) q(0) exp(t Omega e_3 / 2) with
  // Omega = L_3 (1/I_3 - 1/I_perp) (a precession about L_s and a spin about the symmetry axis).
  // The engine's drift must follow it to rounding at any step, here ~1/25 of a turn per step;
  // NO_SQUISH (the reference splitting) converges to the same motion as its step shrinks.
  const Spheroid s = paper_grain(0.4);
  const double m = 2700.0 * s.volume();
  const Vec3 I = s.body_inertia(m);
  const Quat q0 = Quat(Eigen::AngleAxisd(0.7, Vec3(1, -2, 0.5).normalized())).normalized();
  const Vec3 L0 = Vec3(0.3, -0.5, 0.8) * (I[0] * 60.0);  // ~50 rad/s
  const Vec3 Ls = q0 * L0;
  const double omega = L0.z() * (1.0 / I[2] - 1.0 / I[0]);
  const auto exact = [&](double t) {
    return Quat(Eigen::AngleAxisd(t * Ls.norm() / I[0], Ls.normalized())) * q0 *
           Quat(Eigen::AngleAxisd(t * omega, Vec3::UnitZ()));
  };
  const auto distance = [](const Quat& a, const Quat& b) {  // q and -q are the same rotation
    return std::min((a.coeffs() - b.coeffs()).norm(), (a.coeffs() + b.coeffs()).norm());
  };
  const double h = 2.5e-3;
  const int n = 400;  // ~80 turns
  Quat q = q0;
  Vec3 L = L0;
  double worst = 0.0;
  for (int k = 1; k <= n; ++k) {
    QuiescentEngine::rotate_symmetric_top(q, L, 1.0 / I[0], 1.0 / I[2] - 1.0 / I[0], h);
    q.normalize();
    worst = std::max(worst, distance(q, exact(k * h)));
  }
  EXPECT_LT(worst, 1e-11);
  EXPECT_LT((q * L - Ls).norm(), 1e-12 * Ls.norm());  // body-frame L counter-rotated exactly
  EXPECT_NEAR(L.z(), L0.z(), 1e-15 * L0.norm());      // L_3 is a constant of the motion

  // The reference: NO_SQUISH over the same time, with 1 and with 1000 sub-steps per step.
  for (const int sub : {1, 1000}) {
    Quat qr = q0;
    Vec3 Lr = L0;
    for (int k = 0; k < n * sub; ++k) {
      QuiescentEngine::rotate_no_squish(qr, Lr, I, h / sub);
      qr.normalize();
    }
    const double err = distance(qr, exact(n * h));
    if (sub == 1) {
      EXPECT_GT(err, 1e-3);  // a splitting error the exact drift does not have
    } else {
      EXPECT_LT(err, 1e-7);  // second order: 1e6 times smaller, the same motion
    }
  }
}

namespace {

/// Restitution of the clamped linear spring-dashpot (F = max(k x + c x', 0)) by integrating the
/// 1-D equation m x'' = -F with a fine RK4: the outgoing speed is the speed at which F first
/// returns to zero (from there the grains separate freely).
double clamped_restitution(double m, double k, double e) {
  const double le = std::log(e);
  const double c = 2.0 * (-le / std::sqrt(kPi * kPi + le * le)) * std::sqrt(m * k);
  double x = 0.0, v = 1.0;
  const double h = std::sqrt(m / k) * 1e-5;
  const auto acc = [&](double xx, double vv) { return -std::fmax(k * xx + c * vv, 0.0) / m; };
  for (int it = 0; it < 10000000; ++it) {
    const double k1x = v, k1v = acc(x, v);
    const double k2x = v + 0.5 * h * k1v, k2v = acc(x + 0.5 * h * k1x, v + 0.5 * h * k1v);
    const double k3x = v + 0.5 * h * k2v, k3v = acc(x + 0.5 * h * k2x, v + 0.5 * h * k2v);
    const double k4x = v + h * k3v, k4v = acc(x + h * k3x, v + h * k3v);
    x += h / 6 * (k1x + 2 * k2x + 2 * k3x + k4x);
    v += h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
    if (v < 0.0 && k * x + c * v <= 0.0) return -v;
  }
  return NAN;
}

}  // namespace

TEST(Restitution, HeadOnSpherePairMatchesClampedLinearModel) {
  Config c = isolated_config();
  c.run.steps_per_collision = 50;
  const Spheroid s = paper_grain(1.0);
  Grains g;
  const double v0 = 0.1;
  g.add(0, s, c.particles.density, Vec3(0.1 - s.a - 1e-5, 0.1, 0.3), Quat::Identity(), false);
  g.add(1, s, c.particles.density, Vec3(0.1 + s.a + 1e-5, 0.1, 0.3), Quat::Identity(), false);
  g.v[0] = Vec3(v0, 0, 0);
  g.v[1] = Vec3(-v0, 0, 0);
  auto e = make_quiescent_engine(c, g, auto_dt(g, c));
  for (int k = 0; k < 2000; ++k) e.step();
  const double out = (e.grains().v[1] - e.grains().v[0]).x() / (2 * v0);
  const double m_star = g.mass[0] / 2;
  const double expect = clamped_restitution(m_star, c.contact.normal_stiffness, 0.5);
  EXPECT_GT(expect, 0.5);  // the clamp raises e above the nominal value
  EXPECT_NEAR(out, expect, 0.01 * expect);
  // Momentum is conserved exactly by the pair force.
  EXPECT_NEAR((e.grains().v[0] + e.grains().v[1]).norm(), 0.0, 1e-15);
}

namespace {

/// Realised restitution of a head-on pair of the paper's dry spheres at `steps` per collision,
/// starting 20 um apart plus `phase` (in [0, 1)) of the distance they close in one step.
double head_on_restitution(int steps, double phase) {
  Config c = isolated_config();
  c.run.steps_per_collision = steps;
  const Spheroid s = paper_grain(1.0);
  const double v0 = 0.1;
  Grains probe;
  probe.add(0, s, c.particles.density, Vec3::Zero(), Quat::Identity(), false);
  const double gap = 2e-5 + phase * 2.0 * v0 * auto_dt(probe, c);
  Grains g;
  g.add(0, s, c.particles.density, Vec3(0.1 - s.a - 0.5 * gap, 0.1, 0.3), Quat::Identity(), false);
  g.add(1, s, c.particles.density, Vec3(0.1 + s.a + 0.5 * gap, 0.1, 0.3), Quat::Identity(), false);
  g.v[0] = Vec3(v0, 0, 0);
  g.v[1] = Vec3(-v0, 0, 0);
  auto e = make_quiescent_engine(c, g, auto_dt(g, c));
  for (int k = 0; k < 100 * steps; ++k) e.step();
  return (e.grains().v[1] - e.grains().v[0]).x() / (2 * v0);
}

}  // namespace

// At the default step (t_c / 20) a single collision's realised restitution depends on where in a
// step the contact begins and ends (the dashpot sees half-step velocities, docs/PHYSICS.md
// section 8): over 32 start phases spread evenly over one step it scatters by a few per cent
// about the clamped model, and its mean over the phases, what a bed of many collisions sees, is
// within 1 % of the model. The scatter is first order in the step: at t_c / 40 it is about half.
TEST(Restitution, DefaultStepMatchesTheClampedModelOnAverageOverContactPhases) {
  const Spheroid s = paper_grain(1.0);
  Config c = isolated_config();
  const double m_star = 0.5 * c.particles.density * s.volume();
  const double model = clamped_restitution(m_star, c.contact.normal_stiffness, 0.5);
  constexpr int kPhases = 32;
  double worst20 = 0.0, worst40 = 0.0, sum20 = 0.0, sum40 = 0.0;
  for (int k = 0; k < kPhases; ++k) {
    const double phase = (k + 0.5) / kPhases;
    const double e20 = head_on_restitution(20, phase), e40 = head_on_restitution(40, phase);
    worst20 = std::max(worst20, std::fabs(e20 - model));
    worst40 = std::max(worst40, std::fabs(e40 - model));
    sum20 += e20;
    sum40 += e40;
  }
  const double mean20 = sum20 / kPhases, mean40 = sum40 / kPhases;
  std::printf(
      "[ info ] restitution: mean %.4f (t_c/20), %.4f (t_c/40), model %.4f; largest "
      "single-collision error %.2f %% (t_c/20), %.2f %% (t_c/40)\n",
      mean20, mean40, model, 100 * worst20 / model, 100 * worst40 / model);
  EXPECT_LT(std::fabs(mean20 - model), 0.01 * model);
  EXPECT_LT(std::fabs(mean40 - model), 0.01 * model);
  EXPECT_LT(worst20, 0.05 * model);
  EXPECT_LT(worst40, 0.6 * worst20);
}

TEST(Restitution, SphereOnFloorMatchesClampedLinearModel) {
  Config c = isolated_config();
  c.run.steps_per_collision = 50;
  const Spheroid s = paper_grain(1.0);
  Grains g;
  g.add(0, s, c.particles.density, Vec3(0.1, 0.1, s.a + 1e-5), Quat::Identity(), false);
  g.v[0] = Vec3(0, 0, -0.1);
  auto e = make_quiescent_engine(c, g, auto_dt(g, c));
  for (int k = 0; k < 2000; ++k) e.step();
  const double expect = clamped_restitution(g.mass[0], c.contact.normal_stiffness, 0.5);
  EXPECT_NEAR(e.grains().v[0].z() / 0.1, expect, 0.01 * expect);
}
