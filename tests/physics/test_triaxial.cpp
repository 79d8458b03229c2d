// Triaxial grains in the engine (engine/shape_policy.hpp, EllipsoidShape; docs/PHYSICS.md,
// "Triaxial ellipsoids"): a grain dropped on the floor ends at rest on its shortest semi-axis
// (the only stable equilibrium of an ellipsoid on a plane), a collision of two grains conserves
// linear and angular momentum, and on spheroids EllipsoidShape follows the spheroid engine.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <random>
#include <sstream>

#include "engine_fixture.hpp"
#include "sedpack/analysis/packing.hpp"
#include "sedpack/engine/archive.hpp"
#include "sedpack/engine/shape_policy.hpp"
#include "sedpack/io/lammps_data.hpp"

using namespace sedpack;
using namespace sedpack::test;

namespace {

using TriaxialEngine = Engine<LinearSpringDashpot, QuiescentFluid, NoPhaseTimers, EllipsoidShape>;

constexpr double kRv = 2e-3;

TriaxialEngine make_triaxial_engine(const Config& c, const Grains& g, const EngineSettings& st) {
  return TriaxialEngine(g, st, make_contact_law(c), QuiescentFluid(c.fluid.density, st.gravity));
}

/// Lab angular momentum of grain k about its centre: R (I_body * L_body / I_body) = R L_body.
Vec3 spin_momentum(const Grains& g, std::size_t k) {
  return g.q[k] * g.angmom[k];
}

}  // namespace

TEST(Triaxial, GrainsCarryTheirThirdSemiAxisAndTheSpheroidLayersRefuseThem) {
  Grains g;
  const Spheroid s = paper_grain(0.6);
  g.add(0, s, 2500.0, Vec3(0.0, 0.0, 0.01), Quat::Identity(), false);
  EXPECT_TRUE(g.c.empty());
  const Ellipsoid e = Ellipsoid::from_equivalent_radius(kRv, {1.0, 0.7, 0.5});
  g.add(1, e, 2500.0, Vec3(0.01, 0.0, 0.01), Quat::Identity(), false);
  ASSERT_EQ(g.c.size(), 2U);
  EXPECT_EQ(g.c[0], s.a);  // the spheroid before it: c = a
  EXPECT_EQ(g.c[1], e.ay);
  EXPECT_TRUE(g.has_triaxial());
  EXPECT_NEAR(g.mass[1], 2500.0 * 4.0 / 3.0 * kPi * kRv * kRv * kRv, 1e-12 * g.mass[1]);
  EXPECT_EQ(g.inertia[1], e.body_inertia(g.mass[1]));
  const Ellipsoid back = g.ellipsoid(1);
  EXPECT_EQ(back.ax, e.ax);
  EXPECT_EQ(back.ay, e.ay);
  EXPECT_EQ(back.az, e.az);
  g.permute({1, 0});
  EXPECT_EQ(g.c[0], e.ay);
  EXPECT_EQ(g.id[0], 1);
  // The analysis measures them (tests/unit/test_triaxial_analysis.cpp); the layers that take
  // spheroids only say so instead of using a wrong volume or shape.
  const PeriodicXY box{0.05, 0.05};
  EXPECT_NO_THROW((void)analyze_packing(g, {}, box, AnalysisParams{}));
  Config c = isolated_config();
  EXPECT_THROW((void)make_engine(c, g, make_engine_settings(c, 1e-6)), std::invalid_argument);
}

