// Initial states (docs/PHYSICS.md section 10): the fixed random base layer and the random fill.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>

#include "sedpack/contact/perram_wertheim.hpp"
#include "sedpack/contact/perram_wertheim_3x3.hpp"
#include "sedpack/setup/initial_state.hpp"
#include "sedpack/setup/size_distribution.hpp"

using namespace sedpack;

namespace {

bool any_overlap(const Grains& g, const PeriodicXY& box) {
  for (std::size_t i = 0; i < g.size(); ++i) {
    for (std::size_t j = i + 1; j < g.size(); ++j) {
      const Vec3 d = box.minimum_image(g.x[j] - g.x[i]);
      if (d.norm() >= g.shape[i].bounding_radius() + g.shape[j].bounding_radius()) continue;
      const OrientedSpheroid A(g.shape[i], g.x[i], long_axis(g.q[i]));
      const OrientedSpheroid B(g.shape[j], g.x[i] + d, long_axis(g.q[j]));
      if (perram_wertheim(A, B).touching) return true;
    }
  }
  return false;
}

// Every pair, no bounding-sphere shortcut: the exact 3x3 contact function decides. The
// reference for the placer, whose cell grid and bounding spheres reject most pairs unsolved.
std::int64_t overlaps_brute_force(const Grains& g, const PeriodicXY& box) {
  std::int64_t n = 0;
  for (std::size_t i = 0; i < g.size(); ++i) {
    const OrientedEllipsoid A(g.ellipsoid(i), g.x[i], g.q[i].toRotationMatrix());
    for (std::size_t j = i + 1; j < g.size(); ++j) {
      const Vec3 d = box.minimum_image(g.x[j] - g.x[i]);
      const OrientedEllipsoid B(g.ellipsoid(j), g.x[i] + d, g.q[j].toRotationMatrix());
      n += perram_wertheim_3x3(A, B).touching ? 1 : 0;
    }
  }
  return n;
}

}  // namespace

// particles.shape = "ellipsoid": the base layer and the fill are triaxial grains of the axis
// ratios at the equivalent volume, none overlapping another by the exact contact function over
// all pairs, the base layer closed to an upright probe, the fill inside its column, and the state
// reproducible from the seed.
TEST(RandomFill, TriaxialFillHasItsShapeAndNoOverlapByBruteForce) {
  Config c;
  c.domain.width = 0.03;
  c.domain.height = 0.1;
  c.particles.count = 200;
  c.particles.shape = GrainShape::Ellipsoid;
  c.particles.axis_ratios = {0.5, 1.0, 2.0};  // ax : ay : az = 1 : 2 : 4
  const Grains g = make_initial_state(c);
  EXPECT_EQ(g.x, make_initial_state(c).x);
  const PeriodicXY box{0.03, 0.03};
  EXPECT_EQ(overlaps_brute_force(g, box), 0);
  const double rv = c.particles.equivalent_radius;
  std::int64_t mobile = 0, fixed = 0;
  for (std::size_t k = 0; k < g.size(); ++k) {
    const Ellipsoid e = g.ellipsoid(k);
    EXPECT_TRUE(g.is_triaxial(k));
    EXPECT_NEAR(e.ax, 0.5 * rv, 1e-15);
    EXPECT_NEAR(e.ay, rv, 1e-15);
    EXPECT_NEAR(e.az, 2.0 * rv, 1e-15);
    EXPECT_NEAR(g.mass[k], 2700.0 * 4.0 / 3.0 * kPi * rv * rv * rv, 1e-12 * g.mass[k]);
    const double h = e.half_height(g.q[k].toRotationMatrix());
    if (g.fixed[k]) {
      ++fixed;
      EXPECT_EQ(mobile, 0) << "the base layer comes first";
      EXPECT_GE(g.x[k].z() - h, -1e-15);
      EXPECT_LE(g.x[k].z() - h, 2.0 * e.ax + 1e-15);  // hole-filling grains up to 2 a_min
    } else {
      ++mobile;
      EXPECT_LE(g.x[k].z() + 2.0 * rv, c.domain.height + 1e-12);  // top: the bounding sphere
    }
  }
  EXPECT_EQ(mobile, 200);
  EXPECT_GT(fixed, 20);
  // No way through to the floor: the grain standing on the floor with its longest axis upright
  // (its thinnest section, a_min by a_mid, horizontal), at any of 8 turns about the vertical,
  // overlaps some base grain wherever it is put.
  Grains base;
  for (std::size_t k = 0; k < g.size(); ++k) {
    if (g.fixed[k]) base.add(g.id[k], g.ellipsoid(k), 2700.0, g.x[k], g.q[k], true);
  }
  SequentialPlacer probe(base, box, 2.0 * rv);
  const Ellipsoid grain = g.ellipsoid(0);
  const int n = 120;
  int open = 0;
  for (int ix = 0; ix < n; ++ix) {
    for (int iy = 0; iy < n; ++iy) {
      const Vec3 p((ix + 0.37) * box.lx / n, (iy + 0.61) * box.ly / n, grain.az);
      for (int t = 0; t < 8; ++t) {
        const Quat turn(Eigen::AngleAxisd(t * kPi / 8.0, Vec3::UnitZ()));
        open += probe.fits(grain, p, turn) ? 1 : 0;
      }
    }
  }
  EXPECT_EQ(open, 0);
}

