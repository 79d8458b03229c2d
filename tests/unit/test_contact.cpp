// Contact geometry (docs/PHYSICS.md sections 2 and 3): Perram-Wertheim solver, bounding-capsule
// filter.
//
// References used here, all computed in this file independently of the solver:
//  - exact overlaps for spheres (r_A + r_B - |r|) and for symmetric spheroid configurations;
//  - the brute-force penetration depth of two convex bodies, the minimum over unit directions d of
//    the support function of the Minkowski difference, h(d) = sqrt(d^T Q_A d) + sqrt(d^T Q_B d) -
//    d.r. min h > 0 is the penetration depth and its minimiser the contact normal; min h < 0 means
//    the bodies are separated (by -min h);
//  - dense surface sampling for the inside/outside verdict.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <optional>
#include <random>
#include <span>
#include <vector>

#include "sedpack/contact/capsule.hpp"
#include "sedpack/contact/perram_wertheim.hpp"
#include "support/penetration_depth.hpp"
#include "support/random_draws.hpp"

using namespace sedpack;

namespace {

using sedpack::testing::angle_between;
using sedpack::testing::DepthRef;
using sedpack::testing::random_unit;
using sedpack::testing::tangent_frame;
using sedpack::testing::uniform;

constexpr double kRv = 2e-3;  // equivalent radius of the paper's grains [m]
constexpr double kDeg = kPi / 180.0;

/// The brute-force penetration depth of two spheroids (support/penetration_depth.hpp).
DepthRef brute_force_depth(const OrientedSpheroid& A, const OrientedSpheroid& B) {
  return sedpack::testing::brute_force_depth([&](const Vec3& d) { return std::sqrt(A.qQ(d)); },
                                             [&](const Vec3& d) { return std::sqrt(B.qQ(d)); },
                                             B.c - A.c);
}

/// Distance along the unit direction e at which the two grains (with the given axes) just touch:
/// S(lambda) scales as |r|^2 along a fixed direction, so F(t e) = t^2 F(e) and t_c = 1/sqrt(F(e)).
double contact_distance(const Spheroid& sA, const Vec3& uA, const Spheroid& sB, const Vec3& uB,
                        const Vec3& e) {
  const OrientedSpheroid A(sA, Vec3::Zero(), uA), B(sB, e, uB);
  return 1.0 / std::sqrt(perram_wertheim(A, B).F);
}

/// Points on the surface of the grain, on a (theta, phi) grid in its body frame.
std::vector<Vec3> surface_points(const Spheroid& s, const Vec3& c, const Vec3& u, int n_theta,
                                 int n_phi) {
  Vec3 e1, e2;
  tangent_frame(u, e1, e2);
  std::vector<Vec3> pts;
  pts.reserve(static_cast<std::size_t>(n_theta * n_phi + 2));
  pts.push_back(c + s.b * u);
  pts.push_back(c - s.b * u);
  for (int i = 0; i < n_theta; ++i) {
    const double th = kPi * (i + 0.5) / n_theta;
    for (int j = 0; j < n_phi; ++j) {
      const double ph = 2.0 * kPi * j / n_phi;
      pts.push_back(c + s.a * std::sin(th) * (std::cos(ph) * e1 + std::sin(ph) * e2) +
                    s.b * std::cos(th) * u);
    }
  }
  return pts;
}

const std::array<double, 4> kAlphas{0.3, 0.5, 0.8, 1.0};

}  // namespace

// ---------------------------------------------------------------------------------------------
// Exact cases
// ---------------------------------------------------------------------------------------------

