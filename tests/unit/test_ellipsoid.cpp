// Triaxial ellipsoids (docs/PHYSICS.md, "Triaxial ellipsoids"): the geometry of
// geometry/ellipsoid.hpp against numerical integration, Monte Carlo and published values, and the
// 3x3 Perram-Wertheim solver against the spheroid solver (for spheroids), exact sphere overlaps
// and the brute-force penetration depth (for triaxial pairs); the EllipsoidShape policy
// (engine/shape_policy.hpp) against SpheroidShape on spheroids and its floor contact against the
// tangency conditions.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <random>

#include "sedpack/contact/perram_wertheim.hpp"
#include "sedpack/contact/perram_wertheim_3x3.hpp"
#include "sedpack/engine/shape_policy.hpp"
#include "sedpack/geometry/ellipsoid.hpp"
#include "sedpack/geometry/spheroid.hpp"
#include "support/penetration_depth.hpp"
#include "support/random_draws.hpp"

using namespace sedpack;
using sedpack::testing::angle_between;
using sedpack::testing::random_unit;
using sedpack::testing::uniform;

namespace {

constexpr double kRv = 2e-3;
constexpr double kDeg = kPi / 180.0;

/// Triaxial test shapes (x, y, z ratios): mildly and strongly anisotropic, and with the longest
/// axis along x, y or z.
const std::array<std::array<double, 3>, 4> kRatios = {
    {{1.0, 0.8, 0.6}, {1.0, 0.7, 0.5}, {0.5, 1.0, 0.7}, {0.4, 0.6, 1.0}}};

Mat3 random_rotation(std::mt19937_64& rng) {
  std::normal_distribution<double> g;
  return quaternion_from_gaussians(g(rng), g(rng), g(rng), g(rng)).toRotationMatrix();
}

/// Surface area by the midpoint rule over the (theta, phi) parametrisation; the integrand is
/// smooth and periodic in phi.
double surface_area_by_quadrature(const Ellipsoid& e, int n_theta, int n_phi) {
  const double a2 = e.ax * e.ax, b2 = e.ay * e.ay, c2 = e.az * e.az;
  double sum = 0.0;
  for (int i = 0; i < n_theta; ++i) {
    const double th = kPi * (i + 0.5) / n_theta;
    const double s = std::sin(th), c = std::cos(th);
    for (int j = 0; j < n_phi; ++j) {
      const double ph = 2.0 * kPi * (j + 0.5) / n_phi;
      const double cp = std::cos(ph), sp = std::sin(ph);
      sum += s * std::sqrt(b2 * c2 * s * s * cp * cp + a2 * c2 * s * s * sp * sp + a2 * b2 * c * c);
    }
  }
  return sum * (kPi / n_theta) * (2.0 * kPi / n_phi);
}

}  // namespace

// Carlson's own test values (Numer. Algorithms 10 (1995) 13, section 3).
TEST(Ellipsoid, CarlsonIntegralsMatchPublishedValues) {
  EXPECT_NEAR(carlson_rf(1.0, 2.0, 0.0), 1.3110287771461, 1e-12);
  EXPECT_NEAR(carlson_rf(2.0, 3.0, 4.0), 0.58408284167715, 1e-13);
  EXPECT_NEAR(carlson_rd(0.0, 2.0, 1.0), 1.7972103521034, 1e-12);
  EXPECT_NEAR(carlson_rd(2.0, 3.0, 4.0), 0.16510527294261, 1e-13);
  // Symmetric arguments: R_F(x, x, x) = x^-1/2, R_D(x, x, x) = x^-3/2.
  EXPECT_NEAR(carlson_rf(4.0, 4.0, 4.0), 0.5, 1e-15);
  EXPECT_NEAR(carlson_rd(4.0, 4.0, 4.0), 0.125, 1e-15);
}

