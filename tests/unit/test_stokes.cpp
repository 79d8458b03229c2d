// The Stokes fluid model's building blocks (docs/FLUID.md): grid refusals at setup, the volume
// fraction mapping (exact slab volumes, total solid volume conserved), momentum conservation of the
// drag spreading, the pressure solve against a dense reference solve, the discrete continuity
// equation (net volume flux through every horizontal plane), and the Di Felice drag factor.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <random>
#include <string>

#include "sedpack/config/config.hpp"
#include "sedpack/fluid/stokes.hpp"
#include "sedpack/forces/drag.hpp"

using namespace sedpack;

namespace {

std::string error_of(const std::string& text) {
  try {
    (void)parse_config(text, "t.toml", {});
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

const std::string kBase =
    "[domain]\nwidth = 0.03\nheight = 0.06\n[particles]\nequivalent_radius = 0.002\n"
    "aspect_ratio = 0.6\n[fluid]\nmodel = \"stokes\"\n";

/// A settings object for a small closed box of n x n x nz cells of side h.
StokesSettings box(int n, int nz, double h, double eta = 0.1) {
  StokesSettings s;
  s.grid.nx = s.grid.ny = n;
  s.grid.nz = nz;
  s.grid.h = h;
  s.viscosity = eta;
  s.tolerance = 1e-12;
  s.max_iterations = 10000;
  return s;
}

/// `count` random grains (random orientations) in [0, w)^2 x [zlo, zhi].
Grains random_grains(int count, double w, double zlo, double zhi, unsigned seed, double alpha) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> nd;
  Grains g;
  const Spheroid s = Spheroid::from_equivalent_radius(2e-3, alpha);
  for (int k = 0; k < count; ++k) {
    const Vec3 x(w * u(rng), w * u(rng), zlo + (zhi - zlo) * u(rng));
    g.add(k, s, 2700.0, x, quaternion_from_gaussians(nd(rng), nd(rng), nd(rng), nd(rng)), false);
  }
  return g;
}

}  // namespace

TEST(StokesGrid, RefusesImpossibleGridsNamingTheKey) {
  EXPECT_EQ(error_of(kBase), "");  // auto: 3 cells of 1 cm
  // 0.007 m does not divide 0.03 m
  EXPECT_NE(error_of(kBase + "cell_size = 0.007\n")
                .find("fluid.cell_size = 0.007 m does not "
                      "divide domain.width = 0.03 m"),
            std::string::npos)
      << error_of(kBase + "cell_size = 0.007\n");
  // 0.015 m: 2 cells across
  EXPECT_NE(error_of(kBase + "cell_size = 0.015\n").find("only 2 cells across"), std::string::npos);
  // 0.003 m divides 0.03 m but is smaller than the grain (2 b = 4.74 mm)
  EXPECT_NE(error_of(kBase + "cell_size = 0.003\n").find("is smaller than a grain"),
            std::string::npos);
  // auto in a box too narrow for 3 cells of 2.5 d_v
  const std::string narrow =
      "[domain]\nwidth = 0.02\n[particles]\nequivalent_radius = 0.002\n[fluid]\nmodel = "
      "\"stokes\"\n";
  EXPECT_NE(error_of(narrow).find("fluid.cell_size = 0 (auto"), std::string::npos);
  EXPECT_NE(error_of(kBase + "column_height = 0.02\n")
                .find("fluid.column_height = 0.02 m is less "
                      "than 3 cells"),
            std::string::npos);
  EXPECT_NE(error_of(kBase + "viscosity = 0.0\n").find("needs a fluid"), std::string::npos);
  EXPECT_NE(error_of(kBase + "top_boundary = \"sky\"\n")
                .find("fluid.top_boundary = \"sky\" is not allowed"),
            std::string::npos);
  EXPECT_NE(error_of(kBase + "solver_tolerance = 0.5\n")
                .find("fluid.solver_tolerance = 0.5 is out "
                      "of range"),
            std::string::npos);
  // The quiescent model does not check the grid keys' fit.
  EXPECT_EQ(error_of("[domain]\nwidth = 0.02\n[fluid]\ncell_size = 0.007\n"), "");
  StokesGrid g;
  Config c = parse_config(kBase + "cell_size = 0.0075\n", "t.toml", {});
  ASSERT_EQ(resolve_stokes_grid(c, g), "");
  EXPECT_EQ(g.nx, 4);
  EXPECT_EQ(g.nz, 8);  // 0.06 / 0.0075
  EXPECT_DOUBLE_EQ(g.h, 0.0075);
}

// Each grain's volume is split between layers by the exact slab formula and between columns by
// bilinear weights of its centre: the total is the grains' volume, and every layer holds exactly
// the sum of the grains' slab volumes over that layer (the bottom and top layers extended to
// -inf and +inf), whatever the lateral split.
TEST(StokesEps, SolidVolumeIsConservedLayerByLayer) {
  const double h = 0.01;
  StokesSettings s = box(3, 5, h);
  // grains partly below the floor and above the top too
  Grains g = random_grains(60, 0.03, -0.001, 0.052, 7, 0.5);
  StokesFluid f(s, g);
  std::vector<double> vol;
  f.solid_volume(g, vol);
  double total = 0.0, expect = 0.0;
  for (std::size_t k = 0; k < g.size(); ++k) expect += g.shape[k].volume();
  for (const double v : vol) total += v;
  EXPECT_NEAR(total, expect, 1e-13 * expect);
  for (int k = 0; k < 5; ++k) {
    double layer = 0.0, exact = 0.0;
    for (int j = 0; j < 3; ++j) {
      for (int i = 0; i < 3; ++i) layer += vol[i + 3 * (j + 3 * k)];
    }
    const double lo = k == 0 ? -1e9 : k * h, hi = k == 4 ? 1e9 : (k + 1) * h;
    for (std::size_t n = 0; n < g.size(); ++n) {
      exact += g.shape[n].slab_volume(long_axis(g.q[n]), g.x[n].z(), lo, hi);
    }
    EXPECT_NEAR(layer, exact, 1e-13 * expect) << "layer " << k;
  }
  // A grain at a cell centre puts its whole volume into that column.
  Grains one;
  one.add(0, Spheroid::from_equivalent_radius(2e-3, 1.0), 2700.0, Vec3(0.015, 0.015, 0.025),
          Quat::Identity(), false);
  StokesFluid f1(s, one);
  f1.solid_volume(one, vol);
  EXPECT_NEAR(vol[1 + 3 * (1 + 3 * 2)], one.shape[0].volume(), 1e-18);
}

// The drag impulses the grains hand to the fluid reach the grid unchanged in sum (the weights
// of every grain add up to one): momentum is conserved.
TEST(StokesCoupling, DragReactionOnTheGridIsMinusTheSumOfTheDrags) {
  StokesSettings s = box(3, 6, 0.01);
  Grains g = random_grains(40, 0.03, 0.0, 0.06, 11, 0.6);
  StokesFluid f(s, g);
  f.update_now(g, 1e-3);
  std::mt19937_64 rng(5);
  std::normal_distribution<double> nd;
  Vec3 sum = Vec3::Zero();
  for (std::size_t k = 0; k < g.size(); ++k) {
    const Vec3 j(nd(rng), nd(rng), nd(rng));
    f.add_impulse(k, 1e-6 * j, 1e-5);
    sum += 1e-6 * j;
  }
  EXPECT_LT((f.pending_impulse() + sum).norm(), 1e-18);
  f.update_now(g, 1e-3);
  EXPECT_LT((f.last_grid_impulse() + sum).norm(), 1e-15 * sum.norm() + 1e-20)
      << f.last_grid_impulse().transpose() << " vs " << -sum.transpose();
  // A downward push on the fluid makes it move down where it was pushed.
  Grains one;
  one.add(0, Spheroid::from_equivalent_radius(2e-3, 1.0), 2700.0, Vec3(0.015, 0.015, 0.03),
          Quat::Identity(), false);
  StokesFluid f1(s, one);
  f1.update_now(one, 1e-3);
  f1.add_impulse(0, Vec3(0.0, 0.0, 1e-5), 0.0);  // drag up on the grain: the fluid is pushed down
  f1.update_now(one, 1e-3);
  EXPECT_LT(f1.interpolate(Vec3(0.015, 0.015, 0.03)).u.z(), 0.0);
  EXPECT_GT(f1.interpolate(Vec3(0.0, 0.0, 0.03)).u.z(), 0.0);  // the return flow beside it
}

// The conjugate-gradient pressure against a dense LDLT solve of the same operator (assembled
// column by column from the operator itself), on a random bed.
TEST(StokesPressure, ConjugateGradientMatchesADenseSolve) {
  for (const bool lid : {true, false}) {
    StokesSettings s = box(3, 6, 0.01);
    s.lid = lid;
    Grains g = random_grains(80, 0.03, 0.0, 0.05, 3, 0.6);
    StokesFluid f(s, g);
    f.update_now(g, 1e-3);
    for (std::size_t k = 0; k < g.size(); ++k) g.x[k].z() -= 1e-4 * (1.0 + std::sin(double(k)));
    f.update_now(g, 1e-3);
    const std::size_t n = f.pressure_rhs().size();
    Eigen::MatrixXd A(n, n);
    std::vector<double> e(n, 0.0), col(n);
    for (std::size_t c = 0; c < n; ++c) {
      e[c] = 1.0;
      f.pressure_operator(e, col);
      for (std::size_t r = 0; r < n; ++r)
        A(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c)) = col[r];
      e[c] = 0.0;
    }
    EXPECT_LT((A - A.transpose()).norm(), 1e-14 * A.norm()) << "the operator is not symmetric";
    Eigen::VectorXd b(n);
    for (std::size_t r = 0; r < n; ++r) b(static_cast<Eigen::Index>(r)) = f.pressure_rhs()[r];
    const Eigen::VectorXd x = A.ldlt().solve(b);
    double err = 0.0;
    for (std::size_t r = 0; r < n; ++r) {
      err = std::max(err, std::fabs(x(static_cast<Eigen::Index>(r)) - f.pressure_field()[r]));
    }
    EXPECT_GT(x.cwiseAbs().maxCoeff(), 0.0);
    EXPECT_LT(err, 1e-8 * x.cwiseAbs().maxCoeff()) << (lid ? "lid" : "open");
    EXPECT_GT(f.last_iterations(), 0);
  }
}

