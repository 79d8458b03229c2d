// The optimised paths against their references (ARCHITECTURE.md, "Reference paths next to the
// optimised ones"): cell/Verlet pair search against O(N^2), the engine's forces against a direct
// all-pairs evaluation, and bitwise determinism across thread counts.
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <cstring>
#include <span>
#include <utility>
#include <vector>

#include "engine_fixture.hpp"
#include "sedpack/contact/capsule.hpp"
#include "sedpack/setup/initial_state.hpp"

using namespace sedpack;
using namespace sedpack::test;

namespace {

constexpr double kProlateAlphas[] = {0.3, 0.5, 0.8, 1.0};
/// Prolate, spherical and oblate grains mixed.
constexpr double kMixedAlphas[] = {0.3, 0.5, 1.0, 1.5, 2.0, 3.0, 5.0};

/// Random grains of mixed aspect ratio, overlapping (positions uniform in a box), some fixed.
Grains random_cloud(std::size_t n, double lx, double h, std::uint64_t seed, double fixed_fraction,
                    std::span<const double> alphas = kProlateAlphas) {
  Rng rng(seed);
  Grains g;
  for (std::size_t k = 0; k < n; ++k) {
    const Spheroid s = paper_grain(alphas[k % alphas.size()]);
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

}  // namespace

TEST(NeighbourList, CellListEqualsBruteForceInBoxesOfOneTwoThreeAndManyCells) {
  // Cell size is 2 b_max + skin ~ 9.4 mm: widths give 1, 2, 3 and 10 cells across.
  for (const double lx : {0.012, 0.02, 0.03, 0.1}) {
    const Grains g = random_cloud(400, lx, 0.05, 7, 0.2);
    const PairShapes r(g);
    for (const double skin : {0.0, 4e-4, 2e-3}) {
      const auto fast = cell_list_pairs(g, PeriodicXY{lx, lx}, r, skin);
      const auto ref = brute_force_pairs(g, PeriodicXY{lx, lx}, r, skin);
      ASSERT_EQ(fast.size(), ref.size()) << "lx = " << lx << " skin = " << skin;
      EXPECT_TRUE(fast == ref) << "lx = " << lx;
      EXPECT_FALSE(ref.empty());
    }
  }
}

TEST(NeighbourList, CellListEqualsBruteForceWithOblateGrains) {
  // The oblate grains' slab test is part of the list's criterion: the cell list must apply it
  // exactly as the all-pairs reference does, and the list must hold every touching pair.
  for (const double lx : {0.02, 0.04}) {
    const Grains g = random_cloud(400, lx, 0.05, 8, 0.2, kMixedAlphas);
    const PairShapes r(g);
    const PeriodicXY box{lx, lx};
    for (const double skin : {0.0, 4e-4}) {
      const auto fast = cell_list_pairs(g, box, r, skin);
      const auto ref = brute_force_pairs(g, box, r, skin);
      ASSERT_EQ(fast.size(), ref.size()) << "lx = " << lx << " skin = " << skin;
      EXPECT_TRUE(fast == ref) << "lx = " << lx;
      std::size_t touching = 0;
      for (std::int32_t a = 0; a < static_cast<std::int32_t>(g.size()); ++a) {
        for (std::int32_t b = a + 1; b < static_cast<std::int32_t>(g.size()); ++b) {
          if (g.fixed[a] && g.fixed[b]) continue;
          const Vec3 d = box.minimum_image(g.x[b] - g.x[a]);
          const OrientedSpheroid A(g.shape[a], g.x[a], long_axis(g.q[a]));
          const OrientedSpheroid B(g.shape[b], g.x[a] + d, long_axis(g.q[b]));
          if (!perram_wertheim(A, B).touching) continue;
          ++touching;
          EXPECT_TRUE(std::binary_search(fast.begin(), fast.end(), std::make_pair(a, b)))
              << "touching pair " << a << ", " << b << " (alpha " << g.shape[a].aspect_ratio()
              << ", " << g.shape[b].aspect_ratio() << ") not listed";
        }
      }
      EXPECT_GT(touching, 100u);
    }
  }
}

TEST(NeighbourList, SameListForAnyThreadCount) {
  const Grains g = random_cloud(3000, 0.05, 0.1, 11, 0.0);
  const PairShapes r(g);
  const PeriodicXY box{0.05, 0.05};
  omp_set_num_threads(1);
  const auto one = cell_list_pairs(g, box, r, 4e-4);
  omp_set_num_threads(2);
  const auto two = cell_list_pairs(g, box, r, 4e-4);
  EXPECT_TRUE(one == two);
}

TEST(NeighbourList, CapsuleListIsAShorterSubsetOfTheBoundingSphereList) {
  // The capsule test only removes pairs: the list is the bounding-sphere list minus the pairs
  // whose capsules are further apart than the skin, and for spheres the two lists are equal.
  const Grains g = random_cloud(800, 0.04, 0.05, 9, 0.1);
  const PeriodicXY box{0.04, 0.04};
  const PairShapes capsules(g);
  PairShapes spheres_only = capsules;  // capsule = bounding sphere: the plain bounding-sphere list
  spheres_only.half_length.assign(g.size(), 0.0);
  spheres_only.cap_radius = spheres_only.radius;
  const auto tight = cell_list_pairs(g, box, capsules, 4e-4);
  const auto loose = cell_list_pairs(g, box, spheres_only, 4e-4);
  EXPECT_TRUE(std::includes(loose.begin(), loose.end(), tight.begin(), tight.end()));
  EXPECT_LT(tight.size(), loose.size() * 3 / 4);  // mixed alpha 0.3 to 1: far fewer pairs

  // Spheres: the list must be exactly the pairs (not both fixed) whose spheres are closer than
  // the skin by the minimum image, evaluated here from the radii, without PairShapes or the
  // capsule test.
  Grains balls;
  for (std::size_t k = 0; k < g.size(); ++k) {
    balls.add(static_cast<std::int64_t>(k), paper_grain(1.0), 2700.0, g.x[k], g.q[k], g.fixed[k]);
  }
  const double skin = 4e-4;
  std::vector<std::pair<std::int32_t, std::int32_t>> within_skin;
  for (std::int32_t a = 0; a < static_cast<std::int32_t>(balls.size()); ++a) {
    for (std::int32_t b = a + 1; b < static_cast<std::int32_t>(balls.size()); ++b) {
      if (balls.fixed[a] && balls.fixed[b]) continue;
      const double cut = balls.shape[a].a + balls.shape[b].a + skin;
      if (box.minimum_image(balls.x[b] - balls.x[a]).squaredNorm() < cut * cut) {
        within_skin.emplace_back(a, b);
      }
    }
  }
  ASSERT_GT(within_skin.size(), 1000u);
  const PairShapes ball_shapes(balls);
  const auto ball_list = cell_list_pairs(balls, box, ball_shapes, skin);
  EXPECT_EQ(ball_list.size(), within_skin.size());
  EXPECT_TRUE(ball_list == within_skin);
}

namespace {

/// 150 grains of aspect ratios alpha0 and alpha1 placed apart (their capsules apart, or for
/// `by_contact` merely not touching: F > 1.1), at rest but spinning at ~300 rad/s: their tips or
/// rims sweep through the neighbours' bounding volumes, and the collisions set them moving. At
/// every step each pair that touches by brute force (all pairs, cold PW) must be in the engine's
/// list and have a force.
void expect_spinning_grains_never_miss_a_contact(double alpha0, double alpha1, bool by_contact) {
  Rng rng(21);
  Grains g;
  const double lx = 0.03;
  while (g.size() < 150) {
    const Spheroid s = paper_grain(g.size() % 2 ? alpha0 : alpha1);
    const Vec3 x(rng.uniform(0, lx), rng.uniform(0, lx), rng.uniform(0.006, 0.024));
    const Quat q = rng.rotation();
    bool clear = true;
    for (std::size_t k = 0; k < g.size() && clear; ++k) {
      const Vec3 d = PeriodicXY{lx, lx}.minimum_image(x - g.x[k]);
      if (by_contact) {
        const OrientedSpheroid A(g.shape[k], Vec3::Zero(), long_axis(g.q[k]));
        clear = perram_wertheim(A, OrientedSpheroid(s, d, long_axis(q))).F > 1.1;
      } else {
        clear = !capsules_overlap(Vec3::Zero(), long_axis(g.q[k]), g.shape[k].capsule_half_length(),
                                  g.shape[k].capsule_radius(), d, long_axis(q),
                                  s.capsule_half_length(), s.capsule_radius());
      }
    }
    if (!clear) continue;
    g.add(static_cast<std::int64_t>(g.size()), s, 2700.0, x, q, false);
    g.w.back() = 300.0 * Vec3(rng.normal(), rng.normal(), rng.normal()).normalized();
  }
  g.sync_angmom_from_w();
  Config c = isolated_config();
  c.domain.width = lx;
  EngineSettings st = make_engine_settings(c, auto_dt(g, c));
  st.floor_z = -1.0;  // no floor contacts: only the pairs matter
  QuiescentEngine e(g, st, make_contact_law(c), QuiescentFluid(0.0, st.gravity));
  e.refresh_forces();
  std::size_t touching_seen = 0;
  for (int step = 0; step < 1500; ++step) {
    e.step();
    const Grains& gs = e.grains();
    const PairList& list = e.pairs();
    const ContactList network = e.contact_network();
    for (std::size_t a = 0; a < gs.size(); ++a) {
      for (std::size_t b = a + 1; b < gs.size(); ++b) {
        const Vec3 d = st.box.minimum_image(gs.x[b] - gs.x[a]);
        const double rr = gs.shape[a].bounding_radius() + gs.shape[b].bounding_radius();
        if (d.squaredNorm() >= rr * rr) continue;
        const OrientedSpheroid A(gs.shape[a], gs.x[a], long_axis(gs.q[a]));
        const OrientedSpheroid B(gs.shape[b], gs.x[a] + d, long_axis(gs.q[b]));
        const PWContact pw = perram_wertheim(A, B);
        if (!pw.touching) continue;
        ++touching_seen;
        bool listed = false;
        for (std::size_t p = 0; p < list.size() && !listed; ++p) {
          listed = list.i[p] == static_cast<std::int32_t>(a) &&
                   list.j[p] == static_cast<std::int32_t>(b);
        }
        ASSERT_TRUE(listed) << "touching pair " << a << ", " << b << " not in the list at step "
                            << step;
        // and the engine's pair loop found it (no separation certificate skipped it), unless it
        // touches by less than the PW tolerance can tell
        if (pw.F < 1.0 - 1e-9) {
          bool active = false;
          for (const ContactRecord& r : network) {
            active = active ||
                     (r.i == static_cast<std::int64_t>(a) && r.j == static_cast<std::int64_t>(b));
          }
          ASSERT_TRUE(active) << "touching pair " << a << ", " << b << " has no force at step "
                              << step;
        }
      }
    }
  }
  EXPECT_GT(touching_seen, 100u);  // the spinning grains did collide
  EXPECT_GT(e.pairs().builds, 5);  // and the list was rebuilt many times
}

}  // namespace

TEST(NeighbourList, NeverMissesAContactOfFastSpinningSlenderGrains) {
  // Long grains (alpha = 0.3 to 0.5) placed with their capsules apart. (The test below isolates
  // the rotation term of the staleness test.)
  expect_spinning_grains_never_miss_a_contact(0.3, 0.5, false);
}

TEST(NeighbourList, NeverMissesAContactOfFastSpinningOblateGrains) {
  // Flat grains (alpha = 3 and 2) placed merely apart, many within each other's bounding
  // spheres: their rims sweep across the neighbours' slabs, so the list's slab test holds only
  // while the turning term of the staleness test (PairShapes::turn_lever) is right.
  expect_spinning_grains_never_miss_a_contact(3.0, 2.0, true);
}

TEST(NeighbourList, RebuildsForRotationAloneBeforeASweepingTipTouches) {
  // Two parallel alpha = 0.3 grains side by side, capsules 1.3 mm apart (more than the 0.4 mm
  // skin: the pair is not listed at first), no gravity, no translation. A spins about z, so its
  // tip sweeps into B: only the rotation term of the staleness test can list the pair in time.
  const Spheroid s = paper_grain(0.3);
  Grains g;
  const Quat along_x(Eigen::AngleAxisd(kPi / 2, Vec3::UnitY()));
  g.add(0, s, 2700.0, Vec3(0.1, 0.1, 0.05), along_x, false);
  g.add(1, s, 2700.0, Vec3(0.1, 0.1 + 2.0 * s.a + 1.3e-3, 0.05), along_x, false);
  g.w[0] = Vec3(0.0, 0.0, 300.0);
  g.sync_angmom_from_w();
  const Config c = isolated_config();
  EngineSettings st = make_engine_settings(c, auto_dt(g, c));
  st.floor_z = -1.0;
  QuiescentEngine e(g, st, make_contact_law(c), QuiescentFluid(0.0, st.gravity));
  e.refresh_forces();
  ASSERT_EQ(e.pairs().size(), 0u);
  int first_touch = -1;
  for (int step = 0; step < 4000 && first_touch < 0; ++step) {
    e.step();
    const Grains& gs = e.grains();
    const OrientedSpheroid A(s, gs.x[0], long_axis(gs.q[0]));
    const OrientedSpheroid B(s, gs.x[1], long_axis(gs.q[1]));
    if (perram_wertheim(A, B).touching) first_touch = step;
  }
  ASSERT_GE(first_touch, 0) << "the tip never reached the other grain";
  EXPECT_EQ(e.pairs().size(), 1u) << "touching at step " << first_touch << " but not listed";
  EXPECT_GT(e.pairs().builds, 1);
  EXPECT_EQ(e.diagnostics(SettleCriterion{}).contacts, 1);  // and the engine saw the contact
}

TEST(EngineForces, RunawayOverlapStopsTheRunAndNamesThePair) {
  // The largest overlap ratio is reduced inside the pair loop (only pairs in contact hold one).
  // Among three pairs in contact, the deepest (grains 1 and 2, 0.6 a) exceeds the 0.5 limit: the
  // engine must stop with both ids named; a limit above it lets the same state pass.
  const Spheroid s = paper_grain(1.0);
  Grains g;
  g.add(0, s, 2700.0, Vec3(0.05, 0.05, 0.05), Quat::Identity(), false);
  g.add(1, s, 2700.0, Vec3(0.05 + 1.9 * s.a, 0.05, 0.05), Quat::Identity(), false);
  g.add(2, s, 2700.0, Vec3(0.05 + 3.3 * s.a, 0.05, 0.05), Quat::Identity(), false);
  g.add(3, s, 2700.0, Vec3(0.05, 0.05 + 1.95 * s.a, 0.05), Quat::Identity(), false);
  const Config c = isolated_config();
  EngineSettings st = make_engine_settings(c, auto_dt(g, c));
  st.floor_z = -1.0;
  {
    QuiescentEngine e(g, st, make_contact_law(c), QuiescentFluid(0.0, st.gravity));
    try {
      e.refresh_forces();
      FAIL() << "no runaway reported";
    } catch (const SimulationError& ex) {
      EXPECT_NE(std::string(ex.what()).find("grains id 1 and id 2"), std::string::npos)
          << ex.what();
      EXPECT_NE(std::string(ex.what()).find("overlap / a = 0.6"), std::string::npos) << ex.what();
    }
  }
  st.max_overlap_ratio = 0.61;
  QuiescentEngine e(g, st, make_contact_law(c), QuiescentFluid(0.0, st.gravity));
  e.refresh_forces();
  const StepDiagnostics d = e.diagnostics(SettleCriterion{});
  EXPECT_EQ(d.contacts, 3);
  EXPECT_NEAR(d.max_overlap_ratio, 0.6, 1e-9);
}

namespace {

/// Every pair by brute force: cold-started PW on all pairs, the same contact law with a fresh
/// spring (its first increment is v_t dt), the floor, gravity. The engine's cell list, capsule
/// and slab filters, separation certificates and fixed-order gather must give the same net force
/// and torque.
void expect_forces_match_direct_evaluation(std::span<const double> alphas) {
  Config c = isolated_config();
  c.domain.width = 0.03;
  c.fluid.gravity = 9.81;
  c.contact.friction = 0.5;
  Grains g = random_cloud(500, 0.03, 0.03, 3, 0.1, alphas);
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

}  // namespace

TEST(EngineForces, MatchDirectAllPairsEvaluation) {
  expect_forces_match_direct_evaluation(kProlateAlphas);
}

TEST(EngineForces, MatchDirectAllPairsEvaluationWithOblateGrains) {
  expect_forces_match_direct_evaluation(kMixedAlphas);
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
