// The engine's optimised hot paths against their reference implementations (docs/PERFORMANCE.md,
// "Engine"): each fast path must give the reference's result bit for bit wherever the engine uses
// it, or be no weaker than the reference where it is a filter.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <random>

#include "sedpack/contact/periodic.hpp"
#include "sedpack/contact/perram_wertheim.hpp"
#include "sedpack/contact/perram_wertheim_x2.hpp"
#include "sedpack/engine/shape_policy.hpp"
#include "sedpack/neighbor/pair_list.hpp"
#include "support/random_draws.hpp"

using namespace sedpack;

namespace {

using sedpack::testing::random_unit;
using sedpack::testing::uniform;

/// The engine pair loop's PW settings (Engine::kPairLoopPW): the defaults and the early exit.
PWSettings pair_loop_settings() {
  PWSettings s;
  s.exit_when_separated = true;
  return s;
}
/// Prolate, spherical and oblate grains.
constexpr double kAlphas[] = {0.3, 0.5, 0.6, 1.0, 1.5, 3.0};
constexpr int kNAlphas = static_cast<int>(sizeof(kAlphas) / sizeof(kAlphas[0]));

bool same_bits(double a, double b) {
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}

bool same_bits(const Vec3& a, const Vec3& b) {
  return same_bits(a.x(), b.x()) && same_bits(a.y(), b.y()) && same_bits(a.z(), b.z());
}

// nearbyint_small is std::nearbyint (round to nearest, ties to even, sign kept) bit for bit for
// |x| < 2^51: random values over many magnitudes, exact half-integers (the ties), signed zeros
// and values next to integers and half-integers.
TEST(FastMinimumImage, NearbyintSmallIsNearbyintBitForBit) {
  std::mt19937_64 rng(61);
  int checked = 0;
  auto check = [&](double x) {
    ASSERT_TRUE(same_bits(nearbyint_small(x), std::nearbyint(x))) << x;
    ++checked;
  };
  for (int k = 0; k < 200000; ++k) {
    const double mag = std::ldexp(1.0, static_cast<int>(uniform(rng, -30.0, 50.0)));
    const double x = uniform(rng, -mag, mag);
    check(x);
    check(std::nextafter(x, 0.0));
  }
  for (int k = -4096; k <= 4096; ++k) {
    const double h = 0.5 * k;  // integers and half-integers (ties: 0.5 -> 0, 1.5 -> 2, ...)
    check(h);
    check(std::nextafter(h, 1e300));
    check(std::nextafter(h, -1e300));
  }
  check(0.0);
  check(-0.0);
  check(0x1p51 - 0.5);
  check(-0x1p51 + 0.5);
  EXPECT_GT(checked, 400000);
}

// MinimumImage against PeriodicXY::minimum_image for separations of wrapped positions (what the
// engine passes): bit for bit equal whenever the result is shorter than (1 - 1e-12) l/2 in x and
// y, i.e. always except for the ties between two equally distant images; there both are minimum
// images. Boxes of several sizes, including the benchmark's and non-representable periods.
TEST(FastMinimumImage, EqualsReferenceBitForBitAwayFromTies) {
  std::mt19937_64 rng(62);
  const PeriodicXY boxes[] = {{0.0381, 0.0381}, {0.1, 0.07}, {0.381, 0.1905}, {1e-3, 3e-3}};
  std::int64_t equal = 0, ties = 0;
  for (const PeriodicXY& box : boxes) {
    const MinimumImage fast(box);
    for (int k = 0; k < 100000; ++k) {
      const Vec3 a(uniform(rng, 0.0, box.lx), uniform(rng, 0.0, box.ly), uniform(rng, 0.0, 0.1));
      Vec3 b(uniform(rng, 0.0, box.lx), uniform(rng, 0.0, box.ly), uniform(rng, 0.0, 0.1));
      if (k % 4 == 0) b.x() = box.wrap(Vec3(a.x() + 0.5 * box.lx, 0, 0)).x();  // near a tie
      const Vec3 d = b - a;
      const Vec3 ref = box.minimum_image(d);
      const Vec3 got = fast(d);
      const bool tie = std::fabs(ref.x()) >= 0.5 * box.lx * (1.0 - 1e-12) ||
                       std::fabs(ref.y()) >= 0.5 * box.ly * (1.0 - 1e-12);
      if (tie) {
        ++ties;
        EXPECT_NEAR(std::fabs(got.x()), std::fabs(ref.x()), 1e-15 * box.lx);
        EXPECT_NEAR(std::fabs(got.y()), std::fabs(ref.y()), 1e-15 * box.ly);
        continue;
      }
      ++equal;
      for (int c = 0; c < 3; ++c) ASSERT_TRUE(same_bits(got[c], ref[c])) << k << " " << c;
    }
  }
  EXPECT_GT(equal, 290000);  // the 3 in 4 separations drawn away from the ties
  EXPECT_GT(ties, 0);        // the tie branch was exercised
}

// PW with exit_when_separated (the engine's pair loop) against the full solve (the reference):
// over random pairs of the paper's grains from deep overlap to clear gaps, warm-started as in the
// engine (from the previous "step", and cold), the early exit never declares a touching pair
// apart; its F is a lower bound of the converged F and at least 1 + margin; every pair it does
// not stop early gets the reference's result bit for bit (lambda, F, overlap, normal, point).
TEST(FastPerramWertheim, SeparationExitNeverRejectsTouchingPairsAndIsOtherwiseBitwise) {
  std::mt19937_64 rng(63);
  const PWSettings fast_settings = pair_loop_settings();
  const auto& alphas = kAlphas;
  const double rv = 2e-3;
  std::int64_t exits = 0, touching = 0, apart_full = 0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const Spheroid sA = Spheroid::from_equivalent_radius(rv, alphas[i % kNAlphas]);
    const Spheroid sB = Spheroid::from_equivalent_radius(rv, alphas[(i / kNAlphas) % kNAlphas]);
    const Vec3 uA = random_unit(rng), uB = random_unit(rng), e = random_unit(rng);
    // Contact distance along e (F scales as |r|^2 along a fixed direction), then a distance from
    // 0.8 to 1.15 times it, and a tenth of the pairs within 1e-9 of it (the borderline).
    const OrientedSpheroid A0(sA, Vec3::Zero(), uA), B0(sB, e, uB);
    const double tc = 1.0 / std::sqrt(perram_wertheim(A0, B0).F);
    const double t =
        tc * (i % 10 == 0 ? 1.0 + std::uniform_real_distribution<double>(-1e-9, 1e-9)(rng)
                          : std::uniform_real_distribution<double>(0.8, 1.15)(rng));
    const OrientedSpheroid A(sA, Vec3::Zero(), uA), B(sB, t * e, uB);
    // The warm start: lambda* of the pair one step earlier (moved and turned a little), or none.
    const Quat qB(Eigen::AngleAxisd(1e-3, random_unit(rng)));
    const OrientedSpheroid Bp(sB, B.c + 1e-3 * sA.a * random_unit(rng), qB * uB);
    const double guess = i % 7 == 0 ? -1.0 : perram_wertheim(A, Bp).lambda;
    const PWContact ref = perram_wertheim(A, B, guess);
    const PWContact got = perram_wertheim(A, B, guess, fast_settings);
    ASSERT_EQ(got.touching, ref.touching) << "pair " << i;
    touching += ref.touching;
    apart_full += !ref.touching;
    const bool same = same_bits(got.lambda, ref.lambda) && same_bits(got.F, ref.F) &&
                      same_bits(got.overlap, ref.overlap) && same_bits(got.normal, ref.normal) &&
                      same_bits(got.point, ref.point) && got.iterations == ref.iterations;
    if (same) continue;
    // Not the reference's result: it must be an early exit on a pair that is apart.
    ++exits;
    ASSERT_FALSE(ref.touching) << "pair " << i;
    EXPECT_GE(got.F, 1.0 + PWSettings::kSeparationMargin) << "pair " << i;
    EXPECT_LE(got.F, ref.F * (1.0 + 1e-14)) << "pair " << i;  // a lower bound of F
    EXPECT_LE(got.iterations, ref.iterations) << "pair " << i;
    EXPECT_GT(got.lambda, 0.0);
    EXPECT_LT(got.lambda, 1.0);
  }
  std::printf("[ info ] %lld touching, %lld apart, of which %lld stopped early\n",
              static_cast<long long>(touching), static_cast<long long>(apart_full),
              static_cast<long long>(exits));
  EXPECT_GT(touching, n / 4);
  EXPECT_GT(exits, apart_full / 2);  // the exit does its job on most separated pairs
}

}  // namespace

