// `sedpack sweep` end to end (docs/SWEEP.md): a tiny 2 x 2 sweep over the aspect ratio and the
// seed runs through the real sedpack executable (SEDPACK_BINARY), resumes after being killed
// without redoing finished cases, gives the same results.csv when sharded and collected, and
// refuses bad sweep files before anything runs. The mean / standard-error table is checked
// against values computed by hand.
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "sedpack/config/config.hpp"
#include "sedpack/io/build_info.hpp"
#include "sedpack/sweep/sweep.hpp"

namespace fs = std::filesystem;
using namespace sedpack;

namespace {

using Table = std::vector<std::vector<std::string>>;

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void spit(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << text;
}

// Our CSV files hold no quoted fields for these sweeps (numbers and plain folder names).
Table read_csv(const fs::path& p) {
  Table t;
  std::istringstream is(slurp(p));
  for (std::string line; std::getline(is, line);) {
    std::vector<std::string> row;
    std::string field;
    std::istringstream ls(line);
    while (std::getline(ls, field, ',')) row.push_back(field);
    if (!line.empty() && line.back() == ',') row.emplace_back();
    t.push_back(row);
  }
  return t;
}

std::size_t column(const Table& t, const std::string& name) {
  for (std::size_t k = 0; k < t.at(0).size(); ++k) {
    if (t[0][k] == name) return k;
  }
  ADD_FAILURE() << "no column " << name;
  return 0;
}

/// The table without one column (wall_seconds differs between runs of the same case).
Table without(Table t, const std::string& name) {
  const std::size_t c = column(t, name);
  for (auto& row : t) row.erase(row.begin() + static_cast<std::ptrdiff_t>(c));
  return t;
}

bool python_has_matplotlib() {
  return fs::exists("/usr/bin/python3") &&
         std::system("/usr/bin/python3 -c 'import matplotlib, numpy' >/dev/null 2>&1") == 0;
}

fs::path scratch(const std::string& name) {
  const fs::path d =
      fs::temp_directory_path() / ("sedpack_test_sweep_" + std::to_string(::getpid())) / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// A box of 25 grains (plus the base layer) for a few thousand steps: ~0.1 s a case. Friction 0
// (so the figure for mu = 0 is drawn); alpha = 1 cases are spheres (chi and S2 null).
constexpr const char* kBase = R"(
[domain]
width = 0.015
height = 0.03
[particles]
count = 25
equivalent_radius = 0.002
aspect_ratio = 0.6
[contact]
friction = 0.0
[fluid]
viscosity = 0.1
[output]
frame_interval = 0.0
)";

/// A sweep file `name` in `dir` over aspect ratio x seed, with `steps` steps a case.
fs::path write_sweep(const fs::path& dir, int steps, const std::string& extra_set = "") {
  spit(dir / "configs" / "base.toml", kBase);
  const fs::path f = dir / "sweeps" / "tiny.toml";
  spit(f,
       "base = \"../configs/base.toml\"\nout = \"unused\"\n[grid]\n"
       "\"particles.aspect_ratio\" = [0.6, 1.0]\n\"run.seed\" = [1, 2]\n[set]\n"
       "\"run.max_steps\" = " +
           std::to_string(steps) + "\n\"run.threads\" = 1\n" + extra_set);
  return f;
}

SweepOptions options(const fs::path& sweep, const fs::path& out) {
  SweepOptions o;
  o.sweep_file = sweep;
  o.out = out;
  o.jobs = 2;
  o.quiet = true;
  o.sedpack_binary = SEDPACK_BINARY;
  return o;
}

const std::vector<std::string> kDirs = {
    "particles.aspect_ratio=0.6__run.seed=1", "particles.aspect_ratio=0.6__run.seed=2",
    "particles.aspect_ratio=1__run.seed=1", "particles.aspect_ratio=1__run.seed=2"};

class Sweep : public ::testing::Test {
 protected:
  // One unsharded, uninterrupted reference run shared by the tests below.
  static void SetUpTestSuite() {
    root_ = new fs::path(scratch("reference"));
    sweep_ = new fs::path(write_sweep(*root_, 3000));
    reference_rc_ = run_sweep(options(*sweep_, *root_ / "out"));
  }
  static void TearDownTestSuite() {
    fs::remove_all(root_->parent_path());
    delete root_;
    delete sweep_;
  }
  static fs::path ref_out() { return *root_ / "out"; }
  static fs::path* root_;
  static fs::path* sweep_;
  static int reference_rc_;
};
fs::path* Sweep::root_ = nullptr;
fs::path* Sweep::sweep_ = nullptr;
int Sweep::reference_rc_ = -1;

TEST_F(Sweep, EndToEndResultsTablesAndFigures) {
  ASSERT_EQ(reference_rc_, kSweepOk);
  const Table t = read_csv(ref_out() / "results.csv");
  ASSERT_EQ(t.size(), 5u) << "header + one row per case";
  std::vector<std::string> header = {"particles.aspect_ratio", "run.seed"};
  for (const auto& f : sweep_figures()) header.push_back(f);
  header.push_back("case");
  EXPECT_EQ(t[0], header);
  // Rows in case order (last key fastest), every value taken from the case's own summary.json.
  const std::vector<std::vector<std::string>> keys = {
      {"0.6", "1"}, {"0.6", "2"}, {"1", "1"}, {"1", "2"}};
  for (std::size_t r = 0; r < 4; ++r) {
    const auto& row = t[r + 1];
    ASSERT_EQ(row.size(), header.size());
    EXPECT_EQ(row[0], keys[r][0]);
    EXPECT_EQ(row[1], keys[r][1]);
    EXPECT_EQ(row.back(), kDirs[r]);
    const fs::path dir = ref_out() / kDirs[r];
    // The case's config is the base plus its values plus [set].
    const Config cfg = load_config(dir / "config.toml");
    EXPECT_DOUBLE_EQ(cfg.particles.aspect_ratio, r < 2 ? 0.6 : 1.0);
    EXPECT_EQ(cfg.run.seed, r % 2 == 0 ? 1u : 2u);
    EXPECT_EQ(cfg.run.max_steps, 3000);
    EXPECT_DOUBLE_EQ(cfg.fluid.viscosity, 0.1);
    const auto s = nlohmann::json::parse(slurp(dir / "summary.json"));
    EXPECT_DOUBLE_EQ(std::stod(row[column(t, "packing_fraction")]),
                     s["packing_fraction"].get<double>());
    EXPECT_DOUBLE_EQ(std::stod(row[column(t, "contact_number")]),
                     s["contact_number"].get<double>());
    EXPECT_EQ(row[column(t, "n_particles")], std::to_string(s["n_particles"].get<long>()));
    EXPECT_EQ(row[column(t, "settled")], s["settled"].get<bool>() ? "1" : "0");
    EXPECT_DOUBLE_EQ(std::stod(row[column(t, "sim_time")]), s["sim_time"].get<double>());
    if (r < 2) {
      EXPECT_DOUBLE_EQ(std::stod(row[column(t, "chi")]), s["chi"].get<double>());
    } else {
      EXPECT_EQ(row[column(t, "chi")], "") << "spheres have no chi: empty field";
      EXPECT_EQ(row[column(t, "qzz")], "");
    }
  }
  // The two seeds of each alpha are averaged.
  const Table m = read_csv(ref_out() / "results_mean.csv");
  ASSERT_EQ(m.size(), 3u);
  EXPECT_EQ(m[0][0], "particles.aspect_ratio");
  EXPECT_EQ(m[0][1], "n_seeds");
  const std::size_t phi = column(t, "packing_fraction");
  for (std::size_t g = 0; g < 2; ++g) {
    EXPECT_EQ(m[g + 1][0], keys[2 * g][0]);
    EXPECT_EQ(m[g + 1][1], "2");
    const double a = std::stod(t[2 * g + 1][phi]), b = std::stod(t[2 * g + 2][phi]);
    EXPECT_NEAR(std::stod(m[g + 1][column(m, "packing_fraction_mean")]), 0.5 * (a + b), 1e-15);
    // n = 2: sample std |a - b| / sqrt(2), over sqrt(2): |a - b| / 2.
    EXPECT_NEAR(std::stod(m[g + 1][column(m, "packing_fraction_sem")]), 0.5 * std::abs(a - b),
                1e-15);
  }
  EXPECT_EQ(m[2][column(m, "chi_mean")], "");
  EXPECT_TRUE(fs::exists(ref_out() / "cases.csv"));
  if (python_has_matplotlib()) {
    for (const char* f :
         {"fig2_packing_fraction", "fig3_contact_number", "fig4a_chi_mu0", "chi_vs_phi"}) {
      for (const char* ext : {".png", ".svg"}) {
        const fs::path p = ref_out() / (std::string(f) + ext);
        EXPECT_TRUE(fs::exists(p) && fs::file_size(p) > 1000) << p << "\n"
                                                              << slurp(ref_out() / "plot.log");
      }
    }
    EXPECT_FALSE(fs::exists(ref_out() / "fig4b_chi_mu1000.png")) << "no mu = 1000 in the sweep";
  }
}

TEST_F(Sweep, RerunSkipsFinishedCases) {
  ASSERT_EQ(reference_rc_, kSweepOk);
  const auto before = fs::last_write_time(ref_out() / kDirs[0] / "summary.json");
  const std::string results = slurp(ref_out() / "results.csv");
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  ASSERT_EQ(run_sweep(options(*sweep_, ref_out())), kSweepOk);
  for (const auto& d : kDirs) {
    // Still one command header in run.log: no case was started again.
    const std::string log = slurp(ref_out() / d / "run.log");
    EXPECT_EQ(log.find("# sedpack sweep:", 1), std::string::npos) << d << ":\n" << log;
  }
  EXPECT_EQ(fs::last_write_time(ref_out() / kDirs[0] / "summary.json"), before);
  EXPECT_EQ(slurp(ref_out() / "results.csv"), results);
}

TEST_F(Sweep, ResumesAfterBeingKilledMidway) {
  // Longer cases (~0.5 s) checkpointing every 20 ms of wall time, so that the kill lands inside
  // the second case after it has written a checkpoint.
  const fs::path root = scratch("killed");
  const fs::path sweep = write_sweep(root, 30000, "\"run.checkpoint_interval\" = 0.02\n");
  const fs::path out = root / "out";
  SweepOptions o = options(sweep, out);
  o.jobs = 1;
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ::setpgid(0, 0);  // its own process group, so that the kill takes its `sedpack run` too
    ::_exit(run_sweep(o));
  }
  ::setpgid(child, child);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (!(fs::exists(out / kDirs[0] / "summary.json") &&
           fs::exists(out / kDirs[1] / "checkpoint.bin")) &&
         std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ::kill(-child, SIGKILL);  // as a crashed node or an expired job would
  int status = 0;
  ::waitpid(child, &status, 0);
  ASSERT_TRUE(fs::exists(out / kDirs[0] / "summary.json")) << "the first case did not finish";
  ASSERT_TRUE(fs::exists(out / kDirs[1] / "checkpoint.bin"));
  ASSERT_FALSE(fs::exists(out / kDirs[1] / "summary.json")) << "killed too late to test resume";
  ASSERT_FALSE(fs::exists(out / "results.csv"));
  const auto first = fs::last_write_time(out / kDirs[0] / "summary.json");
  std::this_thread::sleep_for(std::chrono::milliseconds(20));

  o.jobs = 2;
  ASSERT_EQ(run_sweep(o), kSweepOk);
  EXPECT_EQ(fs::last_write_time(out / kDirs[0] / "summary.json"), first)
      << "the finished case was run again";
  EXPECT_NE(slurp(out / kDirs[1] / "run.log").find("--resume"), std::string::npos)
      << "the interrupted case was not resumed from its checkpoint";
  for (const auto& d : kDirs) EXPECT_TRUE(fs::exists(out / d / "summary.json")) << d;

  // The same sweep uninterrupted gives the same numbers (resume is bit for bit).
  const fs::path out2 = root / "out_uninterrupted";
  ASSERT_EQ(run_sweep(options(sweep, out2)), kSweepOk);
  EXPECT_EQ(without(read_csv(out / "results.csv"), "wall_seconds"),
            without(read_csv(out2 / "results.csv"), "wall_seconds"));
  fs::remove_all(root);
}

TEST_F(Sweep, ShardsThenCollectEqualsUnshardedRun) {
  ASSERT_EQ(reference_rc_, kSweepOk);
  const fs::path root = scratch("sharded");
  const fs::path out = root / "out";
  SweepOptions o = options(*sweep_, out);
  o.shard_index = 0;
  o.shard_count = 2;
  ASSERT_EQ(run_sweep(o), kSweepOk);
  // Shard 0/2 holds the cases with even index, and writes no tables.
  EXPECT_TRUE(fs::exists(out / kDirs[0] / "summary.json"));
  EXPECT_FALSE(fs::exists(out / kDirs[1]));
  EXPECT_TRUE(fs::exists(out / kDirs[2] / "summary.json"));
  EXPECT_FALSE(fs::exists(out / kDirs[3]));
  EXPECT_FALSE(fs::exists(out / "results.csv"));
  // A collect now is partial: two rows, and the exit code says so.
  SweepOptions c = options(*sweep_, out);
  c.collect = true;
  EXPECT_EQ(run_sweep(c), kSweepIncomplete);
  EXPECT_EQ(read_csv(out / "results.csv").size(), 3u);

  o.shard_index = 1;
  ASSERT_EQ(run_sweep(o), kSweepOk);
  EXPECT_TRUE(fs::exists(out / kDirs[1] / "summary.json"));
  EXPECT_TRUE(fs::exists(out / kDirs[3] / "summary.json"));
  ASSERT_EQ(run_sweep(c), kSweepOk);
  EXPECT_EQ(without(read_csv(out / "results.csv"), "wall_seconds"),
            without(read_csv(ref_out() / "results.csv"), "wall_seconds"));
  EXPECT_EQ(
      without(without(read_csv(out / "results_mean.csv"), "wall_seconds_mean"), "wall_seconds_sem"),
      without(without(read_csv(ref_out() / "results_mean.csv"), "wall_seconds_mean"),
              "wall_seconds_sem"));
  fs::remove_all(root);
}

// --summaries: cases that OUT lacks come from folders of finished cases kept elsewhere (a
// study's summaries committed to git), the first folder that has a case wins, a summary of
// another config is refused before any table is written, and a sweep that runs skips the cases
// the folders hold.
TEST_F(Sweep, CollectTakesTheCasesOutLacksFromSummaryFolders) {
  ASSERT_EQ(reference_rc_, kSweepOk);
  const fs::path root = scratch("summaries");
  const auto keep = [&](const fs::path& folder, const std::string& dir) {
    fs::create_directories(folder / dir);
    fs::copy_file(ref_out() / dir / "summary.json", folder / dir / "summary.json");
  };
  // OUT holds case 0 as a whole run folder; "kept" cases 1 and 2 (summaries only); "later"
  // case 2 again with another Phi (must lose to "kept") and case 3.
  fs::create_directories(root / "out");
  fs::copy(ref_out() / kDirs[0], root / "out" / kDirs[0], fs::copy_options::recursive);
  keep(root / "kept", kDirs[1]);
  keep(root / "kept", kDirs[2]);
  keep(root / "later", kDirs[2]);
  keep(root / "later", kDirs[3]);
  {
    const fs::path p = root / "later" / kDirs[2] / "summary.json";
    nlohmann::json j = nlohmann::json::parse(slurp(p));
    j["packing_fraction"] = 0.123;
    spit(p, j.dump(2));
  }
  SweepOptions c = options(*sweep_, root / "out");
  c.collect = true;
  EXPECT_EQ(run_sweep(c), kSweepIncomplete) << "without --summaries three cases are missing";
  EXPECT_EQ(read_csv(root / "out" / "results.csv").size(), 2u);
  c.summaries = {root / "kept", root / "later"};
  ASSERT_EQ(run_sweep(c), kSweepOk);
  EXPECT_EQ(without(read_csv(root / "out" / "results.csv"), "wall_seconds"),
            without(read_csv(ref_out() / "results.csv"), "wall_seconds"));

  // Every case from the folders, none in OUT: the figures still find the unswept mu (0).
  SweepOptions all = options(*sweep_, root / "bare");
  all.collect = true;
  all.summaries = {root / "kept", root / "later", root / "out"};
  ASSERT_EQ(run_sweep(all), kSweepOk);
  EXPECT_EQ(without(read_csv(root / "bare" / "results.csv"), "wall_seconds"),
            without(read_csv(ref_out() / "results.csv"), "wall_seconds"));
  if (python_has_matplotlib()) {
    EXPECT_TRUE(fs::exists(root / "bare" / "fig4a_chi_mu0.png"))
        << slurp(root / "bare" / "plot.log");
  }

  // A kept summary of another config (more steps): refused, naming the folder and the key,
  // and the tables written before stay as they were.
  {
    const fs::path p = root / "kept" / kDirs[1] / "summary.json";
    nlohmann::json j = nlohmann::json::parse(slurp(p));
    j["config"]["run"]["max_steps"] = 4000;
    spit(p, j.dump(2));
  }
  const std::string before = slurp(root / "bare" / "results.csv");
  try {
    run_sweep(all);
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find((root / "kept" / kDirs[1]).string()), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("run.max_steps"), std::string::npos) << e.what();
  }
  EXPECT_EQ(slurp(root / "bare" / "results.csv"), before);