TEST(Triaxial, AGrainDroppedOnTheFloorComesToRestOnItsShortestSemiAxis) {
  // In a viscous fluid (the sedimentation setting): the contact model has no rolling
  // resistance, so a dry grain would rock on for long; the fluid's rotational drag damps that,
  // and the drag of a triaxial grain (its projected area from M) is part of what is tested.
  Config c = isolated_config();
  c.fluid.gravity = 9.81;
  c.fluid.density = 1000.0;
  c.fluid.viscosity = 0.1;
  c.contact.friction = 0.5;
  const Ellipsoid e = Ellipsoid::from_equivalent_radius(kRv, {1.0, 0.75, 0.55});
  for (const Vec3& tilt_axis : {Vec3(1.0, 1.0, 1.0), Vec3(1.0, -0.3, 0.2), Vec3(0.1, 1.0, 0.0)}) {
    Grains g;
    const Quat q(Eigen::AngleAxisd(1.1, tilt_axis.normalized()));
    g.add(0, e, c.particles.density, Vec3(0.0, 0.0, 1.5 * e.bounding_radius()), q, false);
    const double dt = auto_dt(g, c);
    TriaxialEngine eng = make_triaxial_engine(c, g, make_engine_settings(c, dt));
    const auto steps = static_cast<int>(0.4 / dt);
    for (int k = 0; k < steps; ++k) eng.step();
    const Grains& s = eng.grains();
    std::printf("[ info ] after %d steps: z = %.6g m, |u_z| = %.6f, |v| = %.3g m/s\n", steps,
                s.x[0].z(), std::fabs(long_axis(s.q[0]).z()), s.v[0].norm());
    EXPECT_LT(s.v[0].norm(), 1e-6);
    EXPECT_LT(s.w[0].norm() * kRv, 1e-6);
    // Resting on the shortest semi-axis az: the centre az above the floor (less the static
    // overlap of the buoyant weight, about 5e-9 m) and body z vertical. (On the middle semi-axis
    // the centre would be 0.4 mm higher.)
    EXPECT_NEAR(s.x[0].z(), e.az, 1e-7) << "tilt axis " << tilt_axis.transpose();
    EXPECT_GT(std::fabs(long_axis(s.q[0]).z()), 0.99999);
  }
}

TEST(Triaxial, ACollisionOfTwoGrainsConservesMomentumAndAngularMomentum) {
  Config c = isolated_config();  // dry, no gravity
  c.contact.friction = 0.5;
  const Ellipsoid e1 = Ellipsoid::from_equivalent_radius(kRv, {1.0, 0.7, 0.5});
  const Ellipsoid e2 = Ellipsoid::from_equivalent_radius(kRv, {0.5, 1.0, 0.8});
  Grains g;
  g.add(0, e1, c.particles.density, Vec3(0.1, 0.1, 0.1),
        Quat(Eigen::AngleAxisd(0.7, Vec3(1.0, 2.0, 0.5).normalized())), false);
  g.add(1, e2, c.particles.density, Vec3(0.1 + 2.2 * kRv, 0.1 + 0.6 * kRv, 0.1 + 0.3 * kRv),
        Quat(Eigen::AngleAxisd(2.1, Vec3(-0.3, 1.0, 0.4).normalized())), false);
  g.v[0] = Vec3(0.2, 0.0, 0.0);
  g.v[1] = Vec3(-0.1, 0.02, 0.0);
  g.w[0] = Vec3(0.0, 30.0, -10.0);
  g.w[1] = Vec3(15.0, 0.0, 20.0);
  g.sync_angmom_from_w();
  const double dt = auto_dt(g, c);
  TriaxialEngine eng = make_triaxial_engine(c, g, make_engine_settings(c, dt));
  const auto total = [](const Grains& s, Vec3& p, Vec3& l) {
    p.setZero();
    l.setZero();
    for (std::size_t k = 0; k < s.size(); ++k) {
      p += s.mass[k] * s.v[k];
      l += s.x[k].cross(s.mass[k] * s.v[k]) + spin_momentum(s, k);
    }
  };
  Vec3 p0, l0;
  total(eng.grains(), p0, l0);
  const Vec3 v0 = eng.grains().v[0];
  int touching_steps = 0;
  for (int k = 0; k < static_cast<int>(0.03 / dt); ++k) {
    eng.step();
    touching_steps += eng.contact_network().empty() ? 0 : 1;
  }
  Vec3 p1, l1;
  total(eng.grains(), p1, l1);
  EXPECT_GT(touching_steps, 5);  // they did collide
  EXPECT_GT((eng.grains().v[0] - v0).norm(), 0.05);
  EXPECT_TRUE(eng.contact_network().empty());  // and came apart
  EXPECT_LT((p1 - p0).norm(), 1e-12 * p0.norm() + 1e-18);
  EXPECT_LT((l1 - l0).norm(), 1e-10 * l0.norm());
}