// The two-lane solver gives, for every lane it finishes, the scalar solver's result bit for bit
// (the engine's settings: exit_when_separated), and finishes the common cases: warm starts
// from a configuration a tiny step earlier (one Newton iteration, touching or not), pairs proven
// apart at the first iterate. Cold starts and warm starts from far away fall back.
TEST(FastPerramWertheim, TwoLaneSolveIsTheScalarSolveBitForBit) {
  std::mt19937_64 rng(64);
  const PWSettings engine_settings = pair_loop_settings();
  const auto& alphas = kAlphas;
  const double rv = 2e-3;
  const int n = 100000;
  std::int64_t done = 0, done_touching = 0, done_apart = 0, cold_done = 0;
  OrientedSpheroid As[2], Bs[2];
  double guesses[2];
  for (int i = 0; i < n; ++i) {
    const Spheroid sA = Spheroid::from_equivalent_radius(rv, alphas[i % kNAlphas]);
    const Spheroid sB = Spheroid::from_equivalent_radius(rv, alphas[(i / kNAlphas) % kNAlphas]);
    const Vec3 uA = random_unit(rng), uB = random_unit(rng), e = random_unit(rng);
    const Vec3 cA = 1e-2 * Vec3(uniform(rng, -1, 1), uniform(rng, -1, 1), uniform(rng, 0, 1));
    const OrientedSpheroid A0(sA, cA, uA), B0(sB, cA + e, uB);
    const double tc = 1.0 / std::sqrt(perram_wertheim(A0, B0).F);
    const double t = tc * std::uniform_real_distribution<double>(0.9, 1.2)(rng);
    const OrientedSpheroid A(sA, cA, uA), B(sB, cA + t * e, uB);
    // Warm start from the pair a step earlier: a tiny step (the engine's case), a large one, or
    // a cold start.
    const int kind = i % 8;
    const double move = kind < 5 ? 1e-9 : 1e-3;
    const Quat qB(Eigen::AngleAxisd(move, random_unit(rng)));
    const OrientedSpheroid Bp(sB, B.c + move * sA.a * random_unit(rng), qB * uB);
    const double guess = kind == 7 ? -1.0 : perram_wertheim(A, Bp).lambda;
    As[i % 2] = A;
    Bs[i % 2] = B;
    guesses[i % 2] = guess;
    if (i % 2 == 0) continue;
    const PWPair two = perram_wertheim_x2(As[0], Bs[0], guesses[0], As[1], Bs[1], guesses[1]);
    for (int l = 0; l < 2; ++l) {
      if (!two.done[l]) continue;
      ++done;
      const PWContact ref = perram_wertheim(As[l], Bs[l], guesses[l], engine_settings);
      const PWContact& got = two.c[l];
      ASSERT_EQ(got.touching, ref.touching) << "pair " << i - 1 + l;
      EXPECT_TRUE(same_bits(got.F, ref.F)) << "pair " << i - 1 + l;
      EXPECT_TRUE(same_bits(got.lambda, ref.lambda)) << "pair " << i - 1 + l;
      EXPECT_TRUE(same_bits(got.overlap, ref.overlap)) << "pair " << i - 1 + l;
      EXPECT_TRUE(same_bits(got.normal, ref.normal)) << "pair " << i - 1 + l;
      EXPECT_TRUE(same_bits(got.point, ref.point)) << "pair " << i - 1 + l;
      EXPECT_TRUE(same_bits(got.pw_point, ref.pw_point)) << "pair " << i - 1 + l;
      EXPECT_EQ(got.iterations, ref.iterations) << "pair " << i - 1 + l;
      EXPECT_EQ(got.bisections, 0);
      done_touching += ref.touching;
      done_apart += !ref.touching;
      cold_done += guesses[l] <= 0.0;
    }
  }
  std::printf("[ info ] two-lane solver finished %lld of %d pairs (%lld touching, %lld apart)\n",
              static_cast<long long>(done), n, static_cast<long long>(done_touching),
              static_cast<long long>(done_apart));
  EXPECT_EQ(cold_done, 0);  // cold starts always fall back
  EXPECT_GT(done, n / 2);   // the tiny-step warm starts (5/8 of the pairs) and more
  EXPECT_GT(done_touching, n / 10);
  EXPECT_GT(done_apart, n / 10);
}