  // A summary with no config to check is refused too.
  {
    const fs::path p = root / "kept" / kDirs[1] / "summary.json";
    nlohmann::json j = nlohmann::json::parse(slurp(p));
    j.erase("config");
    spit(p, j.dump(2));
  }
  try {
    run_sweep(all);
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("no config"), std::string::npos) << e.what();
  }
  fs::remove_all(root / "kept");

  // OUT's case 0 with a summary older than its checkpoint (the run went on after it) is not a
  // finished case: its Phi is taken from "later" instead (here the reference's, marked).
  keep(root / "later", kDirs[0]);
  {
    const fs::path p = root / "later" / kDirs[0] / "summary.json";
    nlohmann::json j = nlohmann::json::parse(slurp(p));
    j["packing_fraction"] = 0.321;
    spit(p, j.dump(2));
    const fs::path own = root / "out" / kDirs[0];
    fs::last_write_time(own / "summary.json",
                        fs::last_write_time(own / "checkpoint.bin") - std::chrono::seconds(10));
  }
  c.summaries = {root / "later"};
  ASSERT_EQ(run_sweep(c), kSweepIncomplete) << "case 1 is in no folder now";
  const Table t = read_csv(root / "out" / "results.csv");
  ASSERT_EQ(t.size(), 4u);
  EXPECT_EQ(t[1].back(), kDirs[0]);
  EXPECT_EQ(t[1][column(t, "packing_fraction")], "0.321");

  // A sweep that runs: the cases "later" holds finished are not run (no folder in OUT), the
  // other one is, and the tables hold all four.
  SweepOptions run = options(*sweep_, root / "fresh");
  run.summaries = {root / "later"};
  ASSERT_EQ(run_sweep(run), kSweepOk);
  for (const std::size_t k : {0, 2, 3}) EXPECT_FALSE(fs::exists(root / "fresh" / kDirs[k])) << k;
  ASSERT_TRUE(fs::exists(root / "fresh" / kDirs[1] / "summary.json"));
  const Table ran = read_csv(root / "fresh" / "results.csv");
  const Table ref = read_csv(ref_out() / "results.csv");
  ASSERT_EQ(ran.size(), 5u);
  const std::size_t phi = column(ran, "packing_fraction");
  EXPECT_EQ(ran[1][phi], "0.321");
  EXPECT_EQ(ran[2][phi], ref[2][phi]) << "the case that ran is the reference's run";
  EXPECT_EQ(ran[3][phi], "0.123");
  EXPECT_EQ(ran[4][phi], ref[4][phi]);

  // Only a folder that exists.
  all.summaries = {root / "nowhere"};
  try {
    run_sweep(all);
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("nowhere"), std::string::npos) << e.what();
  }
  fs::remove_all(root);
}

