// Sleeping (docs/PHYSICS.md, "Sleeping"; SleepSettings in engine/engine.hpp): a grain at rest
// stops being integrated and the contacts between still grains keep their last forces, until
// its net force wakes it. Checked against statics (a resting grain and a stack of two carry
// their buoyant weights), against a fresh evaluation of the frozen forces, and for determinism:
// bitwise the same for 1 and 2 threads, and a run continued from an archived state is the run.
#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <sstream>
#include <string>

#include "engine_fixture.hpp"

using namespace sedpack;
using namespace sedpack::test;

namespace {

/// Grains in water-like fluid (eta = 1 Pa s) on the floor, sleeping on after `sleep_steps`.
Config fluid_config() {
  Config c = isolated_config();
  c.fluid.density = 1000.0;
  c.fluid.viscosity = 1.0;
  c.fluid.gravity = 9.81;
  c.contact.friction = 1000.0;
  return c;
}

EngineSettings sleep_settings(const Config& c, const Grains& g, std::int64_t sleep_steps) {
  EngineSettings st = make_engine_settings(c, auto_dt(g, c));
  st.sleep.enabled = true;
  st.sleep.steps = sleep_steps;
  return st;
}

double buoyant_weight(const Grains& g, std::size_t k, double rho_f) {
  return (g.mass[k] - rho_f * g.shape[k].volume()) * 9.81;
}

/// Sum of the normal forces of the floor contacts of grain k.
double floor_force(const QuiescentEngine& e, std::int64_t k) {
  double f = 0.0;
  for (const ContactRecord& r : e.contact_network()) {
    if (r.i == k && r.j == -1) f += r.fn;
  }
  return f;
}

/// Steps until every mobile grain is asleep (at most max_steps); -1 if that never happens.
int steps_until_all_asleep(QuiescentEngine& e, std::int64_t n_mobile, int max_steps) {
  for (int s = 0; s < max_steps; ++s) {
    e.step();
    if (e.diagnostics(SettleCriterion{}).asleep == n_mobile) return s + 1;
  }
  return -1;
}

}  // namespace

TEST(Sleeping, GrainAtRestOnTheFloorFallsAsleepFrozenAndStatic) {
  const Config c = fluid_config();
  const Spheroid s = paper_grain(1.0);
  Grains g;
  g.add(0, s, c.particles.density, Vec3(0.1, 0.1, s.a + 1e-5), Quat::Identity(), false);
  const EngineSettings st = sleep_settings(c, g, 200);
  QuiescentEngine e = make_engine(c, g, st);
  e.refresh_forces();
  const int n = steps_until_all_asleep(e, 1, 200000);
  ASSERT_GT(n, 200) << "asleep before it had been at rest for sleep.steps";
  const Vec3 x = e.grains().x[0];
  const Quat q = e.grains().q[0];
  for (int k = 0; k < 2000; ++k) e.step();
  EXPECT_TRUE(x == e.grains().x[0]);  // exactly: it was not moved at all
  EXPECT_TRUE(q.coeffs() == e.grains().q[0].coeffs());
  EXPECT_EQ(e.grains().v[0], Vec3::Zero());
  const StepDiagnostics d = e.diagnostics(SettleCriterion{});
  EXPECT_EQ(d.asleep, 1);
  EXPECT_EQ(d.settled, 1);  // asleep is static by the stop criterion
  // Statics: the floor carries the buoyant weight (to the sleep threshold and the dashpot of
  // the sleep speed).
  const double w = buoyant_weight(e.grains(), 0, c.fluid.density);
  EXPECT_NEAR(floor_force(e, 0), w, 0.01 * w);
}