// A triaxial lognormal fill: each grain keeps the axis proportions at its own equivalent radius.
TEST(RandomFill, TriaxialSizeDistributionScalesEveryAxis) {
  Config c;
  c.domain.width = 0.03;
  c.domain.height = 0.1;
  c.domain.base = BaseKind::Floor;
  c.particles.count = 100;
  c.particles.shape = GrainShape::Ellipsoid;
  c.particles.axis_ratios = {0.8, 1.0, 1.25};
  c.particles.size_distribution = SizeDistribution::Lognormal;
  c.particles.size_spread = 0.2;
  const Grains g = make_initial_state(c);
  ASSERT_EQ(g.size(), 100U);
  EXPECT_EQ(overlaps_brute_force(g, PeriodicXY{0.03, 0.03}), 0);
  double lo = 1e9, hi = 0.0;
  for (std::size_t k = 0; k < g.size(); ++k) {
    const Ellipsoid e = g.ellipsoid(k);
    EXPECT_NEAR(e.ay / e.ax, 1.25, 1e-12);
    EXPECT_NEAR(e.az / e.ax, 1.5625, 1e-12);
    lo = std::min(lo, e.equivalent_radius());
    hi = std::max(hi, e.equivalent_radius());
  }
  EXPECT_GT(hi / lo, 1.3);  // sizes do vary (sigma 0.2 over 100 grains)
}

class BaseLayer : public ::testing::TestWithParam<double> {};

TEST_P(BaseLayer, FixedDisorderedNonOverlappingAndLeavesNoHoleAGrainFitsThrough) {
  const double alpha = GetParam();
  const Spheroid s = Spheroid::from_equivalent_radius(2e-3, alpha);
  const PeriodicXY box{0.03, 0.03};
  Grains g;
  Rng rng(42);
  SequentialPlacer placer(g, box, s.bounding_radius());
  const BaseLayerInfo info = add_base_layer(g, placer, s, 2700.0, box, rng);
  ASSERT_EQ(static_cast<std::size_t>(info.count), g.size());
  EXPECT_FALSE(any_overlap(g, box));
  double mean_cos2 = 0.0;
  for (std::size_t k = 0; k < g.size(); ++k) {
    EXPECT_TRUE(g.fixed[k]);
    const Vec3 u = long_axis(g.q[k]);
    const double bottom = g.x[k].z() - s.half_height(u);
    EXPECT_GE(bottom, -1e-15);
    EXPECT_LE(bottom, 2.0 * s.a + 1e-15);  // hole-filling grains rest up to 2a high
    mean_cos2 += u.z() * u.z() / static_cast<double>(g.size());
  }
  // Disordered, and in particular not flat: random sequential addition favours upright grains
  // (smallest footprint), so <cos^2 theta> lies between the random 1/3 and about 0.55
  // (docs/PHYSICS.md); a flat base would give 0.
  if (alpha < 1.0) {
    EXPECT_GT(mean_cos2, 1.0 / 3.0 - 4 * 0.3 / std::sqrt(static_cast<double>(g.size())));
    EXPECT_LT(mean_cos2, 0.6);
  }
  EXPECT_GT(info.coverage, 0.6);
  // No way through to the floor: an upright grain (the narrowest cross-section, radius a) standing
  // on the floor overlaps some base grain wherever it is put (fine probe grid, exact PW test).
  SequentialPlacer probe(g, box, s.bounding_radius());
  const int n = 150;
  int open = 0;
  for (int ix = 0; ix < n; ++ix) {
    for (int iy = 0; iy < n; ++iy) {
      const Vec3 p((ix + 0.37) * box.lx / n, (iy + 0.61) * box.ly / n, s.b);
      open += probe.fits(s, p, Quat::Identity()) ? 1 : 0;
    }
  }
  EXPECT_EQ(open, 0) << "alpha " << alpha << ": " << g.size() << " base grains, coverage "
                     << info.coverage;
}