// Continuity: after an update over dt_f during which the grains moved, the fluid volume flux up
// through every horizontal face plane equals the rate at which solid volume below that plane
// grew (computed independently from the grains' exact slab volumes): zero net volume flux.
TEST(StokesContinuity, NetVolumeFluxThroughEveryPlaneIsZero) {
  for (const bool lid : {true, false}) {
    const double h = 0.01, dtf = 2e-3;
    StokesSettings s = box(3, 8, h);
    s.lid = lid;
    Grains g = random_grains(120, 0.03, 0.005, 0.07, 21, 0.6);
    StokesFluid f(s, g);
    f.update_now(g, dtf);
    const auto below = [&](const Grains& gg, double z) {
      double v = 0.0;
      for (std::size_t k = 0; k < gg.size(); ++k) {
        v += gg.shape[k].slab_volume(long_axis(gg.q[k]), gg.x[k].z(), -1e9, z);
      }
      return v;
    };
    Grains g2 = g;
    for (std::size_t k = 0; k < g2.size(); ++k) g2.x[k].z() -= 1e-4;  // settling at 5 cm/s
    f.update_now(g2, dtf);
    double scale = 0.0;
    for (int k = 1; k < 8; ++k) {
      const double solid_rate = (below(g2, k * h) - below(g, k * h)) / dtf;
      scale = std::max(scale, std::fabs(solid_rate));
    }
    ASSERT_GT(scale, 0.0);
    for (int k = 1; k < 8; ++k) {
      const double solid_rate = (below(g2, k * h) - below(g, k * h)) / dtf;
      EXPECT_NEAR(f.fluid_flux(k), solid_rate, 1e-7 * scale) << "plane " << k;
    }
    EXPECT_EQ(f.fluid_flux(0), 0.0);  // the floor
    if (lid) {
      EXPECT_EQ(f.fluid_flux(8), 0.0);
    } else {
      // the grains never cross the top, so nothing flows through it either
      EXPECT_NEAR(f.fluid_flux(8), 0.0, 1e-7 * scale);
    }
  }
}