TEST(Sleeping, ALandingGrainWakesTheSleeperAndTheStackCarriesBothWeights) {
  const Config c = fluid_config();
  const Spheroid s = paper_grain(1.0);
  Grains g;
  g.add(0, s, c.particles.density, Vec3(0.1, 0.1, s.a), Quat::Identity(), false);
  // The upper grain far enough up that the lower one sleeps before it lands (terminal speed
  // ~1.5 cm/s: 1 mm takes ~0.07 s, ~2.5e4 steps).
  g.add(1, s, c.particles.density, Vec3(0.1, 0.1, 3.0 * s.a + 1e-3), Quat::Identity(), false);
  const EngineSettings st = sleep_settings(c, g, 500);
  QuiescentEngine e = make_engine(c, g, st);
  e.refresh_forces();
  bool lower_slept = false, lower_woke = false;
  for (int k = 0; k < 400000; ++k) {
    e.step();
    const std::uint8_t lower = e.asleep()[0];
    if (lower) lower_slept = true;
    if (lower_slept && !lower) lower_woke = true;
    if (lower_woke && e.diagnostics(SettleCriterion{}).asleep == 2) break;
  }
  EXPECT_TRUE(lower_slept);
  EXPECT_TRUE(lower_woke) << "the impact did not wake the lower grain";
  ASSERT_EQ(e.diagnostics(SettleCriterion{}).asleep, 2);
  // The floor carries both buoyant weights (the upper grain rests on the lower one, on its axis).
  const double w = buoyant_weight(e.grains(), 0, c.fluid.density) +
                   buoyant_weight(e.grains(), 1, c.fluid.density);
  EXPECT_NEAR(floor_force(e, 0), w, 0.01 * w);
}

namespace {

/// A layer of 18 x 18 spheres resting on the floor and a layer of 9 x 9 alpha = 0.6 grains
/// falling onto every other sphere from just above, at random orientations (405 grains: the
/// engine threads).
Grains two_layers() {
  const Spheroid sph = paper_grain(1.0), ell = paper_grain(0.6);
  const double pitch = 2.0 * sph.a + 2e-4;
  Grains g;
  std::int64_t id = 0;
  TestLcg lcg(12345);
  const auto uniform = [&lcg] { return lcg.uniform(); };
  add_sphere_layer(g, sph, 18, pitch, id);
  for (int i = 0; i < 9; ++i) {
    for (int j = 0; j < 9; ++j) {
      const Vec3 axis(uniform() - 0.5, uniform() - 0.5, uniform() - 0.5);
      const Quat q(Eigen::AngleAxisd(kPi * uniform(), axis.normalized()));
      g.add(id++, ell, 2700.0,
            Vec3((2 * i + 0.5) * pitch, (2 * j + 0.5) * pitch, 2.0 * sph.a + ell.b + 2e-4), q,
            false);
    }
  }
  return g;
}

Config two_layer_config() {
  Config c = fluid_config();
  c.domain.width = 18.0 * (2.0 * paper_grain(1.0).a + 2e-4);
  return c;
}

std::string run_two_layers(int threads, int steps, bool sleep = true) {
  const int before = omp_get_max_threads();
  omp_set_num_threads(threads);
  const Grains g = two_layers();
  const Config c = two_layer_config();
  EngineSettings st = sleep_settings(c, g, 300);
  st.sleep.enabled = sleep;
  QuiescentEngine e = make_engine(c, g, st);
  e.refresh_forces();
  for (int k = 0; k < steps; ++k) e.step();
  omp_set_num_threads(before);
  return state_bytes(e.grains());
}

}  // namespace

TEST(Sleeping, BitwiseTheSameForOneAndTwoThreads) {
  // 9000 steps: the lower layer falls asleep (after 300 steps at rest) and the upper one lands
  // on it and wakes part of it.
  const Grains g = two_layers();
  const Config c = two_layer_config();
  {
    QuiescentEngine e = make_engine(c, g, sleep_settings(c, g, 300));
    e.refresh_forces();
    std::int64_t most_asleep = 0, wakes = 0;
    std::vector<std::uint8_t> before = e.asleep();
    for (int k = 0; k < 9000; ++k) {
      e.step();
      for (std::size_t m = 0; m < before.size(); ++m) wakes += before[m] > e.asleep()[m] ? 1 : 0;
      before = e.asleep();
      if (k % 100 == 0) {
        most_asleep = std::max(most_asleep, e.diagnostics(SettleCriterion{}).asleep);
      }
    }
    ASSERT_GT(most_asleep, 100) << "the test does not exercise sleeping";
    EXPECT_GT(wakes, 20) << "the landing grains woke too few";
  }
  EXPECT_TRUE(run_two_layers(1, 9000, false) == run_two_layers(2, 9000, false));
  for (const int steps : {400, 1000, 3000, 9000}) {
    EXPECT_TRUE(run_two_layers(1, steps) == run_two_layers(2, steps)) << steps << " steps";
  }
}

