// The optimised paths against their references (SPEC section 6): cell/Verlet pair search against
// O(N^2), the engine's forces against a direct all-pairs evaluation, and bitwise determinism
// across thread counts.
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <cstring>

#include "engine_fixture.hpp"
#include "sedpack/setup/initial_state.hpp"

using namespace sedpack;
using namespace sedpack::test;

namespace {

/// Random grains of mixed aspect ratio, overlapping (positions uniform in a box), some fixed.
Grains random_cloud(std::size_t n, double lx, double h, std::uint64_t seed, double fixed_fraction) {
  Rng rng(seed);
  Grains g;
  const double alphas[] = {0.3, 0.5, 0.8, 1.0};
  for (std::size_t k = 0; k < n; ++k) {
    const Spheroid s = paper_grain(alphas[k % 4]);
    g.add(static_cast<std::int64_t>(k), s, 2700.0,
          Vec3(rng.uniform(0, lx), rng.uniform(0, lx), rng.uniform(0, h)), rng.rotation(),
          rng.uniform() < fixed_fraction);
    g.v.back() = Vec3(rng.normal(), rng.normal(), rng.normal()) * 0.05;
    g.w.back() = Vec3(rng.normal(), rng.normal(), rng.normal()) * 5.0;
    if (g.fixed.back()) {  // fixed grains are at rest
      g.v.back().setZero();
      g.w.back().setZero();
    }
  }
  g.sync_angmom_from_w();
  return g;
}

std::vector<double> radii(const Grains& g) {
  std::vector<double> r;
  for (const auto& s : g.shape) r.push_back(s.bounding_radius());
  return r;
}

}  // namespace

TEST(NeighbourList, CellListEqualsBruteForceInBoxesOfOneTwoThreeAndManyCells) {
  // Cell size is 2 b_max + skin ~ 9.4 mm: widths give 1, 2, 3 and 10 cells across.
  for (const double lx : {0.012, 0.02, 0.03, 0.1}) {
    const Grains g = random_cloud(400, lx, 0.05, 7, 0.2);
    const auto r = radii(g);
    for (const double skin : {0.0, 4e-4, 2e-3}) {
      const auto fast = cell_list_pairs(g, PeriodicXY{lx, lx}, r, skin);
      const auto ref = brute_force_pairs(g, PeriodicXY{lx, lx}, r, skin);
      ASSERT_EQ(fast.size(), ref.size()) << "lx = " << lx << " skin = " << skin;
      EXPECT_TRUE(fast == ref) << "lx = " << lx;
      EXPECT_FALSE(ref.empty());
    }
  }
}

TEST(NeighbourList, SameListForAnyThreadCount) {
  const Grains g = random_cloud(3000, 0.05, 0.1, 11, 0.0);
  const auto r = radii(g);
  const PeriodicXY box{0.05, 0.05};
  omp_set_num_threads(1);
  const auto one = cell_list_pairs(g, box, r, 4e-4);
  omp_set_num_threads(2);
  const auto two = cell_list_pairs(g, box, r, 4e-4);
  EXPECT_TRUE(one == two);
}