// Di Felice: at eps = 1 the single-grain law exactly; in the Stokes regime the factor
// eps^(1 - chi) with chi -> 3.7 (beta_0 is linear in the speed there, so the eps |w| argument adds
// nothing); in the Newton regime (eta -> 0) chi = 3.7 too, and beta_0 ~ speed gives eps^(2 - chi).
TEST(DiFelice, ReducesToTheSingleGrainLawAndHasTheLowReynoldsExponent) {
  const Spheroid s = Spheroid::from_equivalent_radius(2e-3, 1.0);
  const DragShape d = DragShape::make(s);
  const double A = kPi * s.a * s.a;
  EXPECT_EQ(di_felice_beta(1000, 0.1, 0.01, A, A, d, 1.0), drag_beta(1000, 0.1, 0.01, A, A, d));
  // Re = 1000 * 0.6 * 1e-6 * 4e-3 / 10 = 2.4e-7: chi = 3.7 to 1e-10; the sqrt(Re) term of
  // Hoelzer-Sommerfeld is 1e-3 of the viscous one.
  const double ratio =
      di_felice_beta(1000, 10.0, 1e-6, A, A, d, 0.6) / drag_beta(1000, 10.0, 1e-6, A, A, d);
  EXPECT_NEAR(ratio, std::pow(0.6, 1.0 - 3.7), 2e-3 * ratio);
  const double newton =
      di_felice_beta(1000, 0.0, 1.0, A, A, d, 0.5) / drag_beta(1000, 0.0, 1.0, A, A, d);
  EXPECT_NEAR(newton, std::pow(0.5, 2.0 - 3.7), 1e-12 * newton);
  EXPECT_TRUE(std::isfinite(di_felice_beta(1000, 0.1, 0.0, A, A, d, 0.5)));
}