TEST_F(Sweep, CollectWarnsWhenTheTableMixesBuilds) {
  ASSERT_EQ(reference_rc_, kSweepOk);
  const fs::path root = scratch("builds");
  // Every case's summary names this build (the sedpack binary and this test share the build).
  const BuildInfo b = build_info();
  for (const auto& d : kDirs) {
    const auto j = nlohmann::json::parse(slurp(ref_out() / d / "summary.json"));
    ASSERT_TRUE(j.contains("build")) << d;
    EXPECT_EQ(j["build"]["commit"].get<std::string>(), std::string(b.commit)) << d;
    EXPECT_EQ(j["build"]["dirty"].get<bool>(), b.dirty) << d;
    EXPECT_EQ(j["build"]["compiler"].get<std::string>(), std::string(b.compiler)) << d;
    EXPECT_EQ(j["build"]["flags"].get<std::string>(), std::string(b.flags)) << d;
    fs::create_directories(root / "kept" / d);
    fs::copy_file(ref_out() / d / "summary.json", root / "kept" / d / "summary.json");
  }
  const auto edit = [&](const std::string& d, const auto& change) {
    const fs::path p = root / "kept" / d / "summary.json";
    nlohmann::json j = nlohmann::json::parse(slurp(p));
    change(j);
    spit(p, j.dump(2));
  };
  SweepOptions c = options(*sweep_, root / "out");
  c.collect = true;
  c.summaries = {root / "kept"};
  const auto collect_stderr = [&] {
    ::testing::internal::CaptureStderr();
    const int rc = run_sweep(c);
    const std::string err = ::testing::internal::GetCapturedStderr();
    EXPECT_EQ(rc, kSweepOk) << err;
    return err;
  };
  EXPECT_EQ(collect_stderr().find("mixes"), std::string::npos) << "one build";

  // A summary written before summaries named their build does not count as another build.
  edit(kDirs[0], [](nlohmann::json& j) { j.erase("build"); });
  EXPECT_EQ(collect_stderr().find("mixes"), std::string::npos) << "one build and one unnamed";

  // Another commit, and the same commit built with other flags: three builds, each named.
  edit(kDirs[1], [](nlohmann::json& j) {
    j["build"]["commit"] = "0123456789abcdef0123456789abcdef01234567";
  });
  edit(kDirs[2], [](nlohmann::json& j) { j["build"]["flags"] = "-O0"; });
  const std::string err = collect_stderr();
  EXPECT_NE(err.find("mixes 3 builds"), std::string::npos) << err;
  EXPECT_NE(err.find("1 from 0123456789ab"), std::string::npos) << err;
  EXPECT_NE(err.find("1 from " + build_label(b)), std::string::npos) << err;
  EXPECT_NE(err.find("[-O0]"), std::string::npos) << err;
  EXPECT_NE(err.find("1 more name no build"), std::string::npos) << err;
  // The warning does not drop a case: the table holds all four.
  EXPECT_EQ(read_csv(root / "out" / "results.csv").size(), 5u);
  fs::remove_all(root);
}