// Spheres: xi_n = r_A + r_B - |r| exactly (docs/PHYSICS.md section 3), any radii, any direction.
TEST(PerramWertheim, SpheresOverlapIsSumOfRadiiMinusDistance) {
  std::mt19937_64 rng(11);
  for (int i = 0; i < 500; ++i) {
    const double rA = uniform(rng, 0.5e-3, 3e-3), rB = uniform(rng, 0.5e-3, 3e-3);
    const double dist = (rA + rB) * uniform(rng, 0.05, 0.999);
    const Vec3 e = random_unit(rng);
    const OrientedSpheroid A(Spheroid{rA, rA}, Vec3(1e-3, -2e-3, 5e-2), random_unit(rng));
    const OrientedSpheroid B(Spheroid{rB, rB}, A.c + dist * e, random_unit(rng));
    const PWContact c = perram_wertheim(A, B);
    const double expect = rA + rB - (B.c - A.c).norm();
    ASSERT_TRUE(c.touching);
    ASSERT_NEAR(c.overlap, expect, 1e-12 * expect) << "pair " << i;
    ASSERT_LT((c.normal - e).norm(), 1e-12);
    // The contact point is the midpoint of the two surface points on the line of centres.
    const Vec3 mid = A.c + 0.5 * ((rA) + (dist - rB)) * e;
    ASSERT_LT((c.point - mid).norm(), 1e-12 * rA);
  }
  // Separated spheres: not touching, F = |r|^2 / (r_A + r_B)^2 and overlap < 0.
  const OrientedSpheroid A(Spheroid{1e-3, 1e-3}, Vec3::Zero(), Vec3::UnitZ());
  const OrientedSpheroid B(Spheroid{2e-3, 2e-3}, Vec3(0, 3.3e-3, 0), Vec3::UnitX());
  const PWContact c = perram_wertheim(A, B);
  EXPECT_FALSE(c.touching);
  EXPECT_NEAR(c.F, 3.3 * 3.3 / 9.0, 1e-13);
  EXPECT_NEAR(c.overlap, -0.3e-3, 1e-15);
}

// Parallel spheroids side by side (axes along z, centres apart along x): xi_n = 2a - d, n = e_x.
// End to end (axes and centre line along z): xi_n = 2b - d. T-shape (A along z, B along x,
// centres along x): xi_n = a + b - d. All exact by symmetry. Tolerance: 1e-12 relative, plus
// 1e-14 b absolute: near contact xi_n ~ (1 - F) b, and F carries rounding errors of O(10 eps).
TEST(PerramWertheim, SymmetricSpheroidConfigurationsAreExact) {
  for (const double alpha : kAlphas) {
    const Spheroid s = Spheroid::from_equivalent_radius(kRv, alpha);
    for (const double frac : {0.999, 0.99, 0.9, 0.6}) {
      {
        const double d = 2.0 * s.a * frac;
        const OrientedSpheroid A(s, Vec3(0.01, 0.02, 0.03), Vec3::UnitZ());
        const OrientedSpheroid B(s, A.c + Vec3(d, 0, 0), Vec3::UnitZ());
        const PWContact c = perram_wertheim(A, B);
        EXPECT_TRUE(c.touching);
        EXPECT_NEAR(c.overlap, 2.0 * s.a - d, 1e-12 * (2.0 * s.a - d) + 1e-14 * s.b)
            << alpha << " " << frac;
        EXPECT_LT((c.normal - Vec3::UnitX()).norm(), 1e-12);
      }
      {
        const double d = 2.0 * s.b * frac;
        const OrientedSpheroid A(s, Vec3(0.01, 0.02, 0.03), Vec3::UnitZ());
        const OrientedSpheroid B(s, A.c + Vec3(0, 0, d), -Vec3::UnitZ());
        const PWContact c = perram_wertheim(A, B);
        EXPECT_TRUE(c.touching);
        EXPECT_NEAR(c.overlap, 2.0 * s.b - d, 1e-12 * (2.0 * s.b - d) + 1e-14 * s.b)
            << alpha << " " << frac;
        EXPECT_LT((c.normal - Vec3::UnitZ()).norm(), 1e-12);
        EXPECT_LT((c.point - (A.c + 0.5 * d * Vec3::UnitZ())).norm(), 1e-12 * s.b);
      }
      {
        const double d = (s.a + s.b) * frac;
        const OrientedSpheroid A(s, Vec3::Zero(), Vec3::UnitZ());
        const OrientedSpheroid B(s, Vec3(d, 0, 0), Vec3::UnitX());
        const PWContact c = perram_wertheim(A, B);
        EXPECT_TRUE(c.touching);
        EXPECT_NEAR(c.overlap, s.a + s.b - d, 1e-12 * (s.a + s.b - d) + 1e-14 * s.b)
            << alpha << " " << frac;
        EXPECT_LT((c.normal - Vec3::UnitX()).norm(), 1e-12);
      }
    }
  }
}

