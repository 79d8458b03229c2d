// Random draws shared by the unit tests (test cases only: nothing here feeds a fingerprint).
#pragma once

#include <random>

#include "sedpack/geometry/types.hpp"

namespace sedpack::testing {

/// A direction uniformly distributed on the unit sphere (normalised Gaussian triple).
inline Vec3 random_unit(std::mt19937_64& rng) {
  std::normal_distribution<double> g;
  for (;;) {
    const Vec3 v(g(rng), g(rng), g(rng));
    const double n = v.norm();
    if (n > 1e-6) return v / n;
  }
}

/// A number uniformly distributed in [lo, hi).
inline double uniform(std::mt19937_64& rng, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(rng);
}

}  // namespace sedpack::testing