// The engine's narrow phase goes through its Shape policy (engine/shape_policy.hpp): for
// spheroids, contact_two must give each pair what contact (the scalar solver) gives it, bit for
// bit, whether the two-lane solver finishes the lane or it falls back (cold starts, large
// moves); and place(body(s), x, u) must be the OrientedSpheroid of s at x with axis u.
TEST(FastPerramWertheim, SpheroidShapeContactTwoIsTwoScalarContactsBitForBit) {
  std::mt19937_64 rng(65);
  const PWSettings engine_settings = pair_loop_settings();
  const double rv = 2e-3;
  const int n = 20000;
  int touching = 0;
  for (int i = 0; i < n; ++i) {
    SpheroidShape::Oriented A[2], B[2];
    double guess[2];
    for (int l = 0; l < 2; ++l) {
      const Spheroid sA = Spheroid::from_equivalent_radius(rv, kAlphas[(2 * i + l) % kNAlphas]);
      const Spheroid sB = Spheroid::from_equivalent_radius(rv, kAlphas[(i / 3 + l) % kNAlphas]);
      const Vec3 uA = random_unit(rng), uB = random_unit(rng), e = random_unit(rng);
      const Vec3 cA = 1e-2 * Vec3(uniform(rng, -1, 1), uniform(rng, -1, 1), uniform(rng, 0, 1));
      const double tc =
          1.0 /
          std::sqrt(
              perram_wertheim(OrientedSpheroid(sA, cA, uA), OrientedSpheroid(sB, cA + e, uB)).F);
      const Vec3 cB = cA + tc * uniform(rng, 0.9, 1.2) * e;
      SpheroidShape::place(A[l], SpheroidShape::body(sA), cA, Quat::Identity(), uA);
      SpheroidShape::place(B[l], SpheroidShape::body(sB), cB, Quat::Identity(), uB);
      const OrientedSpheroid refA(sA, cA, uA);
      ASSERT_TRUE(same_bits(A[l].c, refA.c) && same_bits(A[l].u, refA.u) &&
                  same_bits(A[l].a2, refA.a2) && same_bits(A[l].k, refA.k) &&
                  same_bits(A[l].ia2, refA.ia2) && same_bits(A[l].km, refA.km));
      // A warm start a tiny move earlier (the two-lane solver finishes these) or a cold one.
      const OrientedSpheroid Bp(sB, cB + 1e-9 * random_unit(rng), uB);
      guess[l] = (i + l) % 4 == 3 ? -1.0 : perram_wertheim(A[l], Bp).lambda;
    }
    const ContactPair two =
        SpheroidShape::contact_two(A[0], B[0], guess[0], A[1], B[1], guess[1], engine_settings);
    for (int l = 0; l < 2; ++l) {
      const PWContact ref = SpheroidShape::contact(A[l], B[l], guess[l], engine_settings);
      const PWContact& got = two.c[l];
      ASSERT_EQ(got.touching, ref.touching) << "pair " << i << " lane " << l;
      EXPECT_TRUE(same_bits(got.F, ref.F) && same_bits(got.lambda, ref.lambda) &&
                  same_bits(got.overlap, ref.overlap) && same_bits(got.normal, ref.normal) &&
                  same_bits(got.point, ref.point))
          << "pair " << i << " lane " << l;
      touching += ref.touching ? 1 : 0;
    }
  }
  // Both outcomes occur often (the centre distance spans the contact distance).
  EXPECT_GT(touching, n / 5);
  EXPECT_LT(touching, 2 * n - n / 5);
}