TEST_F(Sweep, FailedCasesAreReportedAndTheOthersStillRun) {
  // /bin/false stands in for a sedpack that fails every case: all four are attempted.
  const fs::path root = scratch("failing");
  SweepOptions o = options(*sweep_, root / "out");
  o.sedpack_binary = "/bin/false";
  EXPECT_EQ(run_sweep(o), kSweepCaseFailed);
  for (const auto& d : kDirs) {
    EXPECT_NE(slurp(root / "out" / d / "run.log").find("# sedpack sweep: /bin/false run"),
              std::string::npos)
        << d;
  }
  fs::remove_all(root);
}

TEST_F(Sweep, RefusesACaseFolderHoldingAnotherConfig) {
  ASSERT_EQ(reference_rc_, kSweepOk);
  // Same cases, but 4000 steps: the reference results must not be reused as if they matched.
  const fs::path root = scratch("stale");
  const fs::path sweep = write_sweep(root, 4000);
  fs::create_directories(root / "out" / kDirs[2]);
  fs::copy(ref_out() / kDirs[2], root / "out" / kDirs[2], fs::copy_options::recursive);
  try {
    run_sweep(options(sweep, root / "out"));
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("run.max_steps"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(kDirs[2]), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(root / "out" / kDirs[0])) << "a case ran despite the error";
  fs::remove_all(root);
}

// A finished case that stopped settled is the run of any limits it stopped before: kept when
// only run.max_steps / run.max_time differ, refused when the new limit is below where it stopped.
TEST_F(Sweep, ASettledCaseIsKeptWhenOnlyTheLimitsItStoppedBeforeDiffer) {
  ASSERT_EQ(reference_rc_, kSweepOk);
  const fs::path root = scratch("settled");
  fs::create_directories(root / "out");
  fs::copy(ref_out() / kDirs[2], root / "out" / kDirs[2], fs::copy_options::recursive);
  // The reference case stopped at max_steps = 3000; as if it had settled at step 3000 instead.
  const fs::path summary = root / "out" / kDirs[2] / "summary.json";
  nlohmann::json j = nlohmann::json::parse(slurp(summary));
  ASSERT_EQ(j["steps"].get<long>(), 3000);
  j["stop_reason"] = "settled";
  j["settled"] = true;
  spit(summary, j.dump(2));
  const auto before = fs::last_write_time(summary);
  // Limits above where it stopped: kept (the other three cases run).
  const fs::path longer = write_sweep(root, 3001, "\"run.max_time\" = 100.0\n");
  ASSERT_EQ(run_sweep(options(longer, root / "out")), kSweepOk);
  EXPECT_EQ(fs::last_write_time(summary), before) << "the settled case was run again";
  // A step limit at the step it settled at, or a time limit within a step of it: refused.
  for (const std::string& set :
       {std::string("\"run.max_time\" = 100.0\n"),
        fmt::format("\"run.max_time\" = {}\n",
                    j["sim_time"].get<double>() + 0.5 * j["time_step"].get<double>())}) {
    const int steps = set.find("100.0") != std::string::npos ? 3000 : 3001;
    const fs::path other = write_sweep(root / "again", steps, set);
    fs::remove_all(root / "again" / "out");
    fs::create_directories(root / "again" / "out");
    fs::copy(root / "out" / kDirs[2], root / "again" / "out" / kDirs[2],
             fs::copy_options::recursive);
    try {
      run_sweep(options(other, root / "again" / "out"));
      ADD_FAILURE() << "no error for " << set << " at " << steps << " steps";
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find("different config"), std::string::npos) << e.what();
    }
  }
  fs::remove_all(root);
}