INSTANTIATE_TEST_SUITE_P(AspectRatios, BaseLayer, ::testing::Values(0.3, 0.6, 1.0));

TEST(RandomFill, NonOverlappingInsideTheColumnAndReproducibleFromTheSeed) {
  Config c;
  c.domain.width = 0.03;
  c.domain.height = 0.1;
  c.particles.count = 200;
  c.particles.aspect_ratio = 0.5;
  const Grains a = make_initial_state(c);
  const Grains b = make_initial_state(c);
  c.run.seed = 2;
  const Grains other = make_initial_state(c);
  EXPECT_EQ(a.x, b.x);  // same seed: the same state
  EXPECT_NE(a.x, other.x);
  const PeriodicXY box{0.03, 0.03};
  EXPECT_FALSE(any_overlap(a, box));
  std::int64_t mobile = 0;
  const Spheroid s = Spheroid::from_equivalent_radius(2e-3, 0.5);
  for (std::size_t k = 0; k < a.size(); ++k) {
    if (a.fixed[k]) continue;
    ++mobile;
    EXPECT_LE(a.x[k].z(), c.domain.height - s.b);
    EXPECT_GE(a.x[k].x(), 0.0);
    EXPECT_LT(a.x[k].x(), 0.03);
    EXPECT_EQ(a.v[k], Vec3::Zero());
  }
  EXPECT_EQ(mobile, 200);
}

// Size factors: lognormal (ln f normal with sigma, truncated at 3 sigma: its standard deviation
// is sigma * 0.9866), uniform (mean 1, variance s^2 / 3, inside [1 - s, 1 + s]), discrete (number
// fractions) against 4 standard errors of 10^5 draws; monodisperse draws nothing.
TEST(SizeDistribution, FactorsHaveTheRequestedDistribution) {
  constexpr int n = 100000;
  ParticleParams p;
  {
    Rng rng(3);
    const auto before = rng.state();
    const std::vector<double> f = draw_size_factors(p, n, rng);
    EXPECT_EQ(rng.state(), before);
    EXPECT_EQ(f, std::vector<double>(n, 1.0));
  }
  const auto moments = [](const std::vector<double>& v, bool log) {
    double s = 0, s2 = 0;
    for (const double x : v) {
      const double y = log ? std::log(x) : x;
      s += y;
      s2 += y * y;
    }
    const double m = s / static_cast<double>(v.size());
    return std::pair<double, double>{m, std::sqrt(s2 / static_cast<double>(v.size()) - m * m)};
  };
  {
    p.size_distribution = SizeDistribution::Lognormal;
    p.size_spread = 0.25;
    Rng rng(4);
    const std::vector<double> f = draw_size_factors(p, n, rng);
    const auto [m, sd] = moments(f, true);
    const double expect_sd = 0.25 * 0.98657;  // sqrt(1 - 6 phi(3) / (2 Phi(3) - 1))
    EXPECT_NEAR(m, 0.0, 4.0 * expect_sd / std::sqrt(n));
    EXPECT_NEAR(sd, expect_sd, 4.0 * expect_sd / std::sqrt(2.0 * n));
    const SizeRange r = size_range(p);
    for (const double x : f) {
      ASSERT_GE(x, r.lo);
      ASSERT_LE(x, r.hi);
    }
    EXPECT_NEAR(r.hi, std::exp(0.75), 1e-15);
  }
  {
    p.size_distribution = SizeDistribution::Uniform;
    p.size_spread = 0.3;
    Rng rng(5);
    const std::vector<double> f = draw_size_factors(p, n, rng);
    const auto [m, sd] = moments(f, false);
    const double expect_sd = 0.3 / std::sqrt(3.0);
    EXPECT_NEAR(m, 1.0, 4.0 * expect_sd / std::sqrt(n));
    EXPECT_NEAR(sd, expect_sd, 4.0 * 0.3 * 0.3 / std::sqrt(45.0 * n) / expect_sd);
    EXPECT_GE(*std::min_element(f.begin(), f.end()), 0.7);
    EXPECT_LT(*std::max_element(f.begin(), f.end()), 1.3);
  }
  {
    p.size_distribution = SizeDistribution::Discrete;
    p.size_spread = 0.0;
    p.sizes = {0.5, 1.0, 2.0};
    p.size_fractions = {0.2, 0.5, 0.3};
    Rng rng(6);
    const std::vector<double> f = draw_size_factors(p, n, rng);
    for (std::size_t k = 0; k < 3; ++k) {
      const double share = static_cast<double>(std::count(f.begin(), f.end(), p.sizes[k])) / n;
      const double fr = p.size_fractions[k];
      EXPECT_NEAR(share, fr, 4.0 * std::sqrt(fr * (1.0 - fr) / n)) << "size " << p.sizes[k];
    }
    EXPECT_EQ(size_range(p).lo, 0.5);
    EXPECT_EQ(size_range(p).hi, 2.0);
  }
}