TEST(FastPairLoop, SeparationCertificateNeverAdmitsAContact) {
  // The pair loop skips PW for a pair while its two grains' motions (grain_motion's body bound)
  // add up to less than the gap bound of the last F it computed (separation_gap_bound). Here:
  // separated random pairs, then each grain moved (translated mostly towards the other, and its
  // axis turned) by amounts whose bounds add up to just under the certified gap: PW must find
  // every moved pair apart. For spheres the bound is the exact gap, so a move of a little more
  // than the bound along the line of centres must make them touch (the test has teeth).
  std::mt19937_64 rng(71);
  const auto& alphas = kAlphas;
  const double rv = 2e-3, skin = 4e-4;
  int tested = 0, sphere_overshoots_touching = 0, sphere_overshoots = 0;
  for (int i = 0; i < 100000; ++i) {
    const Spheroid sA = Spheroid::from_equivalent_radius(rv, alphas[i % kNAlphas]);
    const Spheroid sB = Spheroid::from_equivalent_radius(rv, alphas[(i / kNAlphas) % kNAlphas]);
    const Vec3 uA = random_unit(rng), uB = random_unit(rng), e = random_unit(rng);
    const OrientedSpheroid A0(sA, Vec3::Zero(), uA), B0(sB, e, uB);
    const double tc = 1.0 / std::sqrt(perram_wertheim(A0, B0).F);
    const OrientedSpheroid A(sA, Vec3::Zero(), uA), B(sB, tc * uniform(rng, 1.0001, 1.3) * e, uB);
    PWSettings exit_early;
    exit_early.exit_when_separated = true;
    const PWContact pw = perram_wertheim(A, B, i % 3 == 0 ? -1.0 : uniform(rng, 0.2, 0.8),
                                         exit_early);  // F or a lower bound, as in the engine
    ASSERT_FALSE(pw.touching);
    const double gap = separation_gap_bound(pw.F, sA.inscribed_radius(), sB.inscribed_radius());
    if (!(gap > 0.0)) continue;
    // The moves: a share of the gap for each grain, split between translation and turning.
    const double budget = gap * (1.0 - 1e-9);
    const double shareA = uniform(rng, 0.0, 1.0);
    const auto move = [&](const Spheroid& s, const OrientedSpheroid& o, double bound, double sign,
                          Vec3& c, Vec3& u) {
      const double turn = s.a == s.b ? 0.0 : uniform(rng, 0.0, 1.0) * bound;
      const Vec3 dir = (sign * e + 0.3 * random_unit(rng)).normalized();
      Vec3 dx = dir * (bound - turn);
      const Vec3 axis = random_unit(rng).cross(o.u).normalized();
      // |u' - u| = 2 sin(theta / 2) = turn / b, b the bounding radius
      const double theta = 2.0 * std::asin(std::min(1.0, turn / s.bounding_radius() / 2.0));
      u = Quat(Eigen::AngleAxisd(theta, axis)) * o.u;
      c = o.c + dx;
      return grain_motion(dx, u, o.u, turn_lever(s), s.bounding_radius(), skin).body;
    };
    Vec3 cA, uA2, cB, uB2;
    const double mA = move(sA, A, shareA * budget, 1.0, cA, uA2);
    const double mB = move(sB, B, (1.0 - shareA) * budget, -1.0, cB, uB2);
    if (!(mA + mB < gap)) continue;  // rounding of the split: not a certified move
    ++tested;
    const OrientedSpheroid A2(sA, cA, uA2), B2(sB, cB, uB2);
    ASSERT_FALSE(perram_wertheim(A2, B2).touching)
        << "pair " << i << ": certified gap " << gap << " m, moves " << mA << " + " << mB;
    if (sA.a == sA.b && sB.a == sB.b) {
      // Spheres: the bound of the exact F is the gap (to 1e-12 a), so closing the gap by 1e-8 m
      // more than it along the line of centres must make them touch.
      ++sphere_overshoots;
      const double exact = separation_gap_bound(perram_wertheim(A, B).F, sA.a, sB.a);
      const Vec3 n = B.c.normalized();
      const double half = 0.5 * (exact + 1e-8);
      const OrientedSpheroid A3(sA, half * n, uA), B3(sB, B.c - half * n, uB);
      sphere_overshoots_touching += perram_wertheim(A3, B3).touching ? 1 : 0;
    }
  }
  EXPECT_GT(tested, 50000);
  EXPECT_GT(sphere_overshoots, 1000);
  EXPECT_EQ(sphere_overshoots_touching, sphere_overshoots);

  // Turning alone: two parallel alpha = 0.3 grains side by side, 0.5 a apart; A turns about z
  // in steps of 1e-3 rad, so its tip sweeps into B. While the motion bound of the turn is below
  // the certified gap they must be apart, and they do touch before the turn reaches 90 degrees.
  const Spheroid s = Spheroid::from_equivalent_radius(rv, 0.3);
  const OrientedSpheroid A(s, Vec3::Zero(), Vec3::UnitX());
  const OrientedSpheroid B(s, Vec3(0.0, 2.5 * s.a, 0.0), Vec3::UnitX());
  const double gap = separation_gap_bound(perram_wertheim(A, B).F, s.a, s.a);
  EXPECT_NEAR(gap, 0.5 * s.a, 1e-9 * s.a);  // side by side the bound is the exact gap
  bool touched = false;
  for (double th = 1e-3; th < kPi / 2 && !touched; th += 1e-3) {
    const Vec3 u(std::cos(th), std::sin(th), 0.0);
    const double m = grain_motion(Vec3::Zero(), u, A.u, s.capsule_half_length(), s.b, skin).body;
    touched = perram_wertheim(OrientedSpheroid(s, Vec3::Zero(), u), B).touching;
    if (m < gap) {
      ASSERT_FALSE(touched) << "turned by " << th << " rad, bound " << m;
    }
  }
  EXPECT_TRUE(touched);
}