TEST(Ellipsoid, VolumeAndInertiaMatchTheEquivalentSphereAndMonteCarlo) {
  std::mt19937_64 rng(11);
  for (const auto& ratios : kRatios) {
    const Ellipsoid e = Ellipsoid::from_equivalent_radius(kRv, ratios);
    EXPECT_NEAR(e.volume(), 4.0 / 3.0 * kPi * kRv * kRv * kRv, 1e-14 * e.volume());
    EXPECT_NEAR(e.equivalent_radius(), kRv, 1e-15);
    EXPECT_NEAR(e.ax / e.az, ratios[0] / ratios[2], 1e-14);
    // Monte Carlo in the bounding box: volume fraction and the second moments.
    const int n = 400000;
    int inside = 0;
    Vec3 m2 = Vec3::Zero();  // sum of (x^2, y^2, z^2) over the points inside
    for (int k = 0; k < n; ++k) {
      const Vec3 p(uniform(rng, -e.ax, e.ax), uniform(rng, -e.ay, e.ay), uniform(rng, -e.az, e.az));
      if (!e.contains(Vec3::Zero(), Mat3::Identity(), p)) continue;
      ++inside;
      m2 += p.cwiseAbs2();
    }
    const double box = 8.0 * e.ax * e.ay * e.az;
    const double frac = static_cast<double>(inside) / n;
    EXPECT_NEAR(frac * box, e.volume(), 4.0 * std::sqrt(frac * (1 - frac) / n) * box);
    // Unit mass: I_xx = <y^2 + z^2>, ... over the volume.
    const Vec3 mean2 = m2 / inside;
    const Vec3 I = e.body_inertia(1.0);
    EXPECT_NEAR(I.x(), mean2.y() + mean2.z(), 6e-3 * I.x());
    EXPECT_NEAR(I.y(), mean2.x() + mean2.z(), 6e-3 * I.y());
    EXPECT_NEAR(I.z(), mean2.x() + mean2.y(), 6e-3 * I.z());
  }
}

// Against the spheroid's closed forms (ax = ay: prolate and oblate) and, for triaxial shapes,
// against quadrature of the parametrised surface.
TEST(Ellipsoid, SurfaceAreaMatchesSpheroidFormulasAndQuadrature) {
  for (const double alpha : {0.3, 0.6, 0.999, 1.0, 1.5, 3.0}) {
    const Spheroid s = Spheroid::from_equivalent_radius(kRv, alpha);
    const Ellipsoid e{s.a, s.a, s.b};
    EXPECT_NEAR(e.surface_area(), s.surface_area(), 1e-12 * s.surface_area()) << alpha;
    EXPECT_NEAR(e.sphericity(), s.sphericity(), 1e-12) << alpha;
    // The same shape with its symmetry axis along x.
    const Ellipsoid ex{s.b, s.a, s.a};
    EXPECT_NEAR(ex.surface_area(), s.surface_area(), 1e-12 * s.surface_area()) << alpha;
  }
  for (const auto& ratios : kRatios) {
    const Ellipsoid e = Ellipsoid::from_equivalent_radius(kRv, ratios);
    const double ref = surface_area_by_quadrature(e, 3000, 600);
    EXPECT_NEAR(e.surface_area(), ref, 2e-6 * ref) << ratios[0] << " " << ratios[1];
    EXPECT_LT(e.sphericity(), 1.0);
  }
}