// The engine's archive (the checkpoint's engine part) holds a triaxial state: a copy restored
// from it continues bit for bit.
TEST(Triaxial, ContinuingFromAnArchivedStateIsBitForBitTheRun) {
  Config c = isolated_config();
  c.fluid.gravity = 9.81;
  c.fluid.density = 1000.0;
  c.fluid.viscosity = 0.1;
  const Ellipsoid e = Ellipsoid::from_equivalent_radius(kRv, {1.0, 0.7, 0.5});
  Grains g;
  for (int k = 0; k < 6; ++k) {
    g.add(k, e, c.particles.density, Vec3(0.01 + 1e-3 * k, 0.01, (1.2 + 2.1 * k) * e.ax),
          Quat(Eigen::AngleAxisd(0.5 + k, Vec3(1.0, 0.3 * k, 0.2).normalized())), false);
  }
  const EngineSettings st = make_engine_settings(c, auto_dt(g, c));
  TriaxialEngine a = make_triaxial_engine(c, g, st);
  for (int k = 0; k < 60000; ++k) a.step();
  ASSERT_FALSE(a.contact_network().empty());
  std::stringstream buf;
  ArchiveWriter w(buf);
  a.archive(w);
  TriaxialEngine b = make_triaxial_engine(c, g, st);
  ArchiveReader r(buf);
  b.archive(r);
  ASSERT_EQ(b.grains().c, a.grains().c);
  for (int k = 0; k < 5000; ++k) {
    a.step();
    b.step();
  }
  EXPECT_TRUE(state_bytes(a.grains()) == state_bytes(b.grains()));
}

TEST(Triaxial, EllipsoidShapeOnSpheroidsFollowsTheSpheroidEngine) {
  Config c = isolated_config();
  c.fluid.gravity = 9.81;
  c.fluid.density = 1000.0;
  c.fluid.viscosity = 0.1;
  c.domain.width = 0.012;
  const Spheroid s = paper_grain(0.6);
  Grains g;
  std::mt19937_64 rng(3);
  std::normal_distribution<double> gauss;
  const double pitch = 2.2 * s.bounding_radius();
  int id = 0;
  for (int iz = 0; iz < 4; ++iz) {
    for (int iy = 0; iy < 2; ++iy) {
      for (int ix = 0; ix < 2; ++ix) {
        const Quat q = quaternion_from_gaussians(gauss(rng), gauss(rng), gauss(rng), gauss(rng));
        const Vec3 x((ix + 0.5) * pitch + 1e-4 * iz, (iy + 0.5) * pitch, (iz + 0.7) * pitch);
        // The EllipsoidShape engine's grains are given their c = a explicitly.
        g.add(id++, Ellipsoid{s.a, s.a, s.b}, c.particles.density, x, q, false);
      }
    }
  }
  ASSERT_FALSE(g.has_triaxial());
  Grains g_spheroid = g;
  g_spheroid.c.clear();
  const EngineSettings st = make_engine_settings(c, auto_dt(g, c));
  TriaxialEngine a = make_triaxial_engine(c, g, st);
  QuiescentEngine b = make_engine(c, g_spheroid, st);
  const auto steps = static_cast<int>(0.06 / st.dt);  // the fall and the first impacts
  for (int k = 0; k < steps; ++k) {
    a.step();
    b.step();
  }
  ASSERT_FALSE(b.contact_network().empty());
  double dx = 0.0;
  for (std::size_t k = 0; k < g.size(); ++k) {
    dx = std::max(dx, (a.grains().x[k] - b.grains().x[k]).norm());
  }
  std::printf("[ info ] largest position difference after %d steps: %.3g m\n", steps, dx);
  EXPECT_LT(dx, 1e-9);
}
