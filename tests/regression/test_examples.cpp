// Every config and sweep file shipped in examples/ loads and validates (docs and the README point
// users at them: a key renamed in the code must not leave a broken example behind). The quick
// presets keep the reduced setup that docs/REPRODUCTION.md measured.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "sedpack/config/config.hpp"
#include "sedpack/sweep/sweep.hpp"

namespace fs = std::filesystem;
using namespace sedpack;

namespace {

std::vector<fs::path> tomls(const fs::path& dir) {
  std::vector<fs::path> out;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.path().extension() == ".toml") out.push_back(e.path());
  }
  return out;
}

const fs::path kExamples = fs::path(SEDPACK_SOURCE_DIR) / "examples";

}  // namespace

TEST(Examples, EveryConfigLoads) {
  const auto files = tomls(kExamples);
  ASSERT_GE(files.size(), 3U);  // demo, demo_stokes, paper
  for (const auto& f : files) {
    EXPECT_NO_THROW((void)load_config(f)) << f;
  }
}

TEST(Examples, EverySweepPlansItsCases) {
  const auto files = tomls(kExamples / "sweeps");
  ASSERT_GE(files.size(), 4U);  // quick, quick_seeds, quick_stokes, paper
  for (const auto& f : files) {
    SweepPlan plan;
    ASSERT_NO_THROW(plan = load_sweep(f, fs::temp_directory_path() / "sedpack_examples_plan")) << f;
    EXPECT_FALSE(plan.cases.empty()) << f;
  }
}

TEST(Examples, QuickPresetsShareTheirCasesAndFolder) {
  // quick_seeds.toml extends quick.toml: each quick case is a quick_seeds case with the same
  // folder name and the same resolved physics, so a quick run's cases are reused, not rerun.
  const SweepPlan quick = load_sweep(kExamples / "sweeps" / "quick.toml");
  const SweepPlan seeds = load_sweep(kExamples / "sweeps" / "quick_seeds.toml");
  EXPECT_EQ(quick.out, seeds.out);
  EXPECT_EQ(quick.cases.size(), 12U);
  EXPECT_EQ(seeds.cases.size(), 72U);
  for (const auto& c : quick.cases) {
    bool found = false;
    for (const auto& s : seeds.cases) {
      if (s.dir_name != c.dir_name) continue;
      found = true;
      EXPECT_EQ(s.config.particles.count, c.config.particles.count) << c.dir_name;
      EXPECT_EQ(s.config.domain.height, c.config.domain.height) << c.dir_name;
      EXPECT_EQ(s.config.domain.width, c.config.domain.width) << c.dir_name;
      EXPECT_EQ(s.config.run.max_time, c.config.run.max_time) << c.dir_name;
    }
    EXPECT_TRUE(found) << c.dir_name << " is not in quick_seeds.toml";
  }
}