// fluid.smoothing: each pass moves 1/8 of a cell's solid volume to each lateral neighbour; every
// layer keeps its exact total.
TEST(StokesEps, LateralSmoothingKeepsEveryLayerTotal) {
  StokesSettings s = box(5, 5, 0.01);
  s.smoothing = 1;
  Grains one;
  one.add(0, Spheroid::from_equivalent_radius(2e-3, 1.0), 2700.0, Vec3(0.025, 0.025, 0.025),
          Quat::Identity(), false);
  StokesFluid f(s, one);
  f.update_now(one, 1e-3);
  const double v = one.shape[0].volume(), vc = 1e-6;
  const auto solid = [&](int i, int j, int k) { return (1.0 - f.eps(i, j, k)) * vc; };
  EXPECT_NEAR(solid(2, 2, 2), 0.5 * v, 1e-12 * v);
  for (const auto& [i, j] : {std::pair{1, 2}, std::pair{3, 2}, std::pair{2, 1}, std::pair{2, 3}}) {
    EXPECT_NEAR(solid(i, j, 2), 0.125 * v, 1e-12 * v);
  }
  EXPECT_NEAR(solid(1, 1, 2), 0.0, 1e-12 * v);
  // random grains, 3 passes: layer totals unchanged
  s.smoothing = 3;
  Grains g = random_grains(80, 0.05, 0.0, 0.05, 9, 0.6);
  StokesFluid fs(s, g);
  fs.update_now(g, 1e-3);
  std::vector<double> raw;
  fs.solid_volume(g, raw);
  for (int k = 0; k < 5; ++k) {
    double a = 0.0, b = 0.0;
    for (int c = 25 * k; c < 25 * (k + 1); ++c) {
      a += raw[c];
      b += (1.0 - fs.eps_field()[c]) * vc;
    }
    EXPECT_NEAR(a, b, 1e-12 * vc) << "layer " << k;
  }
}