TEST_F(Sweep, ResultsFromBeforeAKeyExistedMatchWhenTheSweepKeepsItsDefault) {
  ASSERT_EQ(reference_rc_, kSweepOk);
  // A finished case whose summary.json was written before fluid.cell_size existed (the key is
  // removed from its config): the sweep keeps the default, so the results are reused. A sweep
  // that sets the key to another value must refuse them, naming the key.
  const fs::path root = scratch("older");
  const fs::path sweep = write_sweep(root, 3000);
  fs::create_directories(root / "out");
  for (const auto& d : kDirs) {
    fs::copy(ref_out() / d, root / "out" / d, fs::copy_options::recursive);
  }
  const fs::path summary = root / "out" / kDirs[2] / "summary.json";
  nlohmann::json j = nlohmann::json::parse(slurp(summary));
  ASSERT_TRUE(j["config"]["fluid"].contains("cell_size"));
  j["config"]["fluid"].erase("cell_size");
  spit(summary, j.dump(2));
  const auto before = fs::last_write_time(summary);
  ASSERT_EQ(run_sweep(options(sweep, root / "out")), kSweepOk);
  EXPECT_EQ(fs::last_write_time(summary), before) << "the older case was run again";
  EXPECT_EQ(slurp(root / "out" / kDirs[2] / "run.log").find("# sedpack sweep:", 1),
            std::string::npos);

  const fs::path other = write_sweep(root, 3000, "\"fluid.cell_size\" = 0.005\n");
  try {
    run_sweep(options(other, root / "out"));
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("fluid.cell_size"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("different config"), std::string::npos) << e.what();
  }
  fs::remove_all(root);
}