// Shadow area along a random direction against Monte Carlo over a disc that holds the shadow:
// a ray along n through a random point of the disc hits the grain (ray_entry) or not.
TEST(Ellipsoid, ProjectedAreaMatchesMonteCarloRayHits) {
  std::mt19937_64 rng(12);
  for (const auto& ratios : kRatios) {
    const Ellipsoid e = Ellipsoid::from_equivalent_radius(kRv, ratios);
    const Mat3 R = random_rotation(rng);
    const Vec3 c(1e-3, -2e-3, 5e-3);
    for (int dir = 0; dir < 3; ++dir) {
      const Vec3 n = random_unit(rng);
      Vec3 e1, e2;
      sedpack::testing::tangent_frame(n, e1, e2);
      const double rho = e.bounding_radius();
      const int samples = 200000;
      int hits = 0;
      for (int k = 0; k < samples; ++k) {
        const double u = uniform(rng, -rho, rho), v = uniform(rng, -rho, rho);
        const Vec3 o = c + u * e1 + v * e2 - 3.0 * rho * n;
        if (e.ray_entry(c, R, o, n)) ++hits;
      }
      const double square = 4.0 * rho * rho;
      const double frac = static_cast<double>(hits) / samples;
      EXPECT_NEAR(frac * square, e.projected_area(R, n),
                  4.0 * std::sqrt(frac * (1.0 - frac) / samples) * square);
    }
    // Along a body axis the shadow is the ellipse of the two other semi-axes.
    EXPECT_NEAR(e.projected_area(R, R.col(2)), kPi * e.ax * e.ay, 1e-12 * kPi * e.ax * e.ay);
  }
}

// Support distance and point: the point is on the surface and attains the distance; no surface
// point lies further along d; the half-height is the support distance along z.
TEST(Ellipsoid, SupportFunctionBoundsEverySurfacePoint) {
  std::mt19937_64 rng(13);
  for (const auto& ratios : kRatios) {
    const Ellipsoid e = Ellipsoid::from_equivalent_radius(kRv, ratios);
    const Mat3 R = random_rotation(rng);
    const Vec3 c(0.0, 0.0, 0.01);
    const Mat3 M = e.inverse_shape_matrix(R);
    for (int k = 0; k < 20; ++k) {
      const Vec3 d = random_unit(rng);
      const double h = e.support_distance(R, d);
      const Vec3 sp = e.support_point(c, R, d);
      EXPECT_NEAR((sp - c).dot(M * (sp - c)), 1.0, 1e-12);
      EXPECT_NEAR(d.dot(sp - c), h, 1e-15);
      double best = -1.0;
      for (int s = 0; s < 2000; ++s) {
        const Vec3 body = random_unit(rng).cwiseProduct(e.semi_axes());  // a surface point
        best = std::max(best, d.dot(R * body));
      }
      EXPECT_LE(best, h * (1.0 + 1e-14));
      EXPECT_GT(best, 0.98 * h);
    }
    EXPECT_DOUBLE_EQ(e.half_height(R), e.support_distance(R, Vec3::UnitZ()));
  }
}

TEST(Ellipsoid, SlabVolumeMatchesMonteCarlo) {
  std::mt19937_64 rng(14);
  for (const auto& ratios : kRatios) {
    const Ellipsoid e = Ellipsoid::from_equivalent_radius(kRv, ratios);
    const Mat3 R = random_rotation(rng);
    const Vec3 c(0.0, 0.0, 0.01);
    const double H = e.half_height(R);
    EXPECT_NEAR(e.slab_volume(R, c.z(), c.z() - 2 * H, c.z() + 2 * H), e.volume(),
                1e-14 * e.volume());
    const double z_lo = c.z() - 0.3 * H, z_hi = c.z() + 0.8 * H;
    const double rho = e.bounding_radius();
    const int n = 400000;
    int inside = 0;
    for (int k = 0; k < n; ++k) {
      const Vec3 p = c + Vec3(uniform(rng, -rho, rho), uniform(rng, -rho, rho),
                              uniform(rng, z_lo - c.z(), z_hi - c.z()));
      if (e.contains(c, R, p)) ++inside;
    }
    const double box = 4.0 * rho * rho * (z_hi - z_lo);
    const double frac = static_cast<double>(inside) / n;
    EXPECT_NEAR(e.slab_volume(R, c.z(), z_lo, z_hi), frac * box,
                4.0 * std::sqrt(frac * (1.0 - frac) / n) * box);
  }
}

