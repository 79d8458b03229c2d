// Grain sizes and shapes of a random fill (docs/CONFIG.md, `particles.size_distribution` and
// `particles.mixture_*`): every grain's equivalent radius is the reference radius
// `particles.equivalent_radius` times a factor drawn here, by number, independently for each
// grain; its aspect ratio is `particles.aspect_ratio`, or with probability
// `particles.mixture_fraction` `particles.mixture_aspect_ratio`.
#pragma once

#include <vector>

#include "sedpack/config/params.hpp"
#include "sedpack/geometry/ellipsoid.hpp"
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

/// The grain of the smallest inscribed radius and the grain of the largest bounding radius the
/// fill can hold (over both shapes of a mixture).
[[nodiscard]] Spheroid smallest_grain(const ParticleParams& p);
[[nodiscard]] Spheroid largest_grain(const ParticleParams& p);

/// particles.shape = "ellipsoid": the grain of equivalent radius particles.equivalent_radius
/// times `factor` with semi-axes in the proportions particles.axis_ratios (x, y, z).
[[nodiscard]] Ellipsoid fill_ellipsoid(const ParticleParams& p, double factor = 1.0);
/// The shape of the fill's largest grain (largest_grain, or fill_ellipsoid at the largest
/// factor), as an Ellipsoid (a spheroid is one with ax = ay), whatever particles.shape.
[[nodiscard]] Ellipsoid largest_fill_grain(const ParticleParams& p);

/// `count` shape choices drawn in order from `rng`: true for the second shape of a mixture (no
/// draw at all when particles.mixture_fraction = 0: all false).
[[nodiscard]] std::vector<bool> draw_mixture(const ParticleParams& p, std::int64_t count, Rng& rng);

/// `count` factors drawn in order from `rng` (no draw at all when monodisperse: all 1).
[[nodiscard]] std::vector<double> draw_size_factors(const ParticleParams& p, std::int64_t count,
                                                    Rng& rng);

}  // namespace sedpack