// Swapping A and B, moving or rotating the whole pair, and scaling it must not change the
// physics: overlap and contact point are the same, the normal flips, lambda -> 1 - lambda.
TEST(PerramWertheim, InvariantUnderSwapTranslationRotationAndScale) {
  std::mt19937_64 rng(5);
  for (int i = 0; i < 300; ++i) {
    const Spheroid sA = Spheroid::from_equivalent_radius(kRv, kAlphas[i % 4]);
    const Spheroid sB = Spheroid::from_equivalent_radius(kRv, kAlphas[(i / 4) % 4]);
    const Vec3 uA = random_unit(rng), uB = random_unit(rng), e = random_unit(rng);
    const double tc = contact_distance(sA, uA, sB, uB, e);
    const double t = tc * uniform(rng, 0.85, 1.05);
    const OrientedSpheroid A(sA, Vec3::Zero(), uA), B(sB, t * e, uB);
    const PWContact c = perram_wertheim(A, B);
    const PWContact s = perram_wertheim(B, A);
    const double tol = 1e-11 * kRv;
    ASSERT_NEAR(s.overlap, c.overlap, tol);
    ASSERT_LT((s.normal + c.normal).norm(), 1e-9);
    ASSERT_LT((s.point - c.point).norm(), tol);
    ASSERT_NEAR(s.lambda, 1.0 - c.lambda, 1e-9);
    ASSERT_NEAR(s.F, c.F, 1e-12 * c.F);

    const Eigen::Matrix3d R = Eigen::AngleAxisd(uniform(rng, 0, kPi), random_unit(rng)).matrix();
    const Vec3 shift(0.05, -0.02, 0.3);
    const OrientedSpheroid A2(sA, R * A.c + shift, R * uA), B2(sB, R * B.c + shift, R * uB);
    const PWContact m = perram_wertheim(A2, B2);
    ASSERT_NEAR(m.overlap, c.overlap, tol);
    ASSERT_LT((m.normal - R * c.normal).norm(), 1e-9);
    ASSERT_LT((m.point - (R * c.point + shift)).norm(), 1e-9 * kRv);

    const double k = 37.0;
    const Spheroid bigA{k * sA.a, k * sA.b}, bigB{k * sB.a, k * sB.b};
    const PWContact z =
        perram_wertheim(OrientedSpheroid(bigA, k * A.c, uA), OrientedSpheroid(bigB, k * B.c, uB));
    ASSERT_NEAR(z.overlap, k * c.overlap, k * tol);
    ASSERT_NEAR(z.F, c.F, 1e-12 * c.F);
  }
}

// ---------------------------------------------------------------------------------------------
// Random pairs against the brute-force penetration depth
// ---------------------------------------------------------------------------------------------

// PW linear overlap and normal against the brute-force penetration depth (docs/PHYSICS.md
// section 3): within 1 % and 2 degrees for overlaps up to 0.05 a, 3 % and 4 degrees up to 0.2 a.
// Exception, measured and reported: for alpha = 0.3 the linear overlap xi_n (the chord along n
// through the PW point) is systematically smaller than the penetration depth, by up to about
// 0.2 x depth / a (1.03 % at 0.05 a, 3.8 % at 0.2 a in 2000 random pairs); there the tolerances
// are 1.5 % and 4.5 %. The deviation is a property of the overlap's definition, not of the solver
// (it vanishes for spheres and is below 0.2 % for alpha = 0.8).
namespace {

/// Tolerances of expect_depth_matches_brute_force: relative overlap error and normal angle for
/// overlaps up to 0.05 r (small) and 0.2 r (large), r the smaller inscribed radius.
struct DepthTolerance {
  double small, large, angle_small, angle_large;
};

/// `per_bin` random touching pairs of each overlap class for grains sA and sB: PW's overlap and
/// normal against the brute-force penetration depth; prints the largest errors.
void expect_depth_matches_brute_force(const Spheroid& sA, const Spheroid& sB, int per_bin,
                                      const DepthTolerance& tol, std::mt19937_64& rng) {
  const double r = std::min(sA.inscribed_radius(), sB.inscribed_radius());
  const double alphaA = sA.aspect_ratio(), alphaB = sB.aspect_ratio();
  int n_small = 0, n_large = 0;
  double err_small = 0, err_large = 0, ang_small = 0, ang_large = 0;
  while (n_small < per_bin || n_large < per_bin) {
    const Vec3 uA = random_unit(rng), uB = random_unit(rng), e = random_unit(rng);
    // Overlap along e up to 0.25 r; the penetration depth is at most that.
    const double t = contact_distance(sA, uA, sB, uB, e) - uniform(rng, 0.0, 0.25 * r);
    const OrientedSpheroid A(sA, Vec3(0.0, 0.0, 0.01), uA), B(sB, A.c + t * e, uB);
    const DepthRef ref = brute_force_depth(A, B);
    if (ref.depth < 1e-6 * r || ref.depth > 0.2 * r) continue;
    const bool small = ref.depth <= 0.05 * r;
    if (small ? n_small >= per_bin : n_large >= per_bin) continue;
    const PWContact c = perram_wertheim(A, B);
    ASSERT_TRUE(c.touching);
    const double err = std::fabs(c.overlap - ref.depth) / ref.depth;
    const double ang = angle_between(c.normal, ref.normal);
    (small ? n_small : n_large) += 1;
    double& e_max = small ? err_small : err_large;
    double& a_max = small ? ang_small : ang_large;
    e_max = std::max(e_max, err);
    a_max = std::max(a_max, ang);
    ASSERT_LT(err, small ? tol.small : tol.large)
        << "alpha " << alphaA << ", " << alphaB << " depth/r " << ref.depth / r;
    ASSERT_LT(ang, small ? tol.angle_small : tol.angle_large)
        << "alpha " << alphaA << ", " << alphaB << " depth/r " << ref.depth / r;
  }
  std::printf(
      "[ info ] alpha %.1f, %.1f: max rel. overlap error %.2e (<=0.05r), %.2e (<=0.2r); max "
      "normal angle %.3f deg, %.3f deg\n",
      alphaA, alphaB, err_small, err_large, ang_small / kDeg, ang_large / kDeg);
}

}  // namespace