TEST_F(Sweep, AFolderWhoseSummaryIsSupersededOrOlderThanItsCheckpointIsResumed) {
  ASSERT_EQ(reference_rc_, kSweepOk);
  // Copies of the four finished cases. Case 1's final outputs were set aside as NAME.superseded
  // (as an extended resume does before it continues); case 2's summary.json is an hour older
  // than its checkpoint (a resumed run killed after it wrote a newer checkpoint). Both count as
  // interrupted and are resumed; cases 0 and 3 stay finished.
  const fs::path root = scratch("superseded");
  const fs::path sweep = write_sweep(root, 3000);
  const fs::path out = root / "out";
  fs::create_directories(out);
  for (const auto& d : kDirs) fs::copy(ref_out() / d, out / d, fs::copy_options::recursive);
  fs::rename(out / kDirs[1] / "summary.json", out / kDirs[1] / "summary.json.superseded");
  const auto checkpoint_time = fs::last_write_time(out / kDirs[2] / "checkpoint.bin");
  fs::last_write_time(out / kDirs[2] / "summary.json", checkpoint_time - std::chrono::hours(1));
  // A summary.json a moment older than the checkpoint (within the margin for copies made
  // without their times) is still finished.
  const auto c3 = fs::last_write_time(out / kDirs[3] / "checkpoint.bin");
  fs::last_write_time(out / kDirs[3] / "summary.json", c3 - std::chrono::milliseconds(500));
  const std::string s0 = slurp(out / kDirs[0] / "summary.json");

  ASSERT_EQ(run_sweep(options(sweep, out)), kSweepOk);
  for (const std::size_t k : {1, 2}) {
    const std::string log = slurp(out / kDirs[k] / "run.log");
    EXPECT_NE(log.find("# sedpack sweep:", 1), std::string::npos) << kDirs[k] << " not rerun";
    EXPECT_NE(log.find("--resume"), std::string::npos) << kDirs[k] << ":\n" << log;
    EXPECT_TRUE(fs::exists(out / kDirs[k] / "summary.json")) << kDirs[k];
    EXPECT_GE(fs::last_write_time(out / kDirs[k] / "summary.json"),
              fs::last_write_time(out / kDirs[k] / "checkpoint.bin"));
  }
  for (const std::size_t k : {0, 3}) {
    EXPECT_EQ(slurp(out / kDirs[k] / "run.log").find("# sedpack sweep:", 1), std::string::npos)
        << kDirs[k] << " was run again";
  }
  EXPECT_EQ(slurp(out / kDirs[0] / "summary.json"), s0);
  EXPECT_EQ(read_csv(out / "results.csv").size(), 5u);
  fs::remove_all(root);
}

// ------------------------------------------------------------------------------------------------
// Unit level: plan, aggregation, validation
// ------------------------------------------------------------------------------------------------

TEST(SweepPlan, CartesianProductInFileOrderLastKeyFastest) {
  const fs::path root = scratch("plan");
  spit(root / "base.toml", kBase);
  // Quoted dotted keys and TOML's nested form name keys alike; file order, not sorted order.
  spit(root / "s.toml",
       "base = \"base.toml\"\n[grid]\n\"fluid.viscosity\" = [0.0, 1.0]\n"
       "contact.friction = [0, 1000.5]\n\"domain.base\" = [\"floor\", \"random_layer\"]\n");
  const SweepPlan p = load_sweep(root / "s.toml");
  EXPECT_EQ(p.keys,
            (std::vector<std::string>{"fluid.viscosity", "contact.friction", "domain.base"}));
  ASSERT_EQ(p.cases.size(), 8u);
  EXPECT_EQ(p.out, fs::absolute("s")) << "default out: the sweep file's stem, in the cwd";
  // index = (i_viscosity * 2 + i_friction) * 2 + i_base
  const SweepCase& c = p.cases[5];  // viscosity 1.0, friction 0, random_layer
  EXPECT_EQ(c.index, 5u);
  EXPECT_EQ(c.values, (std::vector<std::string>{"1", "0", "random_layer"}));
  EXPECT_EQ(c.dir_name, "fluid.viscosity=1__contact.friction=0__domain.base=random_layer");
  EXPECT_DOUBLE_EQ(c.config.fluid.viscosity, 1.0);
  EXPECT_DOUBLE_EQ(c.config.contact.friction, 0.0);
  EXPECT_EQ(c.config.domain.base, BaseKind::RandomLayer);
  EXPECT_DOUBLE_EQ(p.cases[3].config.contact.friction, 1000.5);
  EXPECT_DOUBLE_EQ(p.cases[3].config.fluid.viscosity, 0.0);
  EXPECT_EQ(p.cases[2].config.domain.base, BaseKind::Floor);
  EXPECT_DOUBLE_EQ(p.cases[5].config.particles.aspect_ratio, 0.6) << "from the base";
  fs::remove_all(root);
}