// A lognormal fill: every mobile grain has the reference aspect ratio and a radius inside the
// distribution's range, their ln-radii spread as requested, no two overlap, every centre keeps
// the largest grain inside the column, and the base layer is of reference-size grains.
TEST(RandomFill, LognormalFillHasItsSizesAndNoOverlaps) {
  Config c;
  c.domain.width = 0.03;
  c.domain.height = 0.12;
  c.particles.count = 300;
  c.particles.aspect_ratio = 0.6;
  c.particles.size_distribution = SizeDistribution::Lognormal;
  c.particles.size_spread = 0.2;
  const Grains g = make_initial_state(c);
  const PeriodicXY box{0.03, 0.03};
  EXPECT_FALSE(any_overlap(g, box));
  const SizeRange r = size_range(c.particles);
  const Spheroid largest = largest_grain(c.particles);
  double s = 0, s2 = 0;
  int mobile = 0, base = 0;
  for (std::size_t k = 0; k < g.size(); ++k) {
    const double rv = g.shape[k].equivalent_radius();
    EXPECT_NEAR(g.shape[k].aspect_ratio(), 0.6, 1e-14);
    if (g.fixed[k]) {
      ++base;
      EXPECT_NEAR(rv, 2e-3, 1e-15);
      continue;
    }
    ++mobile;
    EXPECT_GE(rv, 2e-3 * r.lo * (1 - 1e-12));
    EXPECT_LE(rv, 2e-3 * r.hi * (1 + 1e-12));
    EXPECT_LE(g.x[k].z(), c.domain.height - largest.bounding_radius());
    const double l = std::log(rv / 2e-3);
    s += l;
    s2 += l * l;
  }
  EXPECT_EQ(mobile, 300);
  EXPECT_GT(base, 0);
  const double m = s / mobile, sd = std::sqrt(s2 / mobile - m * m);
  EXPECT_NEAR(m, 0.0, 4.0 * 0.2 / std::sqrt(mobile));
  EXPECT_NEAR(sd, 0.2 * 0.98657, 0.03);
}

// A mixture of prolate (alpha = 0.5) and oblate (alpha = 2) grains: the fill holds the two shapes
// in the requested number fraction (within 4 standard errors), no two grains overlap, and the
// base layer is of the first shape.
TEST(RandomFill, ShapeMixtureHasItsFractionAndNoOverlaps) {
  Config c;
  c.domain.width = 0.03;
  c.domain.height = 0.12;
  c.particles.count = 400;
  c.particles.aspect_ratio = 0.5;
  c.particles.mixture_fraction = 0.3;
  c.particles.mixture_aspect_ratio = 2.0;
  const Grains g = make_initial_state(c);
  EXPECT_FALSE(any_overlap(g, PeriodicXY{0.03, 0.03}));
  int second = 0, mobile = 0;
  for (std::size_t k = 0; k < g.size(); ++k) {
    const double alpha = g.shape[k].aspect_ratio();
    if (g.fixed[k]) {
      EXPECT_NEAR(alpha, 0.5, 1e-14);
      continue;
    }
    ++mobile;
    if (std::fabs(alpha - 2.0) < 1e-12) {
      ++second;
    } else {
      EXPECT_NEAR(alpha, 0.5, 1e-14);
    }
  }
  ASSERT_EQ(mobile, 400);
  EXPECT_NEAR(second / 400.0, 0.3, 4.0 * std::sqrt(0.3 * 0.7 / 400.0));
  // The largest grain over both shapes: the prolate one (b = r 0.5^(-2/3) = 1.59 r against
  // a = r 2^(1/3) = 1.26 r).
  EXPECT_NEAR(largest_grain(c.particles).aspect_ratio(), 0.5, 1e-14);
  EXPECT_NEAR(smallest_grain(c.particles).inscribed_radius(),
              Spheroid::from_equivalent_radius(2e-3, 2.0).b, 1e-15);
}