TEST(PerramWertheim, RandomPairsMatchBruteForcePenetrationDepth) {
  std::mt19937_64 rng(2024);
  for (const double alpha : kAlphas) {
    const Spheroid s = Spheroid::from_equivalent_radius(kRv, alpha);
    const double small = alpha < 0.4 ? 0.015 : 0.01, large = alpha < 0.4 ? 0.045 : 0.03;
    expect_depth_matches_brute_force(s, s, 150, {small, large, 2.0 * kDeg, 4.0 * kDeg}, rng);
  }
}

// Oblate grains (alpha = a/b > 1, b the short semi-axis along u) and mixed prolate-oblate pairs,
// the same check. Tolerances as for prolate grains of the same anisotropy (alpha = 3 is as
// elongated as 1/3); alpha = 5, the flattest grain the config allows, measured: overlap within
// 2.0 % and 6.8 %, normal within 1.3 and 6.3 degrees.
TEST(PerramWertheim, OblateAndMixedPairsMatchBruteForcePenetrationDepth) {
  std::mt19937_64 rng(2025);
  const std::array<std::pair<double, double>, 6> cases{
      {{1.5, 1.5}, {2.0, 2.0}, {3.0, 3.0}, {5.0, 5.0}, {0.5, 2.0}, {1.0, 3.0}}};
  for (const auto& [alphaA, alphaB] : cases) {
    const double worst = std::max(std::max(alphaA, 1.0 / alphaA), std::max(alphaB, 1.0 / alphaB));
    const DepthTolerance tol = worst > 4.0   ? DepthTolerance{0.03, 0.09, 4.0 * kDeg, 8.0 * kDeg}
                               : worst > 2.5 ? DepthTolerance{0.015, 0.045, 2.0 * kDeg, 4.0 * kDeg}
                                             : DepthTolerance{0.01, 0.03, 2.0 * kDeg, 4.0 * kDeg};
    expect_depth_matches_brute_force(Spheroid::from_equivalent_radius(kRv, alphaA),
                                     Spheroid::from_equivalent_radius(kRv, alphaB), 100, tol, rng);
  }
}

// touching <=> F < 1, against a dense inside/outside check of surface points (points of dA
// inside B or points of dB inside A). Pairs are kept only when the brute-force signed depth
// says they are clearly in or out (by 3 % of a), so the sampling verdict is reliable.
TEST(PerramWertheim, TouchingIffFLessThanOneAgainstSurfaceSampling) {
  std::mt19937_64 rng(77);
  int n_in = 0, n_out = 0;
  for (int i = 0; n_in + n_out < 160; ++i) {
    const Spheroid sA = Spheroid::from_equivalent_radius(kRv, kAlphas[i % 4]);
    const Spheroid sB = Spheroid::from_equivalent_radius(kRv, kAlphas[(i / 4) % 4]);
    const Vec3 uA = random_unit(rng), uB = random_unit(rng), e = random_unit(rng);
    const double t = contact_distance(sA, uA, sB, uB, e) * uniform(rng, 0.92, 1.08);
    const OrientedSpheroid A(sA, Vec3::Zero(), uA), B(sB, t * e, uB);
    const double margin = 0.03 * std::min(sA.a, sB.a);
    const DepthRef ref = brute_force_depth(A, B);
    if (std::fabs(ref.depth) < margin) continue;
    bool inside = false;
    for (const Vec3& p : surface_points(sA, A.c, uA, 400, 200)) {
      if (B.qM(p - B.c) <= 1.0) {
        inside = true;
        break;
      }
    }
    if (!inside) {
      for (const Vec3& p : surface_points(sB, B.c, uB, 400, 200)) {
        if (A.qM(p - A.c) <= 1.0) {
          inside = true;
          break;
        }
      }
    }
    // The two references must agree with each other, or the sampling was too coarse.
    ASSERT_EQ(inside, ref.depth > 0.0) << "pair " << i;
    const PWContact c = perram_wertheim(A, B);
    ASSERT_EQ(c.touching, inside) << "pair " << i << " F = " << c.F;
    ASSERT_EQ(c.touching, c.F < 1.0);
    ASSERT_EQ(c.touching, c.overlap > 0.0);
    (inside ? n_in : n_out)++;
  }
  EXPECT_GT(n_in, 40);
  EXPECT_GT(n_out, 40);
}

