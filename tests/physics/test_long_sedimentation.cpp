// Long physics runs (ctest label `long`, not in the default suite: `ctest -L long`, a few
// minutes each). Whole sedimentations against the sphere packing values the paper relies on.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "sedpack/config/config.hpp"
#include "sedpack/engine/run.hpp"

using namespace sedpack;

namespace {

// `axis_ratios` non-empty: triaxial grains of those ratios (particles.shape = "ellipsoid").
nlohmann::json sediment(double friction, const std::string& name, double alpha = 1.0,
                        double viscosity = 0.5, const std::vector<double>& axis_ratios = {}) {
  Config c = load_config(std::string(SEDPACK_SOURCE_DIR) + "/examples/demo.toml");
  c.particles.aspect_ratio = alpha;
  if (!axis_ratios.empty()) {
    c.particles.shape = GrainShape::Ellipsoid;
    c.particles.axis_ratios = axis_ratios;
  }
  c.contact.friction = friction;
  c.fluid.viscosity = viscosity;
  c.domain.height = 0.07;
  c.run.max_time = 8.0;
  c.run.threads = 0;
  c.output.frame_interval = 0.0;
  RunOptions opt;
  opt.quiet = true;
  opt.out_dir = std::filesystem::temp_directory_path() / ("sedpack_long_" + name);
  const RunResult r = run_simulation(c, opt);
  EXPECT_TRUE(r.settled);
  std::ifstream is(opt.out_dir / "summary.json");
  nlohmann::json j = nlohmann::json::parse(is);
  std::filesystem::remove_all(opt.out_dir);
  return j;
}

}  // namespace

TEST(LongSedimentation, FrictionalSpheresSettleSlowlyToRandomLoosePacking) {
  // Onoda & Liniger (1990) 0.555 +- 0.005, Jerkins et al. (2008) 0.550 +- 0.001 for slowly
  // sedimented frictional spheres; the paper finds Z ~ 4.2 at mu = 1000, eta = 1 Pa s. The margin
  // covers the small box (one seed: 0.551 and 0.553 measured, docs/REPRODUCTION.md).
  const auto j = sediment(1000.0, "mu1000");
  EXPECT_NEAR(j["packing_fraction"].get<double>(), 0.555, 0.015);
  EXPECT_NEAR(j["contact_number"].get<double>(), 4.25, 0.35);
}

TEST(LongSedimentation, FrictionlessSpheresSettleToRandomClosePacking) {
  // Random close packing ~0.64 with the isostatic Z = 6 (slightly above: soft contacts).
  const auto j = sediment(0.0, "mu0");
  EXPECT_NEAR(j["packing_fraction"].get<double>(), 0.64, 0.015);
  EXPECT_NEAR(j["contact_number"].get<double>(), 6.1, 0.3);
}

TEST(LongSedimentation, FrictionlessLensesSettleNearTheSpheroidDensityMaximum) {
  // Frictionless oblate spheroids of aspect ratio 1.5 (lenses): packings of spheroids peak near
  // that aspect ratio or its inverse at 0.70-0.71 (Zhou et al. 2011, DEM; Donev et al. 2004 find
  // the jammed-packing maximum there too) with Z near the isostatic 10. One seed in the small
  // box: 0.705 and Z = 9.27 measured (docs/REPRODUCTION.md, "Beyond the paper").
  const auto j = sediment(0.0, "oblate_mu0", 1.5, 0.05);
  EXPECT_NEAR(j["packing_fraction"].get<double>(), 0.705, 0.02);
  EXPECT_NEAR(j["contact_number"].get<double>(), 9.3, 0.7);
  // The lenses lean towards lying flat: their symmetry axes towards the vertical (chi < 0).
  EXPECT_LT(j["chi"].get<double>(), 0.0);
}

TEST(LongSedimentation, FrictionlessTriaxialEllipsoidsPackNearTheirJammingDensity) {
  // Frictionless triaxial ellipsoids with semi-axes 0.8 : 1 : 1.25: jammed packings of these reach
  // 0.735 (Donev et al., Science 2004, simulations) and 0.74 +- 0.005 in the core of an experiment
  // (Man et al., Phys. Rev. Lett. 2005), denser than spheres (0.64), with fewer contacts than the
  // isostatic 12 of a body with six degrees of freedom (Donev et al. 2007: hypostatic). One seed
  // in the small box: 0.730 and Z = 10.56 measured (docs/REPRODUCTION.md, "Beyond the paper").
  const auto j = sediment(0.0, "triaxial_mu0", 1.0, 0.05, {0.8, 1.0, 1.25});
  EXPECT_NEAR(j["packing_fraction"].get<double>(), 0.735, 0.02);
  EXPECT_GT(j["contact_number"].get<double>(), 9.5);
  EXPECT_LT(j["contact_number"].get<double>(), 12.0);
  // The grains lie on their shortest axis: body x towards the vertical (chi < 0), the longest,
  // body z, towards the horizontal (chi > 0).
  ASSERT_EQ(j["body_axes"].size(), 3U);
  EXPECT_LT(j["body_axes"][0]["chi"].get<double>(), 0.0);
  EXPECT_GT(j["body_axes"][2]["chi"].get<double>(), 0.0);
}