// A grid over a key that takes a list of numbers: each list is one value of the axis, labelled
// as a list, and a list of anything but numbers is refused.
TEST(SweepPlan, ListsOfNumbersAreGridValues) {
  const fs::path root = scratch("plan_lists");
  spit(root / "base.toml", kBase);
  spit(root / "s.toml",
       "base = \"base.toml\"\n[set]\n\"particles.shape\" = \"ellipsoid\"\n[grid]\n"
       "\"particles.axis_ratios\" = [[0.8, 1.0, 1.25], [0.5, 1, 1.6]]\n");
  const SweepPlan p = load_sweep(root / "s.toml");
  ASSERT_EQ(p.cases.size(), 2u);
  EXPECT_EQ(p.cases[0].values, (std::vector<std::string>{"[0.8, 1, 1.25]"}));
  EXPECT_EQ(p.cases[1].dir_name, "particles.axis_ratios=_0.5__1__1.6_");
  EXPECT_EQ(p.cases[1].config.particles.axis_ratios, (std::vector<double>{0.5, 1.0, 1.6}));
  EXPECT_EQ(p.cases[1].config.particles.shape, GrainShape::Ellipsoid);
  spit(root / "bad.toml",
       "base = \"base.toml\"\n[grid]\n\"particles.sizes\" = [[\"a\"], [\"b\"]]\n");
  try {
    (void)load_sweep(root / "bad.toml");
    ADD_FAILURE() << "a list of strings was taken as a grid value";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("values must be numbers, strings, booleans or lists of "
                                         "numbers, got a list of other values"),
              std::string::npos)
        << e.what();
  }
  fs::remove_all(root);
}

TEST(SweepMean, HandComputedMeansAndStandardErrors) {
  ResultsTable t;
  t.key_columns = {"particles.aspect_ratio", "run.seed", "fluid.viscosity"};
  const std::size_t nf = sweep_figures().size();
  const auto row = [&](std::string a, std::string seed, std::string eta, double phi,
                       std::optional<double> chi) {
    ResultsRow r;
    r.keys = {std::move(a), std::move(seed), std::move(eta)};
    r.figures.assign(nf, std::nullopt);
    r.figures[0] = phi;  // packing_fraction
    r.figures[3] = chi;  // chi
    r.figures[9] = 100;  // n_particles
    return r;
  };
  ASSERT_EQ(sweep_figures()[0], "packing_fraction");
  ASSERT_EQ(sweep_figures()[3], "chi");
  ASSERT_EQ(sweep_figures()[9], "n_particles");
  t.rows = {row("0.5", "1", "0.1", 0.60, 0.1), row("0.5", "2", "0.1", 0.62, 0.3),
            row("1", "1", "0.1", 0.55, std::nullopt), row("0.5", "3", "0.1", 0.64, 0.2),
            row("0.5", "1", "1", 0.50, 0.4)};
  const MeanTable m = mean_over_seeds(t);
  EXPECT_EQ(m.key_columns, (std::vector<std::string>{"particles.aspect_ratio", "fluid.viscosity"}));
  ASSERT_EQ(m.rows.size(), 3u);  // groups in order of first appearance
  EXPECT_EQ(m.rows[0].keys, (std::vector<std::string>{"0.5", "0.1"}));
  EXPECT_EQ(m.rows[0].n_seeds, 3);
  // phi {0.60, 0.62, 0.64}: mean 0.62, sample std 0.02, sem 0.02 / sqrt(3) = 0.011547005...
  EXPECT_NEAR(*m.rows[0].mean[0], 0.62, 1e-15);
  EXPECT_NEAR(*m.rows[0].sem[0], 0.0115470053837925, 1e-15);
  // chi {0.1, 0.3, 0.2}: mean 0.2, sample std 0.1, sem 0.1 / sqrt(3) = 0.057735026918962...
  EXPECT_NEAR(*m.rows[0].mean[3], 0.2, 1e-15);
  EXPECT_NEAR(*m.rows[0].sem[3], 0.0577350269189626, 1e-15);
  EXPECT_NEAR(*m.rows[0].mean[9], 100.0, 0);
  EXPECT_NEAR(*m.rows[0].sem[9], 0.0, 0);
  EXPECT_FALSE(m.rows[0].mean[1]) << "a figure null in every row has no mean";
  EXPECT_EQ(m.rows[1].keys, (std::vector<std::string>{"1", "0.1"}));
  EXPECT_EQ(m.rows[1].n_seeds, 1);
  EXPECT_NEAR(*m.rows[1].mean[0], 0.55, 0);
  EXPECT_FALSE(m.rows[1].sem[0]) << "one seed: no standard error";
  EXPECT_FALSE(m.rows[1].mean[3]) << "spheres: no chi";
  EXPECT_EQ(m.rows[2].keys, (std::vector<std::string>{"0.5", "1"}));
  EXPECT_NEAR(*m.rows[2].mean[3], 0.4, 0);

  // The CSV: empty fields for missing values, shortest round-trip numbers.
  const fs::path root = scratch("mean");
  write_results_mean_csv(m, root / "m.csv");
  const Table csv = read_csv(root / "m.csv");
  ASSERT_EQ(csv.size(), 4u);
  EXPECT_EQ(csv[0][2], "n_seeds");
  EXPECT_EQ(csv[0][3], "packing_fraction_mean");
  EXPECT_EQ(csv[0][4], "packing_fraction_sem");
  EXPECT_EQ(csv[0].size(), 3 + 2 * nf);
  EXPECT_EQ(csv[2][0], "1");
  EXPECT_EQ(csv[2][2], "1");
  EXPECT_EQ(csv[2][3], "0.55");
  EXPECT_EQ(csv[2][4], "");
  EXPECT_EQ(csv[2][column(csv, "chi_mean")], "");

  // Without a run.seed column every row is its own group.
  ResultsTable one = t;
  one.key_columns = {"particles.aspect_ratio", "seed_not_swept", "fluid.viscosity"};
  EXPECT_EQ(mean_over_seeds(one).rows.size(), 5u);
  fs::remove_all(root);
}