// ---------------------------------------------------------------------------------------------
// Bounding capsule
// ---------------------------------------------------------------------------------------------

// Segment distance against a brute-force minimum over a fine (s, t) grid, including parallel
// and zero-length segments.
TEST(Capsule, SegmentDistanceMatchesBruteForce) {
  std::mt19937_64 rng(3);
  for (int i = 0; i < 200; ++i) {
    const Vec3 p = Vec3::Random(), q = Vec3::Random();
    Vec3 d1 = uniform(rng, 0.0, 1.0) * random_unit(rng);
    Vec3 d2 = uniform(rng, 0.0, 1.0) * random_unit(rng);
    if (i % 5 == 1) d2 = uniform(rng, -2.0, 2.0) * d1;  // parallel
    if (i % 7 == 2) d1.setZero();                       // a point
    if (i % 11 == 3) d2.setZero();
    const double exact = std::sqrt(segment_distance_squared(p, d1, q, d2));
    double brute = 1e300;
    constexpr int n = 400;
    for (int a = 0; a <= n; ++a) {
      const Vec3 P = p + (2.0 * a / n - 1.0) * d1;
      for (int b = 0; b <= n; ++b) {
        brute = std::min(brute, (P - q - (2.0 * b / n - 1.0) * d2).squaredNorm());
      }
    }
    brute = std::sqrt(brute);
    // The grid minimum is an upper bound within half a grid step of the true minimum.
    ASSERT_LE(exact, brute + 1e-12) << "pair " << i;
    ASSERT_GE(exact, brute - (d1.norm() + d2.norm()) / n - 1e-12) << "pair " << i;
  }
}

namespace {

/// Pair i of a bounding-volume test: grains of aspect ratios alphas[i % n] and
/// alphas[(i / n) % n] at random orientations, touching mostly by a grazing contact (the hard case
/// for a bounding volume), some deeply; nullopt when PW finds the pair apart.
struct RandomPair {
  Spheroid sA, sB;
  OrientedSpheroid A, B;
};
std::optional<RandomPair> random_touching_pair(std::span<const double> alphas, int i,
                                               std::mt19937_64& rng) {
  const auto n = static_cast<int>(alphas.size());
  const Spheroid sA =
      Spheroid::from_equivalent_radius(kRv, alphas[static_cast<std::size_t>(i % n)]);
  const Spheroid sB =
      Spheroid::from_equivalent_radius(kRv, alphas[static_cast<std::size_t>((i / n) % n)]);
  const Vec3 uA = random_unit(rng), uB = random_unit(rng), e = random_unit(rng);
  const double f = i % 2 ? 1.0 - 1e-6 * uniform(rng, 0.0, 1.0) : uniform(rng, 0.0, 1.0);
  const double t = contact_distance(sA, uA, sB, uB, e) * f;
  const OrientedSpheroid A(sA, Vec3(0.01, 0.02, 0.03), uA), B(sB, A.c + t * e, uB);
  if (!perram_wertheim(A, B).touching) return std::nullopt;
  return RandomPair{sA, sB, A, B};
}

}  // namespace

