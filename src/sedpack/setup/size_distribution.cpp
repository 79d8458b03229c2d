#include "sedpack/setup/size_distribution.hpp"

#include <algorithm>
#include <cmath>

namespace sedpack {

SizeRange size_range(const ParticleParams& p) {
  switch (p.size_distribution) {
    case SizeDistribution::Monodisperse:
      return {};
    case SizeDistribution::Lognormal:
      return {std::exp(-kLognormalCut * p.size_spread), std::exp(kLognormalCut * p.size_spread)};
    case SizeDistribution::Uniform:
      return {1.0 - p.size_spread, 1.0 + p.size_spread};
    case SizeDistribution::Discrete:
      if (p.sizes.empty()) return {};
      return {*std::min_element(p.sizes.begin(), p.sizes.end()),
              *std::max_element(p.sizes.begin(), p.sizes.end())};
  }
  return {};
}

Spheroid smallest_grain(const ParticleParams& p) {
  const double r = p.equivalent_radius * size_range(p).lo;
  const Spheroid first = Spheroid::from_equivalent_radius(r, p.aspect_ratio);
  if (!(p.mixture_fraction > 0.0)) return first;
  const Spheroid second = Spheroid::from_equivalent_radius(r, p.mixture_aspect_ratio);
  return second.inscribed_radius() < first.inscribed_radius() ? second : first;
}

Spheroid largest_grain(const ParticleParams& p) {
  const double r = p.equivalent_radius * size_range(p).hi;
  const Spheroid first = Spheroid::from_equivalent_radius(r, p.aspect_ratio);
  if (!(p.mixture_fraction > 0.0)) return first;
  const Spheroid second = Spheroid::from_equivalent_radius(r, p.mixture_aspect_ratio);
  return second.bounding_radius() > first.bounding_radius() ? second : first;
}

Ellipsoid fill_ellipsoid(const ParticleParams& p, double factor) {
  return Ellipsoid::from_equivalent_radius(
      p.equivalent_radius * factor,
      {p.axis_ratios.at(0), p.axis_ratios.at(1), p.axis_ratios.at(2)});
}

Ellipsoid largest_fill_grain(const ParticleParams& p) {
  if (p.shape == GrainShape::Ellipsoid) return fill_ellipsoid(p, size_range(p).hi);
  const Spheroid s = largest_grain(p);
  return {s.a, s.a, s.b};
}

std::vector<bool> draw_mixture(const ParticleParams& p, std::int64_t count, Rng& rng) {
  std::vector<bool> second(static_cast<std::size_t>(std::max<std::int64_t>(count, 0)), false);
  if (!(p.mixture_fraction > 0.0)) return second;
  for (std::size_t k = 0; k < second.size(); ++k) second[k] = rng.uniform() < p.mixture_fraction;
  return second;
}

std::vector<double> draw_size_factors(const ParticleParams& p, std::int64_t count, Rng& rng) {
  std::vector<double> f(static_cast<std::size_t>(std::max<std::int64_t>(count, 0)), 1.0);
  for (double& x : f) {
    switch (p.size_distribution) {
      case SizeDistribution::Monodisperse:
        break;
      case SizeDistribution::Lognormal: {
        double z = rng.normal();
        while (std::fabs(z) > kLognormalCut) z = rng.normal();
        x = std::exp(p.size_spread * z);
        break;
      }
      case SizeDistribution::Uniform:
        x = rng.uniform(1.0 - p.size_spread, 1.0 + p.size_spread);
        break;
      case SizeDistribution::Discrete: {
        // Inverse of the cumulative number fractions; the last size takes any rounding remainder.
        const double u = rng.uniform();
        double cum = 0.0;
        x = p.sizes.back();
        for (std::size_t k = 0; k < p.sizes.size(); ++k) {
          cum += p.size_fractions[k];
          if (u < cum) {
            x = p.sizes[k];
            break;
          }
        }
        break;
      }
    }
  }
  return f;
}

}  // namespace sedpack
