// Long physics run (ctest label `long`: `ctest -L long`, several minutes): is a packing that the
// stop criterion calls static really static? The criterion's thresholds are absolute (1 mm/s,
// 5 % of the buoyant weight), which at the highest viscosity of the study (eta = 1 Pa s, where
// the terminal speed is ~1.4 cm/s) could stop a bed that is still creeping. Continuing a settled
// ellipsoid bed for as long again, with the criterion switched off, must leave its slab's
// packing fraction within 0.001 and its contact number within 0.02 (docs/REPRODUCTION.md, the
// Phi_SLP study's checks): frictional at the highest viscosity, frictionless (grains slide for
// longer; disabled, it fails: see below), and the taller bed of the bed-height check.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>

#include "sedpack/config/config.hpp"
#include "sedpack/engine/run.hpp"

using namespace sedpack;

namespace {

nlohmann::json summary(const std::filesystem::path& dir) {
  std::ifstream is(dir / "summary.json");
  return nlohmann::json::parse(is);
}

/// Runs `c` until the stop criterion calls it static, continues it for as long again with the
/// criterion out of reach, and expects the slab's Phi within 0.001 and Z within 0.02.
void expect_static_when_continued(const Config& c, const std::string& name) {
  RunOptions opt;
  opt.quiet = true;
  opt.out_dir = std::filesystem::temp_directory_path() / ("sedpack_long_continuation_" + name);
  std::filesystem::remove_all(opt.out_dir);
  const RunResult settled = run_simulation(c, opt);
  ASSERT_TRUE(settled.settled) << "did not settle within " << c.run.max_time << " s";
  const nlohmann::json first = summary(opt.out_dir);
  // As long again, with a settle time the run cannot reach: it stops at max_time.
  const RunResult again =
      resume_simulation(opt.out_dir,
                        {"run.max_time=" + std::to_string(2.0 * settled.sim_time),
                         "run.settle_time=" + std::to_string(4.0 * settled.sim_time)},
                        opt);
  EXPECT_FALSE(again.settled);
  // The run stops at the first step within dt / 2 of max_time.
  EXPECT_GE(again.sim_time, 2.0 * settled.sim_time - again.time_step);
  const nlohmann::json second = summary(opt.out_dir);
  const double phi0 = first["packing_fraction"].get<double>();
  const double phi1 = second["packing_fraction"].get<double>();
  const double z0 = first["contact_number"].get<double>();
  const double z1 = second["contact_number"].get<double>();
  ::testing::Test::RecordProperty("phi_settled", std::to_string(phi0));
  ::testing::Test::RecordProperty("phi_continued", std::to_string(phi1));
  ::testing::Test::RecordProperty("z_settled", std::to_string(z0));
  ::testing::Test::RecordProperty("z_continued", std::to_string(z1));
  std::cout << name << ": settled at t = " << settled.sim_time << " s: Phi = " << phi0
            << ", Z = " << z0 << "; continued to t = " << again.sim_time << " s: Phi = " << phi1
            << ", Z = " << z1 << "\n";
  EXPECT_NEAR(phi1, phi0, 0.001);
  EXPECT_NEAR(z1, z0, 0.02);
  std::filesystem::remove_all(opt.out_dir);
}

/// The quick study's alpha = 0.6 case (examples/sweeps/quick_seeds.toml), seed 1.
Config quick_case(double friction, double viscosity) {
  Config c = load_config(std::string(SEDPACK_SOURCE_DIR) + "/examples/demo.toml");
  c.particles.aspect_ratio = 0.6;
  c.contact.friction = friction;
  c.fluid.viscosity = viscosity;
  c.domain.height = 0.07;
  c.run.max_time = 30.0;
  c.run.seed = 1;
  c.run.threads = 0;
  c.output.frame_interval = 0.0;
  return c;
}

}  // namespace

// mu = 1000 at the highest viscosity of the study, eta = 1 Pa s.
TEST(LongContinuation, ASettledFrictionalEllipsoidBedStaysPutWhenContinuedAsLongAgain) {
  expect_static_when_continued(quick_case(1000.0, 1.0), "mu1000");
}

// mu = 0, where grains slide for longer, at its highest viscosity in the study, eta = 0.5 Pa s.
// Disabled: it fails, and the failure is the finding (docs/REPRODUCTION.md, "Is a settled bed
// static?"): a frictionless ellipsoid bed creeps below the speed threshold. Stopped at 5.23 s
// and continued to 10.46 s, its Phi rises by 0.0033 (build c01c797); stopped at 12.33 s on a
// lull and continued to 24.67 s, by 0.0011 (build 64fef4b). Its compaction per doubling stays at
// a few 1e-3 from 10 to 25 s. Run it with --gtest_also_run_disabled_tests.
TEST(LongContinuation, DISABLED_ASettledFrictionlessEllipsoidBedStaysPutWhenContinuedAsLongAgain) {
  expect_static_when_continued(quick_case(0.0, 0.5), "mu0");
}

// The bed-height check's taller bed (examples/sweeps/slp_bed_height.toml: 600 grains in a
// 0.13 m column, a 3.6 cm bed), mu = 1000, eta = 1 Pa s.
TEST(LongContinuation, ASettledTallFrictionalEllipsoidBedStaysPutWhenContinuedAsLongAgain) {
  Config c = quick_case(1000.0, 1.0);
  c.particles.count = 600;
  c.domain.height = 0.13;
  expect_static_when_continued(c, "tall");
}