// The capsule filter never rejects a pair that PW says touches (1e5 random pairs, mixed aspect
// ratios), and rejects most non-touching pairs within 1.1 bounding diameters (2.2 b) of each other.
TEST(Capsule, NeverRejectsTouchingPairsAndRejectsMostFarPairs) {
  std::mt19937_64 rng(99);
  int touching = 0;
  for (int i = 0; i < 100000; ++i) {
    const auto pair = random_touching_pair(kAlphas, i, rng);
    if (!pair) continue;
    const auto& [sA, sB, A, B] = *pair;
    ++touching;
    ASSERT_TRUE(capsules_overlap(A.c, A.u, sA.capsule_half_length(), sA.capsule_radius(), B.c, B.u,
                                 sB.capsule_half_length(), sB.capsule_radius()))
        << "pair " << i;
  }
  EXPECT_GT(touching, 99000);

  for (const double alpha : kAlphas) {
    const Spheroid s = Spheroid::from_equivalent_radius(kRv, alpha);
    int far = 0, rejected = 0;
    for (int i = 0; i < 20000; ++i) {
      const Vec3 uA = random_unit(rng), uB = random_unit(rng), e = random_unit(rng);
      const double tc = contact_distance(s, uA, s, uB, e);
      // Pairs a Verlet list with a skin of 10 % of the bounding diameter would pass.
      const double t = uniform(rng, tc, 1.1 * 2.0 * s.b);
      const OrientedSpheroid A(s, Vec3::Zero(), uA), B(s, t * e, uB);
      if (perram_wertheim(A, B).touching) continue;
      ++far;
      rejected += !capsules_overlap(A.c, uA, s.capsule_half_length(), s.capsule_radius(), B.c, uB,
                                    s.capsule_half_length(), s.capsule_radius());
    }
    const double frac = static_cast<double>(rejected) / far;
    std::printf(
        "[ info ] alpha %.1f: capsule rejects %.1f %% of %d non-touching pairs within "
        "1.1 x 2b\n",
        alpha, 100.0 * frac, far);
    // For spheres the capsule is the sphere itself: only pairs within rounding of contact pass.
    if (alpha == 1.0) {
      EXPECT_GE(rejected, far - 2);
    }
    EXPECT_GT(frac, 0.5) << "alpha " << alpha;
  }
}

// The oblate grain's bound (its capsule is its bounding sphere; slab_apart adds the slab
// |u . (x - c)| <= b) never rejects a touching pair: 10^5 random pairs of prolate, spherical and
// oblate grains, mostly grazing. And the slab removes most of the far pairs that the bounding
// spheres alone would keep.
TEST(Capsule, OblateBoundNeverRejectsTouchingPairsAndTheSlabTightensIt) {
  std::mt19937_64 rng(101);
  const std::array<double, 7> alphas{0.3, 0.5, 1.0, 1.5, 2.0, 3.0, 5.0};
  const auto rejects = [](const Spheroid& sA, const OrientedSpheroid& A, const Spheroid& sB,
                          const OrientedSpheroid& B, double margin) {
    const Vec3 d = B.c - A.c;
    if (!capsules_overlap(A.c, A.u, sA.capsule_half_length(), sA.capsule_radius(), B.c, B.u,
                          sB.capsule_half_length(), sB.capsule_radius(), margin)) {
      return true;
    }
    return (sA.is_oblate() && slab_apart(d, A.u, sA.b, B.u, sB.a, sB.b, margin)) ||
           (sB.is_oblate() && slab_apart(-d, B.u, sB.b, A.u, sA.a, sA.b, margin));
  };
  int touching = 0;
  for (int i = 0; i < 100000; ++i) {
    const auto pair = random_touching_pair(alphas, i, rng);
    if (!pair) continue;
    const auto& [sA, sB, A, B] = *pair;
    ++touching;
    ASSERT_FALSE(rejects(sA, A, sB, B, 0.0))
        << "pair " << i << " alpha " << sA.aspect_ratio() << ", " << sB.aspect_ratio();
  }
  EXPECT_GT(touching, 99000);

  for (const double alpha : {2.0, 3.0, 5.0}) {
    const Spheroid s = Spheroid::from_equivalent_radius(kRv, alpha);
    int far = 0, by_slab = 0, by_sphere = 0;
    for (int i = 0; i < 20000; ++i) {
      const Vec3 uA = random_unit(rng), uB = random_unit(rng), e = random_unit(rng);
      const double tc = contact_distance(s, uA, s, uB, e);
      // Pairs whose bounding spheres are within 10 % of the bounding diameter of touching.
      const double t = uniform(rng, tc, 1.1 * 2.0 * s.bounding_radius());
      const OrientedSpheroid A(s, Vec3::Zero(), uA), B(s, t * e, uB);
      if (perram_wertheim(A, B).touching) continue;
      ++far;
      by_slab += rejects(s, A, s, B, 0.0);
      by_sphere += (B.c - A.c).norm() >= 2.0 * s.bounding_radius();
    }
    const double gain = static_cast<double>(by_slab - by_sphere) / far;
    std::printf(
        "[ info ] alpha %.1f: of %d non-touching pairs the bounding spheres reject %.1f %%, "
        "spheres and slabs %.1f %%\n",
        alpha, far, 100.0 * by_sphere / far, 100.0 * by_slab / far);
    EXPECT_GT(gain, 0.2) << "alpha " << alpha;
  }
}

