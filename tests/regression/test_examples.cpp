// Every config and sweep file shipped in examples/ loads and validates (docs and the README point
// users at them: a key renamed in the code must not leave a broken example behind). The quick
// presets keep the reduced setup that docs/REPRODUCTION.md measured.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <set>
#include <string>
#include <tuple>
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

// The Phi_SLP study's three presets share one folder without sharing a case, and the bed-height
// check's 5.4 cm cases are study cases: the same folder name and the same physics but for
// run.max_time (kept when they settled before it: docs/SWEEP.md).
TEST(Examples, StudyPresetsShareTheirFolderAndHoldTheBedHeightCases) {
  const auto plan = [](const char* name) { return load_sweep(kExamples / "sweeps" / name); };
  const SweepPlan mu1000 = plan("slp.toml"), mu0 = plan("slp_mu0.toml"),
                  mu10000 = plan("slp_mu10000.toml"), bed = plan("slp_bed_54.toml");
  EXPECT_EQ(mu1000.out, mu0.out);
  EXPECT_EQ(mu1000.out, mu10000.out);
  EXPECT_EQ(mu1000.cases.size() + mu0.cases.size() + mu10000.cases.size(), 128U + 64U + 12U);
  std::set<std::string> names;
  for (const SweepPlan* p : {&mu1000, &mu0, &mu10000}) {
    for (const auto& c : p->cases) EXPECT_TRUE(names.insert(c.dir_name).second) << c.dir_name;
  }
  for (const auto& b : bed.cases) {
    const auto it = std::find_if(mu1000.cases.begin(), mu1000.cases.end(),
                                 [&](const SweepCase& c) { return c.dir_name == b.dir_name; });
    ASSERT_NE(it, mu1000.cases.end()) << b.dir_name << " is not a study case";
    Config study = it->config;
    study.run.max_time = b.config.run.max_time;
    EXPECT_EQ(config_to_json(study), config_to_json(b.config)) << b.dir_name;
  }
}

TEST(Examples, TheCutStudyPresetsAreCasesOfTheFullStudy) {
  // slp_cut*.toml are the study's cuts (docs/REPRODUCTION.md): every case must be a case of the
  // full study with the same folder name and the same resolved config, so that the full study
  // reuses it, and together they hold 40 + 30 + 20 + 8 cases, none twice.
  const auto plan = [](const char* name) { return load_sweep(kExamples / "sweeps" / name); };
  const SweepPlan mu1000 = plan("slp.toml"), mu0 = plan("slp_mu0.toml"),
                  mu10000 = plan("slp_mu10000.toml");
  std::set<std::string> names;
  for (const auto& [name, full, count] :
       {std::tuple{"slp_cut.toml", &mu1000, 40U}, std::tuple{"slp_cut_seeds34.toml", &mu1000, 30U},
        std::tuple{"slp_cut_mu0.toml", &mu0, 20U},
        std::tuple{"slp_cut_mu10000.toml", &mu10000, 8U}}) {
    const SweepPlan cut = plan(name);
    EXPECT_EQ(cut.out, full->out) << name;
    EXPECT_EQ(cut.cases.size(), count) << name;
    for (const auto& c : cut.cases) {
      EXPECT_TRUE(names.insert(c.dir_name).second) << c.dir_name;
      const auto it = std::find_if(full->cases.begin(), full->cases.end(),
                                   [&](const SweepCase& f) { return f.dir_name == c.dir_name; });
      ASSERT_NE(it, full->cases.end()) << c.dir_name << " of " << name << " is not a study case";
      EXPECT_EQ(config_to_json(it->config), config_to_json(c.config)) << c.dir_name;
    }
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