TEST(SweepShard, ParsesIOverN) {
  EXPECT_EQ(parse_shard("0/1"), (std::pair<int, int>{0, 1}));
  EXPECT_EQ(parse_shard("3/4"), (std::pair<int, int>{3, 4}));
  for (const char* bad : {"4/4", "-1/4", "1", "1/0", "a/b", "1/2x", ""}) {
    EXPECT_THROW(parse_shard(bad), ConfigError) << bad;
  }
}

struct BadSweep {
  const char* what;
  std::string text;
  std::vector<std::string> must_name;  // every one must appear in the message
};

TEST(SweepValidation, BadSweepFilesAreRefusedWithTheKeyNamed) {
  const fs::path root = scratch("bad");
  spit(root / "base.toml", kBase);
  const std::vector<BadSweep> cases = {
      {"no base", "[grid]\n\"run.seed\" = [1]\n", {"'base' is missing"}},
      {"missing base file",
       "base = \"nowhere.toml\"\n",
       {"base", "nowhere.toml", "does not exist"}},
      {"unknown key",
       "base = \"base.toml\"\n[grid]\n\"particles.aspect_ration\" = [0.5]\n",
       {"particles.aspect_ration", "did you mean 'particles.aspect_ratio'", ":3:"}},
      {"unknown key in [set]",
       "base = \"base.toml\"\n[set]\n\"fluid.viscocity\" = 1.0\n",
       {"fluid.viscocity", "fluid.viscosity"}},
      {"empty list",
       "base = \"base.toml\"\n[grid]\n\"fluid.viscosity\" = []\n",
       {"fluid.viscosity", "empty"}},
      {"mixed types",
       "base = \"base.toml\"\n[grid]\n\"contact.friction\" = [0.0, \"high\"]\n",
       {"contact.friction", "mixed types"}},
      {"wrong type for the key",
       "base = \"base.toml\"\n[grid]\n\"run.seed\" = [1.5, 2.5]\n",
       {"run.seed", "[grid]"}},
      {"out of range",
       "base = \"base.toml\"\n[grid]\n\"particles.aspect_ratio\" = [0.5, 6.0]\n",
       {"particles.aspect_ratio", "6", "case 2 of 2"}},
      {"not a list",
       "base = \"base.toml\"\n[grid]\n\"fluid.viscosity\" = 0.1\n",
       {"fluid.viscosity", "must be a list"}},
      {"grid and set",
       "base = \"base.toml\"\n[grid]\n\"run.seed\" = [1]\n[set]\n\"run.seed\" = 2\n",
       {"run.seed", "[set]"}},
      {"duplicate value",
       "base = \"base.toml\"\n[grid]\n\"run.seed\" = [1, 2, 1]\n",
       {"run.seed", "twice"}},
      {"unknown top-level entry", "base = \"base.toml\"\nseeds = [1, 2]\n", {"seeds"}},
      {"syntax error", "base = \"base.toml\n", {"syntax"}},
      {"too many cases (a fuzz finding: 10^20 overflowed the count)",
       [] {
         std::string t = "base = \"base.toml\"\n[grid]\n";
         for (const char* k : {"run.seed", "run.max_steps", "run.max_time", "contact.friction",
                               "fluid.viscosity", "particles.density"}) {
           t += std::string("\"") + k + "\" = [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]\n";
         }
         return t;
       }(),
       {"makes 10 x 10 x 10 x 10 x 10 x 10 cases, more than 100000"}},
  };
  for (const auto& c : cases) {
    const fs::path f = root / "s.toml";
    spit(f, c.text);
    SweepOptions o;
    o.sweep_file = f;
    o.out = root / "out";
    o.quiet = true;
    o.sedpack_binary = SEDPACK_BINARY;
    try {
      run_sweep(o);
      ADD_FAILURE() << c.what << ": accepted";
    } catch (const ConfigError& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(f.string()), std::string::npos) << c.what << ": " << msg;
      for (const auto& s : c.must_name) {
        EXPECT_NE(msg.find(s), std::string::npos) << c.what << ": '" << s << "' not in: " << msg;
      }
    }
    EXPECT_FALSE(fs::exists(root / "out")) << c.what << ": something ran";
  }
  fs::remove_all(root);
}

}  // namespace