TEST(RandomFill, FillIsNumberedBottomUpAfterTheBaseLayerWhichKeepsItsOrder) {
  Config c;
  c.domain.width = 0.03;
  c.domain.height = 0.1;
  c.domain.base = BaseKind::RandomLayer;
  c.particles.count = 150;
  c.particles.aspect_ratio = 0.5;
  const Grains g = make_initial_state(c);
  std::size_t n_base = 0;
  while (n_base < g.size() && g.fixed[n_base]) ++n_base;
  ASSERT_GT(n_base, 10u);
  ASSERT_EQ(g.size(), n_base + 150);
  for (std::size_t k = 0; k < g.size(); ++k) {
    EXPECT_EQ(g.id[k], static_cast<std::int64_t>(k));
    if (k > n_base) {
      EXPECT_LE(g.x[k - 1].z(), g.x[k].z()) << "grain " << k;
    }
    if (k >= n_base) {
      EXPECT_FALSE(g.fixed[k]);
    }
  }
  // The base layer is the one a run without a fill makes (same seed), in its placement order.
  Config base_only = c;
  base_only.particles.count = 0;
  const Grains base = make_initial_state(base_only);
  ASSERT_EQ(base.size(), n_base);
  for (std::size_t k = 0; k < n_base; ++k) {
    EXPECT_EQ(base.x[k], g.x[k]) << "base grain " << k;
  }
  // number_bottom_up is a permutation: every grain, with all its properties, is still there
  // (distinct velocities, spins and masses make every array's order visible).
  Grains marked = g;
  for (std::size_t k = 0; k < g.size(); ++k) {
    const double t = static_cast<double>(k);
    marked.v[k] = Vec3(t, 2 * t, 3 * t);
    marked.w[k] = Vec3(-t, t, 0.5 * t);
    marked.angmom[k] = Vec3(t, -t, t);
    marked.force[k] = Vec3(4 * t, 0, 1);
    marked.torque[k] = Vec3(0, 5 * t, 1);
    marked.mass[k] = 1.0 + t;
    marked.inertia[k] = Vec3(t, t, 2 * t);
    marked.shape[k].a = 1.0 + t;
  }
  const Grains ordered = marked;
  Grains shuffled = marked;
  std::vector<std::size_t> order(g.size());
  for (std::size_t k = 0; k < g.size(); ++k)
    order[k] = (k < n_base) ? k : g.size() - 1 - (k - n_base);
  shuffled.permute(order);  // the fill top down
  EXPECT_GT(shuffled.x[n_base].z(), shuffled.x.back().z());
  number_bottom_up(shuffled, n_base);
  EXPECT_EQ(shuffled.x, ordered.x);
  EXPECT_EQ(shuffled.id, ordered.id);
  EXPECT_EQ(shuffled.v, ordered.v);
  EXPECT_EQ(shuffled.w, ordered.w);
  EXPECT_EQ(shuffled.angmom, ordered.angmom);
  EXPECT_EQ(shuffled.force, ordered.force);
  EXPECT_EQ(shuffled.torque, ordered.torque);
  EXPECT_EQ(shuffled.mass, ordered.mass);
  EXPECT_EQ(shuffled.inertia, ordered.inertia);
  EXPECT_EQ(shuffled.fixed, ordered.fixed);
  for (std::size_t k = 0; k < g.size(); ++k) {
    EXPECT_EQ(shuffled.q[k].coeffs(), ordered.q[k].coeffs());
    EXPECT_EQ(shuffled.shape[k].a, ordered.shape[k].a);
  }
}

TEST(RandomFill, OverfullColumnIsRefusedWithTheKeysNamed) {
  Config c;
  c.domain.width = 0.02;
  c.domain.height = 0.03;
  c.particles.count = 2000;
  try {
    (void)make_initial_state(c);
    FAIL() << "expected SetupError";
  } catch (const SetupError& e) {
    EXPECT_NE(std::string(e.what()).find("particles.count"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("domain.height"), std::string::npos) << e.what();
  }
}