// ---------------------------------------------------------------------------------------------
// Convergence
// ---------------------------------------------------------------------------------------------

// Cold starts converge within the iteration cap for every pair (bisection fallbacks counted);
// warm starts after a small move (1e-3 a translation, 1e-3 rad rotation, typical of one time
// step) need <= 3 Newton iterations on average and give the cold-start answer.
TEST(PerramWertheim, ColdStartConvergesAndWarmStartIsCheap) {
  std::mt19937_64 rng(8);
  const PWSettings settings;
  long cold_iters = 0, warm_iters = 0, bisections = 0, warm_bisections = 0;
  int max_cold = 0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const Spheroid sA = Spheroid::from_equivalent_radius(kRv, kAlphas[i % 4]);
    const Spheroid sB = Spheroid::from_equivalent_radius(kRv, kAlphas[(i / 4) % 4]);
    const Vec3 uA = random_unit(rng), uB = random_unit(rng), e = random_unit(rng);
    // Touching and near-miss pairs, and a few far ones.
    const double t = contact_distance(sA, uA, sB, uB, e) * uniform(rng, 0.5, i % 10 ? 1.1 : 3.0);
    const OrientedSpheroid A(sA, Vec3::Zero(), uA), B(sB, t * e, uB);
    const PWContact cold = perram_wertheim(A, B);
    ASSERT_LT(cold.iterations, settings.max_iterations) << "pair " << i;
    ASSERT_TRUE(std::isfinite(cold.overlap) && std::isfinite(cold.lambda));
    cold_iters += cold.iterations;
    max_cold = std::max(max_cold, cold.iterations);
    bisections += cold.bisections;

    const Vec3 dx = 1e-3 * sA.a * random_unit(rng);
    const Quat qA(Eigen::AngleAxisd(1e-3, random_unit(rng)));
    const Quat qB(Eigen::AngleAxisd(1e-3, random_unit(rng)));
    const OrientedSpheroid A2(sA, A.c + dx, qA * uA), B2(sB, B.c, qB * uB);
    const PWContact warm = perram_wertheim(A2, B2, cold.lambda);
    const PWContact ref = perram_wertheim(A2, B2);
    warm_iters += warm.iterations;
    warm_bisections += warm.bisections;
    ASSERT_NEAR(warm.lambda, ref.lambda, 1e-9);
    ASSERT_NEAR(warm.overlap, ref.overlap, 1e-12 * kRv);
    ASSERT_LT((warm.normal - ref.normal).norm(), 1e-9);
  }
  const double mean_warm = static_cast<double>(warm_iters) / n;
  std::printf(
      "[ info ] cold start: mean %.2f iterations, max %d, %ld bisection fallbacks in %d "
      "pairs; warm start: mean %.2f iterations, %ld bisections\n",
      static_cast<double>(cold_iters) / n, max_cold, bisections, n, mean_warm, warm_bisections);
  EXPECT_LE(mean_warm, 3.0);
}

// The contact point, normal and overlap change continuously as B turns in small steps: no step
// of 1e-4 rad moves them by more than 20 times the step (a jump between branches of the
// solution would move them by O(1)).
TEST(PerramWertheim, ContactChangesContinuouslyUnderSmallRotations) {
  std::mt19937_64 rng(21);
  const double dth = 1e-4;
  for (int pair = 0; pair < 24; ++pair) {
    const Spheroid sA = Spheroid::from_equivalent_radius(kRv, kAlphas[pair % 4]);
    const Spheroid sB = Spheroid::from_equivalent_radius(kRv, kAlphas[(pair / 4) % 4]);
    const Vec3 uA = random_unit(rng), uB0 = random_unit(rng), e = random_unit(rng);
    const Vec3 axis = random_unit(rng);
    const double t = contact_distance(sA, uA, sB, uB0, e) * (pair % 2 ? 0.999 : 0.95);
    const OrientedSpheroid A(sA, Vec3::Zero(), uA);
    PWContact prev;
    double lambda = -1.0;
    double max_dn = 0, max_dp = 0, max_dxi = 0;
    for (int k = 0; k <= 2000; ++k) {
      const Vec3 uB = Eigen::AngleAxisd(k * dth, axis) * uB0;
      const PWContact c = perram_wertheim(A, OrientedSpheroid(sB, t * e, uB), lambda);
      lambda = c.lambda;
      ASSERT_NEAR(c.normal.norm(), 1.0, 1e-12);
      if (k > 0) {
        max_dn = std::max(max_dn, (c.normal - prev.normal).norm() / dth);
        max_dp = std::max(max_dp, (c.point - prev.point).norm() / (sB.b * dth));
        max_dxi = std::max(max_dxi, std::fabs(c.overlap - prev.overlap) / (sB.b * dth));
      }
      prev = c;
    }
    EXPECT_LT(max_dn, 20.0) << "pair " << pair;
    EXPECT_LT(max_dp, 20.0) << "pair " << pair;
    EXPECT_LT(max_dxi, 20.0) << "pair " << pair;
  }
}