TEST(Ellipsoid, RayEntryIsOnTheSurfaceOrMisses) {
  std::mt19937_64 rng(15);
  const Ellipsoid e = Ellipsoid::from_equivalent_radius(kRv, kRatios[1]);
  const Mat3 R = random_rotation(rng);
  const Vec3 c(0.0, 0.0, 0.0);
  const Mat3 M = e.inverse_shape_matrix(R);
  int hits = 0;
  for (int k = 0; k < 2000; ++k) {
    const Vec3 o = 4.0 * kRv * random_unit(rng);
    const Vec3 d = (-o + 1.5 * kRv * random_unit(rng)).normalized();
    const auto t = e.ray_entry(c, R, o, d);
    if (!t) continue;
    ++hits;
    const Vec3 p = o + *t * d;
    EXPECT_NEAR(p.dot(M * p), 1.0, 1e-10);
    // Just before the entry the ray is outside.
    EXPECT_FALSE(e.contains(c, R, o + (*t - 1e-9) * d));
  }
  EXPECT_GT(hits, 200);
  EXPECT_EQ(e.ray_entry(c, R, Vec3::Zero(), Vec3::UnitX()), 0.0);  // starts inside
}

// For two spheroids the 3x3 solver is the spheroid solver: the same F, lambda, overlap, normal
// and contact point to rounding, touching or apart.
TEST(PerramWertheim3x3, MatchesTheSpheroidSolverForSpheroids) {
  std::mt19937_64 rng(16);
  for (const auto& [alphaA, alphaB] :
       std::array<std::pair<double, double>, 4>{{{0.6, 0.6}, {0.3, 1.0}, {2.0, 0.5}, {1.0, 1.0}}}) {
    const Spheroid sA = Spheroid::from_equivalent_radius(kRv, alphaA);
    const Spheroid sB = Spheroid::from_equivalent_radius(kRv, alphaB);
    const Ellipsoid eA{sA.a, sA.a, sA.b}, eB{sB.a, sB.a, sB.b};
    int touching = 0;
    for (int k = 0; k < 500; ++k) {
      std::normal_distribution<double> g;
      const Quat qA = quaternion_from_gaussians(g(rng), g(rng), g(rng), g(rng));
      const Quat qB = quaternion_from_gaussians(g(rng), g(rng), g(rng), g(rng));
      const Vec3 cA(0.0, 0.0, 0.01);
      const Vec3 cB = cA + uniform(rng, 0.5, 1.2) * (sA.bounding_radius() + sB.bounding_radius()) *
                               random_unit(rng);
      const OrientedSpheroid A(sA, cA, long_axis(qA)), B(sB, cB, long_axis(qB));
      const OrientedEllipsoid A3(eA, cA, qA.toRotationMatrix()), B3(eB, cB, qB.toRotationMatrix());
      const PWContact ref = perram_wertheim(A, B);
      const PWContact c = perram_wertheim_3x3(A3, B3);
      ASSERT_EQ(c.touching, ref.touching);
      EXPECT_NEAR(c.F, ref.F, 1e-11 * ref.F);
      EXPECT_NEAR(c.lambda, ref.lambda, 1e-9);
      if (ref.touching) {
        ++touching;
        EXPECT_NEAR(c.overlap, ref.overlap, 1e-9 * sA.inscribed_radius());
        EXPECT_LT(angle_between(c.normal, ref.normal), 1e-9);
        EXPECT_LT((c.point - ref.point).norm(), 1e-9 * sA.inscribed_radius());
      }
    }
    EXPECT_GT(touching, 50);
  }
}

