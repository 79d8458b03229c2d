// Spheroid shape functions, floor contact and the periodic box (docs/PHYSICS.md sections 1, 2,
// 4; docs/ANALYSIS.md), each against an independent numerical reference computed in this file:
// Monte Carlo, ray grids, Gauss-Legendre quadrature, surface sampling, brute-force image search.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "sedpack/contact/floor.hpp"
#include "sedpack/contact/periodic.hpp"
#include "sedpack/geometry/spheroid.hpp"
#include "support/random_draws.hpp"

using namespace sedpack;

namespace {

using sedpack::testing::random_unit;
using sedpack::testing::uniform;

constexpr double kRv = 2e-3;
/// Prolate (alpha < 1), the sphere and oblate (alpha > 1) grains.
const double kAlphas[] = {0.3, 0.5, 0.8, 1.0, 1.5, 2.0, 3.0, 5.0};
constexpr std::size_t kNAlphas = sizeof(kAlphas) / sizeof(kAlphas[0]);

void tangent_frame(const Vec3& u, Vec3& e1, Vec3& e2) {
  const Vec3 t = std::fabs(u.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  e1 = u.cross(t).normalized();
  e2 = u.cross(e1);
}

/// Gauss-Legendre nodes and weights on [-1, 1] (Newton on the Legendre recurrence).
void gauss_legendre(int n, std::vector<double>& x, std::vector<double>& w) {
  x.assign(n, 0.0);
  w.assign(n, 0.0);
  for (int i = 0; i < n; ++i) {
    double z = std::cos(kPi * (i + 0.75) / (n + 0.5)), dp = 0.0;
    for (int it = 0; it < 100; ++it) {
      double p0 = 1.0, p1 = z;
      for (int k = 2; k <= n; ++k) {
        const double p2 = ((2.0 * k - 1.0) * z * p1 - (k - 1.0) * p0) / k;
        p0 = p1;
        p1 = p2;
      }
      dp = n * (z * p1 - p0) / (z * z - 1.0);
      const double dz = p1 / dp;
      z -= dz;
      if (std::fabs(dz) < 1e-16) break;
    }
    x[i] = z;
    w[i] = 2.0 / ((1.0 - z * z) * dp * dp);
  }
}

}  // namespace

// from_equivalent_radius (docs/PHYSICS.md section 1): volume of the sphere of radius r_v,
// a/b = alpha.
TEST(Spheroid, EquivalentRadiusKeepsVolumeAndAspectRatio) {
  for (const double alpha : {0.1, 0.3, 0.5, 0.8, 1.0, 1.5, 3.0, 5.0}) {
    const Spheroid s = Spheroid::from_equivalent_radius(kRv, alpha);
    EXPECT_NEAR(s.volume(), 4.0 / 3.0 * kPi * kRv * kRv * kRv, 1e-14 * s.volume());
    EXPECT_NEAR(s.aspect_ratio(), alpha, 1e-14);
    EXPECT_NEAR(s.equivalent_radius(), kRv, 1e-15);
    // b is the semi-axis along the symmetry axis: the long one for prolate grains, the short
    // one for oblate grains.
    if (alpha <= 1.0) {
      EXPECT_LE(s.a, s.b);
      EXPECT_FALSE(s.is_oblate());
    } else {
      EXPECT_GT(s.a, s.b);
      EXPECT_TRUE(s.is_oblate());
    }
    EXPECT_EQ(s.bounding_radius(), std::max(s.a, s.b));
    EXPECT_EQ(s.inscribed_radius(), std::min(s.a, s.b));
  }
}

// A sphere: V = 4/3 pi r^3, A = 4 pi r^2, sphericity exactly 1.
TEST(Spheroid, SphereVolumeAreaSphericity) {
  const Spheroid s{1.7, 1.7};
  EXPECT_NEAR(s.volume(), 4.0 / 3.0 * kPi * 1.7 * 1.7 * 1.7, 1e-13);
  EXPECT_NEAR(s.surface_area(), 4.0 * kPi * 1.7 * 1.7, 1e-13);
  EXPECT_NEAR(s.sphericity(), 1.0, 1e-14);
  // The closed form is continuous into the sphere limit.
  const Spheroid n{1.0, 1.0 + 1e-9};
  EXPECT_NEAR(n.surface_area(), 4.0 * kPi, 1e-7);
}

// Surface area against the quadrature of the surface of revolution
// A = 2 pi int_0^pi a sin t sqrt(a^2 cos^2 t + b^2 sin^2 t) dt; sphericity pi d_v^2 / A < 1.
TEST(Spheroid, SurfaceAreaMatchesNumericalIntegration) {
  std::vector<double> x, w;
  gauss_legendre(200, x, w);
  for (const double alpha : {0.05, 0.3, 0.5, 0.8, 0.99, 1.0, 1.01, 1.5, 3.0, 5.0}) {
    const Spheroid s = Spheroid::from_equivalent_radius(kRv, alpha);
    double area = 0.0;
    for (std::size_t i = 0; i < x.size(); ++i) {
      const double t = 0.5 * kPi * (x[i] + 1.0);
      const double ct = std::cos(t), st = std::sin(t);
      area += w[i] * 0.5 * kPi * 2.0 * kPi * s.a * st *
              std::sqrt(s.a * s.a * ct * ct + s.b * s.b * st * st);
    }
    EXPECT_NEAR(s.surface_area(), area, 1e-11 * area) << "alpha " << alpha;
    EXPECT_NEAR(s.sphericity(), kPi * 4.0 * kRv * kRv / area, 1e-11) << "alpha " << alpha;
    if (alpha != 1.0) {
      EXPECT_LT(s.sphericity(), 1.0);
    }
  }
}

// Principal moments against a Gauss-Legendre integration over the body (mapped from the unit
// ball, x = a r sin(th) cos(ph), y = a r sin(th) sin(ph), z = b r cos(th)), for mass m = rho V.
// The expected values (docs/PHYSICS.md section 1) are I_perp = m (a^2 + b^2) / 5,
// I_par = 2 m a^2 / 5.
TEST(Spheroid, InertiaMatchesNumericalIntegration) {
  std::vector<double> x, w;
  gauss_legendre(24, x, w);
  for (const double alpha : kAlphas) {
    const Spheroid s = Spheroid::from_equivalent_radius(kRv, alpha);
    const double rho = 2700.0, m = rho * s.volume();
    double Ixx = 0, Iyy = 0, Izz = 0, Ixy = 0, mass = 0;
    const int nph = 64;
    for (std::size_t i = 0; i < x.size(); ++i) {
      const double r = 0.5 * (x[i] + 1.0), wr = 0.5 * w[i];
      for (std::size_t j = 0; j < x.size(); ++j) {
        const double ct = x[j], st = std::sqrt(1.0 - ct * ct), wt = w[j];
        for (int k = 0; k < nph; ++k) {
          const double ph = 2.0 * kPi * (k + 0.5) / nph, wp = 2.0 * kPi / nph;
          const double px = s.a * r * st * std::cos(ph), py = s.a * r * st * std::sin(ph);
          const double pz = s.b * r * ct;
          const double dm = rho * s.a * s.a * s.b * r * r * wr * wt * wp;  // Jacobian
          mass += dm;
          Ixx += dm * (py * py + pz * pz);
          Iyy += dm * (px * px + pz * pz);
          Izz += dm * (px * px + py * py);
          Ixy -= dm * px * py;
        }
      }
    }
    const Vec3 I = s.body_inertia(m);
    EXPECT_NEAR(mass, m, 1e-12 * m);
    EXPECT_NEAR(I.x(), Ixx, 1e-11 * Ixx) << "alpha " << alpha;
    EXPECT_NEAR(I.y(), Iyy, 1e-11 * Iyy) << "alpha " << alpha;
    EXPECT_NEAR(I.z(), Izz, 1e-11 * Izz) << "alpha " << alpha;
    EXPECT_NEAR(Ixy, 0.0, 1e-12 * Ixx);
  }
}

// Q M = I; quad_Q, quad_M, apply_Q, apply_M agree with the matrices; Q u = b^2 u, Q v = a^2 v
// for v perpendicular to u.
TEST(Spheroid, ShapeMatricesAreInversesAndHaveTheRightEigenvalues) {
  std::mt19937_64 rng(1);
  for (int i = 0; i < 200; ++i) {
    const Spheroid s = Spheroid::from_equivalent_radius(kRv, kAlphas[i % kNAlphas]);
    const Vec3 u = random_unit(rng), d = Vec3::Random();
    const Mat3 Q = s.shape_matrix(u), M = s.inverse_shape_matrix(u);
    EXPECT_LT((Q * M - Mat3::Identity()).norm(), 1e-13);
    EXPECT_NEAR(s.quad_Q(u, d), d.dot(Q * d), 1e-13 * s.b * s.b);
    EXPECT_NEAR(s.quad_M(u, d), d.dot(M * d), 1e-13 / (s.a * s.a));
    EXPECT_LT((s.apply_Q(u, d) - Q * d).norm(), 1e-13 * s.b * s.b);
    EXPECT_LT((s.apply_M(u, d) - M * d).norm(), 1e-13 / (s.a * s.a));
    EXPECT_LT((Q * u - s.b * s.b * u).norm(), 1e-15);
    Vec3 e1, e2;
    tangent_frame(u, e1, e2);
    EXPECT_LT((Q * e1 - s.a * s.a * e1).norm(), 1e-15);
    EXPECT_NEAR(s.half_height(u), std::sqrt(Q(2, 2)), 1e-15);
    // OrientedSpheroid carries the same matrices.
    const OrientedSpheroid g(s, Vec3::Zero(), u);
    EXPECT_LT((g.Q(d) - Q * d).norm(), 1e-13 * s.b * s.b);
    EXPECT_LT((g.M(d) - M * d).norm(), 1e-13 / (s.a * s.a));
    EXPECT_NEAR(g.qQ(d), d.dot(Q * d), 1e-13 * s.b * s.b);
    EXPECT_NEAR(g.qM(d), d.dot(M * d), 1e-13 / (s.a * s.a));
  }
}

// Support point: on the surface and the furthest surface point along d (dense sampling).
TEST(Spheroid, SupportPointIsTheFurthestSurfacePoint) {
  std::mt19937_64 rng(4);
  for (int i = 0; i < 40; ++i) {
    const Spheroid s = Spheroid::from_equivalent_radius(kRv, kAlphas[i % kNAlphas]);
    const Vec3 c(0.01, -0.02, 0.03), u = random_unit(rng), d = 3.0 * random_unit(rng);
    const Vec3 p = s.support_point(c, u, d);
    EXPECT_NEAR(s.quad_M(u, p - c), 1.0, 1e-12);
    Vec3 e1, e2;
    tangent_frame(u, e1, e2);
    double best = -1e300;
    for (int it = 0; it < 300; ++it) {
      for (int ip = 0; ip < 300; ++ip) {
        const double th = kPi * it / 299.0, ph = 2.0 * kPi * ip / 300.0;
        const Vec3 q = c + s.a * std::sin(th) * (std::cos(ph) * e1 + std::sin(ph) * e2) +
                       s.b * std::cos(th) * u;
        best = std::max(best, d.dot(q - c));
      }
    }
    EXPECT_GE(d.dot(p - c), best - 1e-15);
    EXPECT_LT(d.dot(p - c) - best, 1e-3 * d.norm() * s.b);
    EXPECT_TRUE(s.contains(c, u, c + 0.999 * (p - c)));
    EXPECT_FALSE(s.contains(c, u, c + 1.001 * (p - c)));
  }
}

// Horizontal slab volume against Monte Carlo: uniform points in the bounding box, counted if
// inside the grain and between the planes. 4e5 points: standard error ~ 0.2 % of the volume;
// the tolerance is 4 standard errors. Also the exact limits: whole grain, empty slab, additivity.
TEST(Spheroid, SlabVolumeMatchesMonteCarlo) {
  std::mt19937_64 rng(6);
  for (int i = 0; i < 12; ++i) {
    const Spheroid s = Spheroid::from_equivalent_radius(kRv, kAlphas[i % kNAlphas]);
    const Vec3 u = random_unit(rng);
    const double cz = 0.05, H = s.half_height(u);
    const double zlo = cz + uniform(rng, -1.2, 0.5) * H, zhi = zlo + uniform(rng, 0.2, 1.5) * H;
    const int n = 400000;
    const double L = s.bounding_radius();
    int hits = 0;
    for (int k = 0; k < n; ++k) {
      const Vec3 p(uniform(rng, -L, L), uniform(rng, -L, L), cz + uniform(rng, -L, L));
      hits += (p.z() >= zlo && p.z() <= zhi && s.quad_M(u, p - Vec3(0, 0, cz)) <= 1.0);
    }
    const double box = 8.0 * L * L * L, pr = static_cast<double>(hits) / n;
    const double mc = box * pr, sigma = box * std::sqrt(pr * (1.0 - pr) / n);
    const double v = s.slab_volume(u, cz, zlo, zhi);
    EXPECT_NEAR(v, mc, 4.0 * sigma + 1e-3 * s.volume()) << "grain " << i;
    EXPECT_NEAR(s.slab_volume(u, cz, cz - 2 * H, cz + 2 * H), s.volume(), 1e-14 * s.volume());
    EXPECT_EQ(s.slab_volume(u, cz, cz + 1.01 * H, cz + 3 * H), 0.0);
    EXPECT_EQ(s.slab_volume(u, cz, zhi, zlo), 0.0);
    const double zm = 0.5 * (zlo + zhi);
    EXPECT_NEAR(s.slab_volume(u, cz, zlo, zm) + s.slab_volume(u, cz, zm, zhi), v,
                1e-14 * s.volume());
  }
}

// Projected area against a grid of parallel rays along n on a plane normal to n: a ray
// p + t n hits the grain iff min_t (p + t n - c)^T M (p + t n - c) <= 1, i.e.
// w^T M w - (w^T M n)^2 / (n^T M n) <= 1 with w = p - c. 1000 x 1000 rays: the boundary error
// is ~ perimeter * spacing / area ~ 0.3 %; the tolerance is 0.5 %.
TEST(Spheroid, ProjectedAreaMatchesRayGrid) {
  std::mt19937_64 rng(7);
  for (int i = 0; i < 12; ++i) {
    const Spheroid s = Spheroid::from_equivalent_radius(kRv, kAlphas[i % kNAlphas]);
    const Vec3 u = random_unit(rng), n = random_unit(rng);
    Vec3 e1, e2;
    tangent_frame(n, e1, e2);
    const int g = 1000;
    const double L = s.bounding_radius(), h = 2.0 * L / g, nMn = s.quad_M(u, n);
    long hits = 0;
    for (int p = 0; p < g; ++p) {
      for (int q = 0; q < g; ++q) {
        const Vec3 w = (-L + (p + 0.5) * h) * e1 + (-L + (q + 0.5) * h) * e2;
        const double wMn = s.apply_M(u, w).dot(n);
        hits += (s.quad_M(u, w) - wMn * wMn / nMn <= 1.0);
      }
    }
    const double grid = static_cast<double>(hits) * h * h;
    EXPECT_NEAR(s.projected_area(u, n), grid, 5e-3 * grid) << "grain " << i;
  }
  // Exact limits: along the axis pi a^2, across it pi a b.
  const Spheroid s = Spheroid::from_equivalent_radius(kRv, 0.5);
  EXPECT_NEAR(s.projected_area(Vec3::UnitZ(), Vec3::UnitZ()), kPi * s.a * s.a, 1e-18);
  EXPECT_NEAR(s.projected_area(Vec3::UnitZ(), Vec3::UnitX()), kPi * s.a * s.b, 1e-18);
}

// Floor contact: overlap = z_floor - min z over the surface, point = the lowest surface point
// (brute force over a dense surface sampling).
TEST(FloorContact, OverlapAndPointMatchLowestSurfacePoint) {
  std::mt19937_64 rng(9);
  for (int i = 0; i < 40; ++i) {
    const Spheroid s = Spheroid::from_equivalent_radius(kRv, kAlphas[i % kNAlphas]);
    const Vec3 u = random_unit(rng);
    const double zf = 0.001;
    const Vec3 c(0.01, 0.02, zf + s.half_height(u) * uniform(rng, 0.8, 1.2));
    const FloorContact fc = floor_contact(OrientedSpheroid(s, c, u), zf);
    Vec3 e1, e2;
    tangent_frame(u, e1, e2);
    Vec3 lowest = c;
    for (int it = 0; it < 600; ++it) {
      for (int ip = 0; ip < 600; ++ip) {
        const double th = kPi * it / 599.0, ph = 2.0 * kPi * ip / 600.0;
        const Vec3 q = c + s.a * std::sin(th) * (std::cos(ph) * e1 + std::sin(ph) * e2) +
                       s.b * std::cos(th) * u;
        if (q.z() < lowest.z()) lowest = q;
      }
    }
    const double brute = zf - lowest.z();
    // The sampled minimum is above the true one by O(spacing^2): within 1e-4 a.
    EXPECT_GE(fc.overlap, brute - 1e-12 * s.bounding_radius());
    EXPECT_LT(fc.overlap - brute, 1e-4 * s.a) << "grain " << i;
    EXPECT_EQ(fc.touching, fc.overlap > 0.0);
    EXPECT_LT((fc.point - lowest).norm(), 2e-2 * s.bounding_radius());
    EXPECT_NEAR(fc.point.z(), c.z() - s.half_height(u), 1e-15);
    EXPECT_NEAR(s.quad_M(u, fc.point - c), 1.0, 1e-12);
  }
  // Exact: upright and lying grains.
  const Spheroid s = Spheroid::from_equivalent_radius(kRv, 0.5);
  EXPECT_NEAR(
      floor_contact(OrientedSpheroid(s, Vec3(0, 0, s.b - 1e-5), Vec3::UnitZ()), 0.0).overlap, 1e-5,
      1e-17);
  EXPECT_NEAR(
      floor_contact(OrientedSpheroid(s, Vec3(0, 0, s.a - 1e-5), Vec3::UnitX()), 0.0).overlap, 1e-5,
      1e-17);
}

// Minimum image: the result is the shortest of all images d + (i lx, j ly, 0) (brute force over
// |i|, |j| <= 3), lies in [-l/2, l/2], and wrap() lands in [0, l) by whole periods.
TEST(PeriodicXY, MinimumImageIsTheShortestImageAndWrapStaysInTheBox) {
  std::mt19937_64 rng(10);
  const PeriodicXY box{0.1, 0.07};
  for (int k = 0; k < 2000; ++k) {
    const Vec3 d(uniform(rng, -0.25, 0.25), uniform(rng, -0.2, 0.2), uniform(rng, -1, 1));
    const Vec3 m = box.minimum_image(d);
    double best = 1e300;
    for (int i = -3; i <= 3; ++i) {
      for (int j = -3; j <= 3; ++j) {
        best = std::min(best, (d + Vec3(i * box.lx, j * box.ly, 0)).norm());
      }
    }
    EXPECT_NEAR(m.norm(), best, 1e-15);
    EXPECT_LE(std::fabs(m.x()), 0.5 * box.lx + 1e-15);
    EXPECT_LE(std::fabs(m.y()), 0.5 * box.ly + 1e-15);
    EXPECT_EQ(m.z(), d.z());
    const double nx = (d.x() - m.x()) / box.lx, ny = (d.y() - m.y()) / box.ly;
    EXPECT_NEAR(nx, std::round(nx), 1e-12);
    EXPECT_NEAR(ny, std::round(ny), 1e-12);

    const Vec3 w = box.wrap(d);
    EXPECT_GE(w.x(), 0.0);
    EXPECT_LT(w.x(), box.lx);
    EXPECT_GE(w.y(), 0.0);
    EXPECT_LT(w.y(), box.ly);
    EXPECT_EQ(w.z(), d.z());
    const double wx = (d.x() - w.x()) / box.lx;
    EXPECT_NEAR(wx, std::round(wx), 1e-12);
  }
  // Values a rounding error below zero must not wrap to exactly l.
  const Vec3 w = box.wrap(Vec3(-1e-20, -1e-20, 0));
  EXPECT_LT(w.x(), box.lx);
  EXPECT_LT(w.y(), box.ly);
}

// quaternion_with_axis turns e_z onto u (including u = -e_z), and Gaussian quaternions are unit.
TEST(Orientation, QuaternionWithAxisAndGaussianQuaternions) {
  std::mt19937_64 rng(12);
  for (int i = 0; i < 200; ++i) {
    const Vec3 u = i == 0 ? -Vec3::UnitZ() : (i == 1 ? Vec3::UnitZ() : random_unit(rng));
    const Quat q = quaternion_with_axis(u);
    EXPECT_NEAR(q.norm(), 1.0, 1e-15);
    EXPECT_LT((long_axis(q) - u).norm(), 1e-14) << "i " << i;
    EXPECT_LT((long_axis(q) - q.toRotationMatrix().col(2)).norm(), 1e-15);
  }
  std::normal_distribution<double> g;
  // Mean of u_z^2 over uniform orientations is 1/3 (standard error ~ 0.3/sqrt(N)).
  double mean = 0.0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const Quat q = quaternion_from_gaussians(g(rng), g(rng), g(rng), g(rng));
    EXPECT_NEAR(q.norm(), 1.0, 1e-15);
    mean += std::pow(long_axis(q).z(), 2) / n;
  }
  EXPECT_NEAR(mean, 1.0 / 3.0, 4.0 * 0.3 / std::sqrt(n));
  EXPECT_TRUE(quaternion_from_gaussians(0, 0, 0, 0).isApprox(Quat::Identity()));
}
