// Long physics run (ctest label `long`: `ctest -L long`, several minutes): is a packing that the
// stop criterion calls static really static? The criterion's thresholds are absolute (1 mm/s,
// 5 % of the buoyant weight), which at the highest viscosity of the study (eta = 1 Pa s, where
// the terminal speed is ~1.4 cm/s) could stop a bed that is still creeping. Continuing a settled
// frictional ellipsoid bed for as long again, with the criterion switched off, must leave its
// slab's packing fraction within 0.001 and its contact number within 0.02 (docs/REPRODUCTION.md,
// the Phi_SLP study's checks).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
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

}  // namespace

TEST(LongContinuation, ASettledFrictionalEllipsoidBedStaysPutWhenContinuedAsLongAgain) {
  // The quick study's alpha = 0.6, mu = 1000, eta = 1 Pa s, seed 1 case (examples/sweeps/
  // quick_seeds.toml).
  Config c = load_config(std::string(SEDPACK_SOURCE_DIR) + "/examples/demo.toml");
  c.particles.aspect_ratio = 0.6;
  c.contact.friction = 1000.0;
  c.fluid.viscosity = 1.0;
  c.domain.height = 0.07;
  c.run.max_time = 30.0;
  c.run.seed = 1;
  c.run.threads = 0;
  c.output.frame_interval = 0.0;
  RunOptions opt;
  opt.quiet = true;
  opt.out_dir = std::filesystem::temp_directory_path() / "sedpack_long_continuation";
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
  RecordProperty("phi_settled", std::to_string(phi0));
  RecordProperty("phi_continued", std::to_string(phi1));
  RecordProperty("z_settled", std::to_string(z0));
  RecordProperty("z_continued", std::to_string(z1));
  std::cout << "settled at t = " << settled.sim_time << " s: Phi = " << phi0 << ", Z = " << z0
            << "; continued to t = " << again.sim_time << " s: Phi = " << phi1 << ", Z = " << z1
            << "\n";
  EXPECT_NEAR(phi1, phi0, 0.001);
  EXPECT_NEAR(z1, z0, 0.02);
  std::filesystem::remove_all(opt.out_dir);
}