// Two spheres: the exact overlap r_A + r_B - |r| along the centre line.
TEST(PerramWertheim3x3, SpheresGiveTheExactOverlap) {
  const Ellipsoid a{1e-3, 1e-3, 1e-3}, b{2e-3, 2e-3, 2e-3};
  for (const double d : {2.0e-3, 2.9e-3, 2.999e-3, 3.2e-3}) {
    const Vec3 e = Vec3(1.0, 2.0, -0.5).normalized();
    const OrientedEllipsoid A(a, Vec3::Zero(), Mat3::Identity()), B(b, d * e, Mat3::Identity());
    const PWContact c = perram_wertheim_3x3(A, B);
    EXPECT_EQ(c.touching, d < 3e-3);
    if (c.touching) {
      EXPECT_NEAR(c.overlap, 3e-3 - d, 1e-15);
      EXPECT_LT(angle_between(c.normal, e), 1e-12);
    }
    EXPECT_NEAR(c.F, d * d / (9e-6), 1e-12);
  }
}

// Triaxial pairs: overlap and normal against the brute-force penetration depth, with the
// spheroids' tolerances for the same anisotropy (longest over shortest semi-axis up to 2:
// within 1 % and 2 degrees for overlaps up to 0.05 r, 3 % and 4 degrees up to 0.2 r, r the
// smaller inscribed radius).
TEST(PerramWertheim3x3, TriaxialPairsMatchBruteForcePenetrationDepth) {
  std::mt19937_64 rng(17);
  for (std::size_t i = 0; i < kRatios.size(); ++i) {
    const Ellipsoid eA = Ellipsoid::from_equivalent_radius(kRv, kRatios[i]);
    const Ellipsoid eB = Ellipsoid::from_equivalent_radius(kRv, kRatios[(i + 1) % kRatios.size()]);
    const double r = std::min(eA.inscribed_radius(), eB.inscribed_radius());
    int n_small = 0, n_large = 0;
    double err_small = 0, err_large = 0, ang_small = 0, ang_large = 0;
    while (n_small < 60 || n_large < 60) {
      const Mat3 RA = random_rotation(rng), RB = random_rotation(rng);
      const Vec3 e = random_unit(rng);
      // The contact distance along e (F scales as |r|^2), then an overlap up to 0.25 r.
      const OrientedEllipsoid probeA(eA, Vec3::Zero(), RA), probeB(eB, e, RB);
      const double t_c = 1.0 / std::sqrt(perram_wertheim_3x3(probeA, probeB).F);
      const double t = t_c - uniform(rng, 0.0, 0.25 * r);
      const OrientedEllipsoid A(eA, Vec3(0.0, 0.0, 0.01), RA), B(eB, A.c + t * e, RB);
      const auto ref = sedpack::testing::brute_force_depth(
          [&](const Vec3& d) { return std::sqrt(d.dot(A.Q * d)); },
          [&](const Vec3& d) { return std::sqrt(d.dot(B.Q * d)); }, B.c - A.c);
      if (ref.depth < 1e-6 * r || ref.depth > 0.2 * r) continue;
      const bool small = ref.depth <= 0.05 * r;
      if (small ? n_small >= 60 : n_large >= 60) continue;
      const PWContact c = perram_wertheim_3x3(A, B);
      ASSERT_TRUE(c.touching);
      const double err = std::fabs(c.overlap - ref.depth) / ref.depth;
      const double ang = angle_between(c.normal, ref.normal);
      (small ? n_small : n_large) += 1;
      (small ? err_small : err_large) = std::max(small ? err_small : err_large, err);
      (small ? ang_small : ang_large) = std::max(small ? ang_small : ang_large, ang);
      ASSERT_LT(err, small ? 0.01 : 0.03) << "shape " << i << " depth/r " << ref.depth / r;
      ASSERT_LT(ang, small ? 2.0 * kDeg : 4.0 * kDeg) << "shape " << i;
    }
    std::printf(
        "[ info ] shapes %zu/%zu: max rel. overlap error %.2e (<=0.05r), %.2e (<=0.2r); max "
        "normal angle %.3f deg, %.3f deg\n",
        i, (i + 1) % kRatios.size(), err_small, err_large, ang_small / kDeg, ang_large / kDeg);
  }
}

