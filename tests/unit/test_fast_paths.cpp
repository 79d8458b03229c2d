// The engine's optimised hot paths against their reference implementations (docs/PERFORMANCE.md,
// "Engine"): each fast path must give the reference's result bit for bit wherever the engine uses
// it, or be no weaker than the reference where it is a filter.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <random>

#include "sedpack/contact/periodic.hpp"

using namespace sedpack;

namespace {

double uniform(std::mt19937_64& rng, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(rng);
}

bool same_bits(double a, double b) {
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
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
  EXPECT_GT(ties, 0);  // the tie branch was exercised
}

}  // namespace
