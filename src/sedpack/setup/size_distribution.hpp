// Grain sizes of a random fill (docs/CONFIG.md, `particles.size_distribution`): every grain's
// equivalent radius is the reference radius `particles.equivalent_radius` times a factor drawn
// here, by number, independently for each grain. The shape (aspect ratio) is the same for all.
#pragma once

#include <vector>

#include "sedpack/config/params.hpp"
#include "sedpack/geometry/spheroid.hpp"
#include "sedpack/setup/rng.hpp"

namespace sedpack {

/// Lognormal factors are drawn from exp(sigma Z), Z standard normal, redrawn outside
/// |Z| <= kLognormalCut: the smallest and largest grains, which set the time step and the cells,
/// stay bounded.
inline constexpr double kLognormalCut = 3.0;

/// Smallest and largest factor the distribution can draw (1 and 1 when monodisperse).
struct SizeRange {
  double lo = 1.0, hi = 1.0;
};
[[nodiscard]] SizeRange size_range(const ParticleParams& p);

/// The grain of the smallest and of the largest equivalent radius the fill can hold.
[[nodiscard]] Spheroid smallest_grain(const ParticleParams& p);
[[nodiscard]] Spheroid largest_grain(const ParticleParams& p);

/// `count` factors drawn in order from `rng` (no draw at all when monodisperse: all 1).
[[nodiscard]] std::vector<double> draw_size_factors(const ParticleParams& p, std::int64_t count,
                                                    Rng& rng);

}  // namespace sedpack