// The bounding sphere never rejects a touching pair: F < 1 only when the centres are closer than
// the sum of the bounding radii (10^5 random pairs near contact).
TEST(PerramWertheim3x3, BoundingSpheresNeverRejectATouchingPair) {
  std::mt19937_64 rng(18);
  const Ellipsoid eA = Ellipsoid::from_equivalent_radius(kRv, kRatios[1]);
  const Ellipsoid eB = Ellipsoid::from_equivalent_radius(kRv, kRatios[3]);
  const double reach = eA.bounding_radius() + eB.bounding_radius();
  int touching = 0;
  for (int k = 0; k < 100000; ++k) {
    const Vec3 d = uniform(rng, 0.3, 1.05) * reach * random_unit(rng);
    const OrientedEllipsoid A(eA, Vec3::Zero(), random_rotation(rng)),
        B(eB, d, random_rotation(rng));
    const PWContact c = perram_wertheim_3x3(A, B);
    if (!c.touching) continue;
    ++touching;
    ASSERT_LT(d.norm(), reach);
  }
  EXPECT_GT(touching, 10000);
  // And the inscribed spheres: a pair closer than their sum always touches.
  for (int k = 0; k < 2000; ++k) {
    const Vec3 d = uniform(rng, 0.0, 0.999) * (eA.inscribed_radius() + eB.inscribed_radius()) *
                   random_unit(rng);
    const OrientedEllipsoid A(eA, Vec3::Zero(), random_rotation(rng)),
        B(eB, d, random_rotation(rng));
    ASSERT_TRUE(perram_wertheim_3x3(A, B).touching);
  }
}

// EllipsoidShape on spheroids (ax = ay) is SpheroidShape: the same pair contact (to the 3x3
// solver's agreement with the 2x2 one) and the same floor contact, for grains placed by each
// policy's body and place from the same centre and orientation.
TEST(EllipsoidShape, IsTheSpheroidShapeOnSpheroids) {
  std::mt19937_64 rng(17);
  std::normal_distribution<double> g;
  int touching = 0, on_floor = 0;
  for (int k = 0; k < 2000; ++k) {
    const double alphaA = std::array<double, 4>{0.3, 0.6, 1.0, 2.0}[k % 4];
    const double alphaB = std::array<double, 4>{1.5, 0.5, 0.6, 1.0}[(k / 4) % 4];
    const Spheroid sA = Spheroid::from_equivalent_radius(kRv, alphaA);
    const Spheroid sB = Spheroid::from_equivalent_radius(kRv, alphaB);
    const Quat qA = quaternion_from_gaussians(g(rng), g(rng), g(rng), g(rng));
    const Quat qB = quaternion_from_gaussians(g(rng), g(rng), g(rng), g(rng));
    const Vec3 cA(0.0, 0.0, uniform(rng, 0.5, 1.5) * sA.bounding_radius());
    const Vec3 cB = cA + uniform(rng, 0.5, 1.2) * (sA.bounding_radius() + sB.bounding_radius()) *
                             random_unit(rng);
    SpheroidShape::Oriented A, B;
    SpheroidShape::place(A, SpheroidShape::body(sA), cA, qA, SpheroidShape::tracked_axis(qA));
    SpheroidShape::place(B, SpheroidShape::body(sB), cB, qB, SpheroidShape::tracked_axis(qB));
    EllipsoidShape::Oriented A3, B3;
    EllipsoidShape::place(A3, EllipsoidShape::body({sA.a, sA.a, sA.b}), cA, qA,
                          EllipsoidShape::tracked_axis(qA));
    EllipsoidShape::place(B3, EllipsoidShape::body({sB.a, sB.a, sB.b}), cB, qB,
                          EllipsoidShape::tracked_axis(qB));
    const PWContact ref = SpheroidShape::contact(A, B, -1.0, PWSettings{});
    const PWContact c = EllipsoidShape::contact(A3, B3, -1.0, PWSettings{});
    ASSERT_EQ(c.touching, ref.touching) << k;
    EXPECT_NEAR(c.F, ref.F, 1e-11 * ref.F);
    if (ref.touching) {
      ++touching;
      EXPECT_NEAR(c.overlap, ref.overlap, 1e-9 * sA.inscribed_radius());
      EXPECT_LT(angle_between(c.normal, ref.normal), 1e-9);
    }
    // The two-pair call is two scalar calls.
    const ContactPair two = EllipsoidShape::contact_two(A3, B3, -1.0, B3, A3, -1.0, PWSettings{});
    EXPECT_EQ(two.c[0].F, c.F);
    EXPECT_EQ(two.c[1].F, EllipsoidShape::contact(B3, A3, -1.0, PWSettings{}).F);
    const FloorContact fs = SpheroidShape::floor(A, 0.0);
    const FloorContact fe = EllipsoidShape::floor(A3, 0.0);
    ASSERT_EQ(fe.touching, fs.touching) << k;
    EXPECT_NEAR(fe.overlap, fs.overlap, 1e-12 * sA.bounding_radius());
    EXPECT_LT((fe.point - fs.point).norm(), 1e-12 * sA.bounding_radius());
    on_floor += fs.touching ? 1 : 0;
    // The half-height H = overlap + c_z is within half the floor reach.
    EXPECT_LE(fs.overlap + cA.z(), 0.5 * SpheroidShape::floor_reach(sA) * (1.0 + 1e-12));
  }
  EXPECT_GT(touching, 200);
  EXPECT_GT(on_floor, 200);
}