// ---------------------------------------------------------------------------------------------
// Degenerate inputs
// ---------------------------------------------------------------------------------------------

namespace {
void expect_defined(const PWContact& c, double bound) {
  EXPECT_TRUE(std::isfinite(c.F) && std::isfinite(c.lambda) && std::isfinite(c.overlap));
  EXPECT_TRUE(c.normal.allFinite() && c.point.allFinite() && c.pw_point.allFinite());
  EXPECT_NEAR(c.normal.norm(), 1.0, 1e-12);
  EXPECT_TRUE(c.touching);
  EXPECT_GT(c.overlap, 0.0);
  EXPECT_LE(c.overlap, bound);  // the two chords along n are at most 2 b_A + 2 b_B long
  EXPECT_GE(c.lambda, 0.0);
  EXPECT_LE(c.lambda, 1.0);
}
}  // namespace

TEST(PerramWertheim, DegenerateInputsGiveFiniteDefinedResults) {
  for (const double alpha : kAlphas) {
    const Spheroid s = Spheroid::from_equivalent_radius(kRv, alpha);
    const double bound = 4.0 * s.b;
    const Vec3 uA = Vec3(1, 2, 3).normalized(), uB = Vec3(-2, 1, 0.5).normalized();
    // Coincident centres.
    {
      const PWContact c = perram_wertheim(OrientedSpheroid(s, Vec3(0.1, 0.2, 0.3), uA),
                                          OrientedSpheroid(s, Vec3(0.1, 0.2, 0.3), uB));
      expect_defined(c, bound);
      EXPECT_NEAR(c.F, 0.0, 1e-300);
    }
    // Centres a hair apart, just above the coincidence threshold, and deep overlaps.
    for (const double d : {1e-11, 1e-9, 1e-6, 1e-3, 0.1, 0.5}) {
      const Vec3 e = Vec3(0.3, -0.4, 0.5).normalized();
      const PWContact c = perram_wertheim(OrientedSpheroid(s, Vec3::Zero(), uA),
                                          OrientedSpheroid(s, d * s.a * e, uB));
      expect_defined(c, bound);
      const PWContact w = perram_wertheim(OrientedSpheroid(s, Vec3::Zero(), uA),
                                          OrientedSpheroid(s, d * s.a * e, uB), 0.999999);
      expect_defined(w, bound);
      EXPECT_NEAR(w.overlap, c.overlap, 1e-9 * s.a) << "d " << d;
    }
    // Identical orientation (the 2x2 system is singular in its off-diagonal structure).
    const PWContact c = perram_wertheim(OrientedSpheroid(s, Vec3::Zero(), uA),
                                        OrientedSpheroid(s, 1.5 * s.a * uB, uA));
    expect_defined(c, bound);
  }
  // Very different sizes: lambda* close to 0 or 1.
  const Spheroid big = Spheroid::from_equivalent_radius(1.0, 0.3);
  const Spheroid tiny{1e-4, 1e-4};
  const PWContact c =
      perram_wertheim(OrientedSpheroid(big, Vec3::Zero(), Vec3::UnitZ()),
                      OrientedSpheroid(tiny, Vec3(big.a + 0.5e-4, 0, 0), Vec3::UnitX()));
  expect_defined(c, 4.0 * big.b);
  EXPECT_NEAR(c.overlap, 0.5e-4, 1e-9);
  // Warm-start guesses outside (0, 1) mean a cold start.
  const Spheroid s = Spheroid::from_equivalent_radius(kRv, 0.5);
  const OrientedSpheroid A(s, Vec3::Zero(), Vec3::UnitX()), B(s, Vec3(0, 0, 2.5e-3), Vec3::UnitY());
  for (const double g : {-1.0, 0.0, 1.0, 2.0, std::nan("")}) {
    const PWContact w = perram_wertheim(A, B, g);
    EXPECT_NEAR(w.overlap, perram_wertheim(A, B).overlap, 1e-15);
  }
}
