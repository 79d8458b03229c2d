#include <gtest/gtest.h>

#include "sedpack/contact/perram_wertheim.hpp"

using namespace sedpack;

TEST(PerramWertheim, SpheresOverlapIsSumOfRadiiMinusDistance) {
  const Spheroid s{1e-3, 1e-3}, t{2e-3, 2e-3};
  OrientedSpheroid A(s, Vec3(0, 0, 0), Vec3::UnitZ());
  OrientedSpheroid B(t, Vec3(2.9e-3, 0.1e-3, 0), Vec3::UnitX());
  const auto c = perram_wertheim(A, B);
  const double expect = 3e-3 - B.c.norm();
  EXPECT_TRUE(c.touching);
  EXPECT_NEAR(c.overlap, expect, 1e-12 * expect);
}