// The floor contact of a triaxial grain: its lowest point lies on the surface
// ((p - c)^T M (p - c) = 1) with the outward normal M (p - c) along -z, the overlap is
// z_floor - p_z, and the centre's floor reach bounds the half-height H for every orientation.
TEST(EllipsoidShape, FloorContactIsTheLowestPointOfATriaxialGrain) {
  std::mt19937_64 rng(18);
  std::normal_distribution<double> g;
  for (const auto& ratios : kRatios) {
    const Ellipsoid e = Ellipsoid::from_equivalent_radius(kRv, ratios);
    for (int k = 0; k < 500; ++k) {
      const Quat q = quaternion_from_gaussians(g(rng), g(rng), g(rng), g(rng));
      const Vec3 c(uniform(rng, -1, 1) * kRv, uniform(rng, -1, 1) * kRv,
                   uniform(rng, 0.2, 1.2) * e.bounding_radius());
      EllipsoidShape::Oriented o;
      EllipsoidShape::place(o, EllipsoidShape::body(e), c, q, EllipsoidShape::tracked_axis(q));
      const Mat3 R = q.toRotationMatrix();
      EXPECT_LT((o.Q - e.shape_matrix(R)).norm(), 1e-15 * kRv * kRv);
      const double z_floor = 1e-4 * uniform(rng, -1, 1);
      const FloorContact f = EllipsoidShape::floor(o, z_floor);
      const Vec3 d = f.point - c;
      EXPECT_NEAR(d.dot(o.M * d), 1.0, 1e-12);
      const Vec3 n = (o.M * d).normalized();
      EXPECT_LT(angle_between(n, -Vec3::UnitZ()), 1e-9);
      EXPECT_NEAR(f.overlap, z_floor - f.point.z(), 1e-15);
      EXPECT_EQ(f.touching, f.point.z() < z_floor);
      // No surface point is lower: the support distance along -z is the half-height.
      EXPECT_NEAR(c.z() - f.point.z(), e.support_distance(R, -Vec3::UnitZ()), 1e-15);
      EXPECT_LE(c.z() - f.point.z(), 0.5 * EllipsoidShape::floor_reach(e) * (1.0 + 1e-12));
    }
  }
}