TEST(Sleeping, ContinuingFromAnArchivedStateIsBitForBitTheRun) {
  const Grains g = two_layers();
  const Config c = two_layer_config();
  const EngineSettings st = sleep_settings(c, g, 300);
  QuiescentEngine a = make_engine(c, g, st);
  a.refresh_forces();
  for (int k = 0; k < 5000; ++k) a.step();
  ASSERT_GT(a.diagnostics(SettleCriterion{}).asleep, 0);
  std::stringstream buf;
  ArchiveWriter w(buf);
  a.archive(w);
  QuiescentEngine b = make_engine(c, two_layers(), st);
  ArchiveReader r(buf);
  b.archive(r);
  for (int k = 0; k < 4000; ++k) {
    a.step();
    b.step();
  }
  EXPECT_TRUE(state_bytes(a.grains()) == state_bytes(b.grains()));
  EXPECT_EQ(a.asleep(), b.asleep());
}

TEST(Sleeping, FrozenContactForcesMatchAFreshEvaluation) {
  // 3 x 3 columns of four spheres stacked on their axes: once all are asleep, the frozen forces
  // (no PW solve, no law for pairs of sleepers) are what a fresh evaluation of the same state
  // gives, because a pair freezes only after one evaluation with both grains at rest. And the
  // column carries its weight: the floor contact of each column holds four buoyant weights.
  const Config c = fluid_config();
  const Spheroid s = paper_grain(1.0);
  Grains g;
  std::int64_t id = 0;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      for (int level = 0; level < 4; ++level) {
        g.add(id++, s, c.particles.density,
              Vec3(0.05 + 6e-3 * i, 0.05 + 6e-3 * j, (2 * level + 1) * s.a), Quat::Identity(),
              false);
      }
    }
  }
  const EngineSettings st = sleep_settings(c, g, 300);
  QuiescentEngine a = make_engine(c, g, st);
  a.refresh_forces();
  ASSERT_GT(steps_until_all_asleep(a, static_cast<std::int64_t>(g.size()), 300000), 0);
  for (int k = 0; k < 1000; ++k) a.step();  // frozen for a while
  std::stringstream buf;
  ArchiveWriter w(buf);
  a.archive(w);
  EngineSettings off = st;
  off.sleep.enabled = false;
  QuiescentEngine b = make_engine(c, g, off);
  ArchiveReader r(buf);
  b.archive(r);
  b.refresh_forces();  // every pair solved and its law evaluated from the same state
  const ContactList fa = a.contact_network(), fb = b.contact_network();
  ASSERT_EQ(fa.size(), 36u);  // 27 sphere-sphere and 9 floor contacts
  ASSERT_EQ(fa.size(), fb.size());
  const double w1 = buoyant_weight(g, 0, c.fluid.density);
  double worst = 0.0;
  for (std::size_t m = 0; m < fa.size(); ++m) {
    ASSERT_EQ(fa[m].i, fb[m].i);
    ASSERT_EQ(fa[m].j, fb[m].j);
    worst = std::max({worst, std::fabs(fa[m].fn - fb[m].fn), std::fabs(fa[m].ft - fb[m].ft)});
  }
  EXPECT_LT(worst, 1e-9 * w1);
  for (std::int64_t col = 0; col < 9; ++col) {
    EXPECT_NEAR(floor_force(a, 4 * col), 4.0 * w1, 0.01 * 4.0 * w1) << "column " << col;
  }
}