TEST(EngineForces, MatchDirectAllPairsEvaluation) {
  // Every pair by brute force: bounding spheres, then cold-started PW, the same contact law with
  // a fresh spring (its first increment is v_t dt), the floor, gravity. The engine's cell list,
  // capsule filter and fixed-order gather must give the same net force and torque.
  Config c = isolated_config();
  c.domain.width = 0.03;
  c.fluid.gravity = 9.81;
  c.contact.friction = 0.5;
  Grains g = random_cloud(500, 0.03, 0.03, 3, 0.1);
  const double dt = 1e-6;
  EngineSettings st = make_engine_settings(c, dt);
  st.max_overlap_ratio = 1e9;  // deep overlaps are fine here: only the bookkeeping is tested
  const LinearSpringDashpot law = make_contact_law(c);
  QuiescentEngine e(g, st, law, QuiescentFluid(0.0, st.gravity));
  e.refresh_forces();

  const std::size_t n = g.size();
  std::vector<Vec3> F(n, Vec3::Zero()), T(n, Vec3::Zero());
  std::size_t touching = 0;
  for (std::size_t a = 0; a < n; ++a) {
    if (!g.fixed[a]) F[a] = g.mass[a] * st.gravity;
  }
  for (std::size_t a = 0; a < n; ++a) {
    for (std::size_t b = a + 1; b < n; ++b) {
      if (g.fixed[a] && g.fixed[b]) continue;
      const Vec3 d = st.box.minimum_image(g.x[b] - g.x[a]);
      const OrientedSpheroid A(g.shape[a], g.x[a], long_axis(g.q[a]));
      const OrientedSpheroid B(g.shape[b], g.x[a] + d, long_axis(g.q[b]));
      const PWContact pw = perram_wertheim(A, B);
      if (!pw.touching) continue;
      ++touching;
      const Vec3 ra = pw.point - A.c, rb = pw.point - B.c;
      const Vec3 vrel = (g.v[b] + g.w[b].cross(rb)) - (g.v[a] + g.w[a].cross(ra));
      const double ima = g.fixed[a] ? 0.0 : 1.0 / g.mass[a],
                   imb = g.fixed[b] ? 0.0 : 1.0 / g.mass[b];
      Vec3 spring = Vec3::Zero();
      const ContactForce cf =
          law.evaluate(pw.normal, pw.overlap, vrel, 1.0 / (ima + imb), dt, spring);
      F[a] -= cf.on_b;
      F[b] += cf.on_b;
      T[a] += ra.cross(-cf.on_b);
      T[b] += rb.cross(cf.on_b);
    }
    const FloorContact fc =
        floor_contact(OrientedSpheroid(g.shape[a], g.x[a], long_axis(g.q[a])), 0.0);
    if (fc.touching && !g.fixed[a]) {
      const Vec3 r = fc.point - g.x[a];
      Vec3 spring = Vec3::Zero();
      const ContactForce cf = law.evaluate(-Vec3::UnitZ(), fc.overlap, -(g.v[a] + g.w[a].cross(r)),
                                           g.mass[a], dt, spring);
      F[a] -= cf.on_b;
      T[a] += r.cross(-cf.on_b);
    }
  }
  EXPECT_GT(touching, n);  // the cloud is dense: many contacts per grain
  double fscale = 0.0, tscale = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    fscale = std::max(fscale, F[k].norm());
    tscale = std::max(tscale, T[k].norm());
  }
  for (std::size_t k = 0; k < n; ++k) {
    if (g.fixed[k]) continue;
    // The engine's stored force includes the drag, zero here (dry), and the torque -gamma w, zero.
    EXPECT_LT((e.grains().force[k] - F[k]).norm(), 1e-12 * fscale) << "grain " << k;
    EXPECT_LT((e.grains().torque[k] - T[k]).norm(), 1e-12 * tscale) << "grain " << k;
  }
}

namespace {

/// 300 steps of a dense, moving, wet cloud with `threads` threads; returns the final grains.
Grains run_cloud(int threads) {
  omp_set_num_threads(threads);
  Config c = isolated_config();
  c.domain.width = 0.03;
  c.fluid.gravity = 9.81;
  c.fluid.density = 1000.0;
  c.fluid.viscosity = 0.1;
  c.contact.friction = 0.5;
  Grains g = random_cloud(600, 0.03, 0.05, 5, 0.05);
  EngineSettings st = make_engine_settings(c, 2e-6);
  st.max_overlap_ratio = 1e9;
  QuiescentEngine e(g, st, make_contact_law(c), QuiescentFluid(1000.0, st.gravity));
  for (int k = 0; k < 300; ++k) e.step();
  return e.grains();
}

template <class T>
bool bitwise_equal(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0;
}

}  // namespace

TEST(Determinism, OneAndTwoThreadsGiveBitwiseIdenticalStates) {
  const Grains one = run_cloud(1);
  const Grains two = run_cloud(2);
  omp_set_num_threads(omp_get_num_procs());
  EXPECT_TRUE(bitwise_equal(one.x, two.x));
  EXPECT_TRUE(bitwise_equal(one.q, two.q));
  EXPECT_TRUE(bitwise_equal(one.v, two.v));
  EXPECT_TRUE(bitwise_equal(one.angmom, two.angmom));
  EXPECT_TRUE(bitwise_equal(one.force, two.force));
  // and the run did something: grains moved.
  const Grains start = random_cloud(600, 0.03, 0.05, 5, 0.05);
  double moved = 0.0;
  for (std::size_t k = 0; k < start.size(); ++k)
    moved = std::max(moved, (one.v[k] - start.v[k]).norm());
  EXPECT_GT(moved, 1e-3);
}
