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
#include "support/random_draws.hpp"

using namespace sedpack;

namespace {

using sedpack::testing::random_unit;
using sedpack::testing::uniform;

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
  PWSettings fast_settings;
  fast_settings.exit_when_separated = true;
  const double alphas[] = {0.3, 0.5, 0.6, 1.0};
  const double rv = 2e-3;
  std::int64_t exits = 0, touching = 0, apart_full = 0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const Spheroid sA = Spheroid::from_equivalent_radius(rv, alphas[i % 4]);
    const Spheroid sB = Spheroid::from_equivalent_radius(rv, alphas[(i / 4) % 4]);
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
