// Hostile and careless input, faults and signals through the real command line
// (docs/RELIABILITY.md): every case refuses with the documented exit code and a message that
// names the problem, and nothing already written is lost.
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include "regression/cli_harness.hpp"
#include "sedpack/engine/checkpoint.hpp"
#include "sedpack/io/input_error.hpp"

namespace sedpack::regression {
namespace {

using namespace std::chrono_literals;

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

// ---- values that pass their key's range but not the plausibility checks ----------------------

struct BadSet {
  std::string set;             // --set key=value
  std::string message;         // a fragment the refusal must contain
  bool no_step_limit = false;  // also --set run.max_steps=0
};

TEST(Hostile, ImplausibleValuesAreRefusedBeforeTheRunWithTheKeyNamed) {
  TempDir tmp;
  const fs::path cfg = tmp / "tiny.toml";
  write_text(cfg, tiny_config() + run_section(200));
  const std::vector<BadSet> cases = {
      {"particles.equivalent_radius=1e-20", "particles.equivalent_radius = 1e-20 m is below"},
      {"fluid.gravity=1e30", "lower fluid.gravity or raise contact.normal_stiffness"},
      {"fluid.gravity=1e15", "lower fluid.gravity or raise contact.normal_stiffness"},
      {"domain.height=1e12", "domain.height = 1000000000000 m is more than 10000 grain diameters"},
      {"run.threads=100000", "run.threads = 100000 is out of range [0, 1024]"},
      {"particles.count=1000000000000", "grains (and up to 25.2 in the base layer) need about"},
      {"domain.width=3", "is domain.width in metres?"},
      {"analysis.slab=[1.2, 2.2]", "analysis.slab = [1.2, 2.2] m lies outside the column"},
      {"analysis.profile_bin=1e-9", "analysis.profile_bin = 1e-09 m would cut"},
      {"analysis.slab_thickness=2", "analysis.slab_thickness = 2 m is thicker"},
      {"output.frame_interval=1e-12",
       "output.frame_interval = 1e-12 s is shorter than the time step", true},
  };
  for (const BadSet& c : cases) {
    const fs::path out = tmp / "out";
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<std::string> args = {"run", cfg.string(), "--out", out.string(),
                                     "-q",  "--set",      c.set};
    if (c.no_step_limit) args.insert(args.end(), {"--set", "run.max_steps=0"});
    const Outcome r = sedpack(tmp, args);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_EQ(r.code, 2) << c.set << "\n" << r.err;
    EXPECT_TRUE(contains(r.err, c.message)) << c.set << "\n" << r.err;
    EXPECT_FALSE(fs::exists(out / "summary.json")) << c.set;
    EXPECT_LT(seconds, 20.0) << c.set << ": refused only after " << seconds << " s";
  }
}

TEST(Hostile, KeySuggestionsKnowThePapersSymbolsAndPrefixes) {
  TempDir tmp;
  const fs::path cfg = tmp / "tiny.toml";
  write_text(cfg, tiny_config() + run_section(10));
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"particles.aspect", "particles.aspect_ratio"},
      {"fluid.eta", "fluid.viscosity"},
      {"contact.mu", "contact.friction"},
      {"fluid.rho", "fluid.density"},
      {"run.dt", "run.time_step"},
      {"domain.widht", "domain.width"},
  };
  for (const auto& [typed, meant] : cases) {
    const Outcome r = sedpack(tmp, {"run", cfg.string(), "--set", typed + "=1"});
    EXPECT_EQ(r.code, 2);
    EXPECT_TRUE(contains(r.err, "did you mean '" + meant + "'?")) << typed << ": " << r.err;
  }
}

// ---- initial states read from a CSV ------------------------------------------------------------

constexpr double kA = 0.0014228;  // alpha = 0.6, r_v = 2 mm: a = alpha b, a b^2 = r_v^3
constexpr double kB = 0.0023713;

struct Row {
  double x, y, z, vz = 0.0, wx = 0.0, a = kA, b = kB;
  int fixed = 0;
};

void write_grains(const fs::path& p, const std::vector<Row>& rows) {
  std::string s = "id,x,y,z,qw,qx,qy,qz,vx,vy,vz,wx,wy,wz,a,b,fixed\n";
  int id = 0;
  for (const Row& r : rows) {
    s += fmt::format("{},{},{},{},1,0,0,0,0,0,{},{},0,0,{},{},{}\n", id++, r.x, r.y, r.z, r.vz,
                     r.wx, r.a, r.b, r.fixed);
  }
  write_text(p, s);
}

std::string csv_config(const fs::path& csv, double width, const std::string& extra = "") {
  return fmt::format(
      "[domain]\nwidth = {}\nheight = 0.03\nbase = \"floor\"\n[particles]\ninitial = \"{}\"\n"
      "{}[run]\nthreads = 1\nmax_steps = 200\n",
      width, csv.string(), extra);
}

TEST(Hostile, CsvGrainsOutsideTheBoxTooFastOrOverlappingAreRefusedNamingTheGrain) {
  TempDir tmp;
  struct Case {
    std::vector<Row> rows;
    double width;
    std::string message;
  };
  const Row ok{0.0075, 0.0075, 0.003};
  const std::vector<Case> cases = {
      {{ok, {0.0075, 0.0075, 1e8}}, 0.015, "grain id 1: z = 100000000 m lies outside"},
      {{ok, {1e307, 0.0075, 0.01}}, 0.015, "grain id 1: (x, y) = (1e+307, 0.0075) m"},
      {{ok, {0.0075, 0.0075, 0.01, 0.0, 1e100}}, 0.015, "grain id 1: speed |v| = 0 m/s, tip speed"},
      {{ok, {0.0075, 0.0075, 0.01, 1e3}}, 0.015, "grain id 1: speed |v| = 1000 m/s"},
      {{{0.01, 0.01, 0.01, 0.0, 0.0, 0.003, 0.009}}, 0.02, "needs domain.width >= 4 b = 0.036 m"},
      {{ok, {0.0075, 0.0075, 0.004}}, 0.015, "grain id 0 overlaps grain id 1 by"},
      {{ok, {0.0075, 0.0075, -0.001}}, 0.015, "grain id 1: z = -0.001 m lies outside"},
  };
  int k = 0;
  for (const Case& c : cases) {
    const fs::path csv = tmp / fmt::format("grains{}.csv", k);
    const fs::path cfg = tmp / fmt::format("c{}.toml", k++);
    write_grains(csv, c.rows);
    write_text(cfg, csv_config(csv, c.width));
    const Outcome r = sedpack(tmp, {"run", cfg.string(), "--out", (tmp / "out").string(), "-q"});
    EXPECT_EQ(r.code, 2) << c.message << "\n" << r.err;
    EXPECT_TRUE(contains(r.err, csv.string())) << r.err;
    EXPECT_TRUE(contains(r.err, c.message)) << c.message << "\n" << r.err;
  }
}

// Triaxial grains (column c) are held to their shortest semi-axis: two grains with semi-axes
// a = 2 mm (x), c = 3 mm (y), b = 1 mm (z) stacked along z overlapping by 0.6 mm, 60 % of the
// shortest (above the 50 % limit) but 30 % of a, are refused; by 0.4 mm they run (on the engine
// of triaxial grains).
TEST(Hostile, TriaxialCsvOverlapIsMeasuredAgainstTheShortestSemiAxis) {
  TempDir tmp;
  for (const double overlap : {0.0006, 0.0004}) {
    const fs::path csv = tmp / fmt::format("tri{}.csv", overlap);
    const fs::path cfg = tmp / fmt::format("tri{}.toml", overlap);
    write_text(csv, fmt::format("id,x,y,z,qw,qx,qy,qz,vx,vy,vz,wx,wy,wz,a,b,c,fixed\n"
                                "0,0.0075,0.0075,0.0012,1,0,0,0,0,0,0,0,0,0,0.002,0.001,0.003,0\n"
                                "1,0.0075,0.0075,{},1,0,0,0,0,0,0,0,0,0,0.002,0.001,0.003,0\n",
                                0.0012 + 0.002 - overlap));
    write_text(cfg, csv_config(csv, 0.015));
    const Outcome r = sedpack(tmp, {"run", cfg.string(), "--out", (tmp / "out").string(), "-q"});
    if (overlap > 0.0005) {
      EXPECT_EQ(r.code, 2) << r.err;
      EXPECT_TRUE(contains(r.err, "grain id 0 overlaps grain id 1 by 0.0006 m, 60.0 %")) << r.err;
    } else {
      EXPECT_EQ(r.code, 0) << r.err;
    }
  }
}

TEST(Hostile, ValidCsvStatesAreAccepted) {
  // A fixed sphere half buried in the floor (a rough floor), and two mobile spheres overlapping
  // by 20 % of their radius (below the engine's runaway limit of 50 %: soft packings do that).
  TempDir tmp;
  const double r = 0.002;
  const std::vector<std::vector<Row>> states = {
      {{0.0075, 0.0075, -0.0005, 0.0, 0.0, r, r, 1}, {0.0075, 0.0075, 0.006, 0.0, 0.0, r, r}},
      {{0.005, 0.0075, 0.003, 0.0, 0.0, r, r},
       {0.005 + 1.8 * 2 * r / 2, 0.0075, 0.003, 0.0, 0.0, r, r}},
  };
  int k = 0;
  for (const auto& rows : states) {
    const fs::path csv = tmp / fmt::format("ok{}.csv", k);
    const fs::path cfg = tmp / fmt::format("ok{}.toml", k++);
    write_grains(csv, rows);
    write_text(cfg, csv_config(csv, 0.015));
    const Outcome o = sedpack(tmp, {"run", cfg.string(), "--out", (tmp / "out").string(), "-q"});
    EXPECT_EQ(o.code, 0) << o.err;
  }
}

TEST(Hostile, AHugeCsvIsRefusedBeforeItIsRead) {
  // 600 MiB (sparse: no disk is used) is refused from its size alone, not read into memory.
  TempDir tmp;
  const fs::path csv = tmp / "huge.csv";
  write_text(csv, "id,x,y,z,qw,qx,qy,qz,vx,vy,vz,wx,wy,wz,a,b,fixed\n");
  fs::resize_file(csv, std::uintmax_t{600} << 20);
  const fs::path cfg = tmp / "c.toml";
  write_text(cfg, csv_config(csv, 0.015));
  const Outcome r = sedpack(tmp, {"run", cfg.string(), "--out", (tmp / "out").string(), "-q"});
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_TRUE(contains(r.err, csv.string() + ": the file is 629145600 bytes, more than the "
                                             "536870912 this reader takes"))
      << r.err;
}

TEST(Hostile, AGrainThatLeavesTheDomainStopsTheRunWithExit3) {
  // Dry, no gravity: a grain launched upwards at 20 m/s from the top of a 3 cm column passes
  // z = 100 columns = 3 m after ~0.15 s; the run stops there naming it instead of rebuilding
  // its pair list over a growing extent.
  TempDir tmp;
  const fs::path csv = tmp / "g.csv";
  write_grains(csv, {{0.0075, 0.0075, 0.003}, {0.0075, 0.0075, 0.025, 20.0}});
  const fs::path cfg = tmp / "c.toml";
  write_text(cfg, fmt::format("[domain]\nwidth = 0.015\nheight = 0.03\nbase = \"floor\"\n"
                              "[particles]\ninitial = \"{}\"\n[fluid]\ndensity = 0\nviscosity = 0\n"
                              "gravity = 0\n[run]\nthreads = 1\nmax_time = 1\n",
                              csv.string()));
  const Outcome r = sedpack(tmp, {"run", cfg.string(), "--out", (tmp / "out").string(), "-q"});
  EXPECT_EQ(r.code, 3) << r.err;
  EXPECT_TRUE(contains(r.err, "grain id 1 left the domain")) << r.err;
  EXPECT_TRUE(contains(r.err, "the last good checkpoint (step")) << r.err;
}

// ---- analyze and render --------------------------------------------------------------------

TEST(Hostile, AnalyzeRefusesALoneCsvAndGrainsOutsideTheBox) {
  TempDir tmp;
  const fs::path dir = tmp / "state";
  fs::create_directories(dir);
  write_grains(dir / "particles.csv", {{0.0075, 0.0075, 0.003}, {0.0075, 0.0075, 0.01}});
  Outcome r = sedpack(tmp, {"analyze", (dir / "particles.csv").string()});
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_TRUE(contains(r.err, "the state's box width is needed")) << r.err;
  EXPECT_FALSE(fs::exists(dir / "analysis"));
  // with the width given it runs
  r = sedpack(tmp,
              {"analyze", (dir / "particles.csv").string(), "-q", "--set", "domain.width=0.015"});
  EXPECT_EQ(r.code, 0) << r.err;
  // a grain at x = 1e307 against a 1.5 cm box
  write_grains(dir / "particles.csv", {{0.0075, 0.0075, 0.003}, {1e307, 0.0075, 0.01}});
  write_text(dir / "config.toml", "[domain]\nwidth = 0.015\n");
  r = sedpack(tmp, {"analyze", (dir / "particles.csv").string()});
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_TRUE(contains(r.err, "grain id 1 at (x, y) = (1e+307, 0.0075) m lies outside")) << r.err;
}

TEST(Hostile, CommandLineMistakesExitWith2AndHelpWith0) {
  TempDir tmp;
  for (const std::vector<std::string>& args : {std::vector<std::string>{},
                                               {"run", "--bogus"},
                                               {"frobnicate"},
                                               {"render", "somewhere", "--width", "0"},
                                               {"sweep"},
                                               {"run", "a.toml", "--set"}}) {
    const Outcome r = sedpack(tmp, args);
    EXPECT_EQ(r.code, 2) << fmt::format("{}", fmt::join(args, " ")) << "\n" << r.err;
  }
  const Outcome help = sedpack(tmp, {"--help"});
  EXPECT_EQ(help.code, 0);
  EXPECT_TRUE(contains(help.out, "Exit codes: 0 ok; 1 I/O or system error")) << help.out;
}

// `sweep --collect --summaries` through the command line: one folder per --summaries; and the
// Phi_SLP study's committed summaries (docs/REPRODUCTION.md) are all
// cases of its mu = 1000 preset, of the config it gives them, and collected from the folders.
TEST(Hostile, SweepCollectReadsTheStudysCommittedSummaries) {
  TempDir tmp;
  const fs::path preset = kSourceDir / "examples/sweeps/slp.toml";
  const fs::path slp = kSourceDir / "docs/figures/slp/cases";
  const fs::path bed = kSourceDir / "docs/figures/slp_bed_54/cases";
  Outcome r = sedpack(
      tmp, {"sweep", preset.string(), "--collect", "--summaries", slp.string(), bed.string()});
  EXPECT_EQ(r.code, 2) << "one folder per --summaries\n" << r.err;

  // The committed mu = 1000 cases (folder names without a friction key) and the bed-height ones.
  std::size_t expected = 0;
  for (const auto& dir : {slp, bed}) {
    for (const auto& e : fs::directory_iterator(dir)) {
      const std::string name = e.path().filename().string();
      if (name.find("contact.friction") == std::string::npos &&
          fs::exists(e.path() / "summary.json"))
        ++expected;
    }
  }
  ASSERT_GE(expected, 8u);
  r = sedpack(tmp, {"sweep", preset.string(), "--collect", "--out", (tmp / "tables").string(),
                    "--summaries", slp.string(), "--summaries", bed.string(), "--quiet"});
  EXPECT_EQ(r.code, expected == 128 ? 0 : 4) << "4 while some cases have no summary\n" << r.err;
  EXPECT_TRUE(contains(r.err, fmt::format("sweep: {} of 128 cases collected", expected))) << r.err;
  EXPECT_TRUE(contains(r.err, fmt::format("({} from --summaries)", expected))) << r.err;
  EXPECT_EQ(lines_of(tmp / "tables" / "results.csv").size(), expected + 1);
}

TEST(Hostile, AnOutputFolderThatCannotBeCreatedExitsWith1AndTheReason) {
  TempDir tmp;
  const fs::path cfg = tmp / "tiny.toml";
  write_text(cfg, tiny_config() + run_section(10));
  write_text(tmp / "file", "a file, not a folder");
  const Outcome r = sedpack(tmp, {"run", cfg.string(), "--out", (tmp / "file" / "out").string()});
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_TRUE(contains(r.err, "Not a directory")) << r.err;
}

// ---- checkpoints ------------------------------------------------------------------------------

/// A finished tiny run in tmp/name (its checkpoint is ~20 KB).
fs::path finished_run(const TempDir& tmp, const std::string& name, long steps = 60) {
  const fs::path cfg = tmp / (name + ".toml");
  write_text(cfg, tiny_config() + run_section(steps));
  fs::path out = tmp / name;
  const Outcome r = sedpack(tmp, {"run", cfg.string(), "--out", out.string(), "-q"});
  EXPECT_EQ(r.code, 0) << r.err;
  return out;
}

// The fuzzer's checkpoint seeds (fuzz/corpus/fuzz_checkpoint/) are in this build's format: the
// good ones parse (so that the fuzzer starts past the format check and reaches the parser), the
// bad_* ones are refused. A format change without `fuzz/make_checkpoint_seeds.sh` fails here.
TEST(Hostile, TheCheckpointSeedCorpusIsInThisBuildsFormat) {
  const fs::path corpus = fs::path(SEDPACK_SOURCE_DIR) / "fuzz" / "corpus" / "fuzz_checkpoint";
  int good = 0, bad = 0;
  for (const auto& e : fs::directory_iterator(corpus)) {
    const std::string name = e.path().filename().string();
    const std::string bytes = slurp(e.path());
    if (name.rfind("bad_", 0) == 0) {
      EXPECT_THROW(check_checkpoint(bytes, name, true), InputError) << name;
      ++bad;
    } else {
      EXPECT_NO_THROW(check_checkpoint(bytes, name, true)) << name;
      ++good;
    }
  }
  EXPECT_GE(good, 4);
  EXPECT_GE(bad, 6);
}

TEST(Hostile, EveryCorruptionOfACheckpointIsRefusedBeforeItIsUsed) {
  TempDir tmp;
  const fs::path run = finished_run(tmp, "run");
  const std::string good = slurp(run / "checkpoint.bin");
  ASSERT_GT(good.size(), 1000u);
  EXPECT_NO_THROW(check_checkpoint(good, "good", true));
  // Every single-byte flip (in-process: the same reader as --resume), truncation at every
  // length, and appended bytes.
  int accepted = 0;
  for (std::size_t k = 0; k < good.size(); ++k) {
    std::string bad = good;
    bad[k] = static_cast<char>(bad[k] ^ 0x5a);
    try {
      check_checkpoint(bad, "bad", true);
      ++accepted;
    } catch (const InputError&) {
    }
  }
  EXPECT_EQ(accepted, 0) << "of " << good.size() << " flipped bytes";
  for (std::size_t len = 0; len < good.size(); len += 7) {
    EXPECT_THROW(check_checkpoint(good.substr(0, len), "short", true), InputError) << len;
  }
  EXPECT_THROW(check_checkpoint(good + "x", "long", true), InputError);
  // Through the command line: each refusal exits 2, names the file, and changes nothing.
  const fs::path file = run / "checkpoint.bin";
  const std::string summary = slurp(run / "summary.json");
  for (const std::string& bad : {good.substr(0, good.size() / 2), good + std::string(70, 'x'), [&] {
                                   std::string b = good;
                                   b[b.size() / 3] ^= 1;
                                   return b;
                                 }()}) {
    write_text(file, bad);
    const Outcome r = sedpack(tmp, {"run", "--resume", run.string(), "-q"});
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_TRUE(contains(r.err, "cannot resume from '" + file.string() + "'")) << r.err;
    EXPECT_EQ(slurp(file), bad);
    EXPECT_EQ(slurp(run / "summary.json"), summary);
  }
}

TEST(Hostile, ACheckpointFromAnotherRunIsRefused) {
  TempDir tmp;
  const fs::path a = finished_run(tmp, "a");
  const fs::path cfg_b = tmp / "b.toml";
  write_text(cfg_b, tiny_config() + run_section(60) + "[contact]\nfriction = 0.3\n");
  const fs::path b = tmp / "b";
  ASSERT_EQ(sedpack(tmp, {"run", cfg_b.string(), "--out", b.string(), "-q"}).code, 0);
  fs::copy_file(b / "checkpoint.bin", a / "checkpoint.bin", fs::copy_options::overwrite_existing);
  const Outcome r =
      sedpack(tmp, {"run", "--resume", a.string(), "-q", "--set", "run.max_steps=100"});
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_TRUE(contains(r.err, "disagrees with the checkpoint (contact.friction = 1000.0 there"))
      << r.err;
}

// ---- signals and stale outputs -----------------------------------------------------------------

/// Waits until `path` exists (or the time is up).
bool wait_for_file(const fs::path& path, std::chrono::seconds limit) {
  const auto end = std::chrono::steady_clock::now() + limit;
  while (std::chrono::steady_clock::now() < end) {
    if (fs::exists(path)) return true;
    std::this_thread::sleep_for(20ms);
  }
  return false;
}

TEST(Hostile, SigtermAndSighupCheckpointLikeCtrlCAndTheRunResumes) {
  for (const int sig : {SIGTERM, SIGHUP}) {
    TempDir tmp;
    const fs::path cfg = tmp / "tiny.toml";
    write_text(cfg, tiny_config() + run_section(100000000));
    const fs::path out = tmp / "run";
    {
      Child c({"run", cfg.string(), "--out", out.string()}, tmp / "o", tmp / "e");
      // The first checkpoint comes at the first series row, long before checkpoint_interval.
      ASSERT_TRUE(wait_for_file(out / "checkpoint.bin", 20s * kTimeScale));
      c.signal(sig);
      EXPECT_EQ(c.wait(20s), 128 + sig);
    }
    const std::string err = slurp(tmp / "e");
    EXPECT_TRUE(contains(err, sig == SIGTERM ? "stopped by SIGTERM at" : "stopped by SIGHUP at"))
        << err;
    const Outcome r = sedpack(tmp, {"run", "--resume", out.string(), "-q", "--set",
                                    "run.max_steps=" + std::to_string(20000)});
    EXPECT_EQ(r.code, 0) << r.err;
    EXPECT_TRUE(fs::exists(out / "summary.json"));
  }
}

TEST(Hostile, AKilledExtensionLeavesNoFinalLookingOutputs) {
  // A finished run, extended with --resume and killed (SIGKILL: no handler runs): its old
  // summary and state are set aside as *.superseded, so nobody (a sweep included) takes the
  // folder for a finished run of the new length.
  TempDir tmp;
  const fs::path run = finished_run(tmp, "run");
  const std::string old_summary = slurp(run / "summary.json");
  {
    Child c({"run", "--resume", run.string(), "--set", "run.max_steps=100000000"}, tmp / "o",
            tmp / "e");
    ASSERT_TRUE(wait_for_file(run / "summary.json.superseded", 20s * kTimeScale))
        << slurp(tmp / "e");
    c.signal(SIGKILL);
    c.wait(20s);
  }
  EXPECT_FALSE(fs::exists(run / "summary.json"));
  EXPECT_FALSE(fs::exists(run / "particles.csv"));
  EXPECT_EQ(slurp(run / "summary.json.superseded"), old_summary);
  EXPECT_TRUE(fs::exists(run / "checkpoint.bin"));
  // and config.toml now says what the checkpoint holds: a further resume is accepted
  EXPECT_TRUE(contains(slurp(run / "config.toml"), "max_steps = 100000000"));
  // A fresh run into the folder removes the superseded files with the rest.
  const Outcome fresh =
      sedpack(tmp, {"run", (tmp / "run.toml").string(), "--out", run.string(), "-q"});
  EXPECT_EQ(fresh.code, 0) << fresh.err;
  EXPECT_FALSE(fs::exists(run / "summary.json.superseded"));
  EXPECT_FALSE(fs::exists(run / "particles.csv.superseded"));
}

TEST(Hostile, TwoRunsIntoOneFolderTheSecondIsRefused) {
  TempDir tmp;
  const fs::path cfg = tmp / "tiny.toml";
  write_text(cfg, tiny_config() + run_section(100000000));
  const fs::path out = tmp / "run";
  Child c({"run", cfg.string(), "--out", out.string()}, tmp / "o", tmp / "e");
  ASSERT_TRUE(wait_for_file(out / "checkpoint.bin", 20s * kTimeScale));
  const Outcome r = sedpack(tmp, {"run", cfg.string(), "--out", out.string(), "-q"});
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_TRUE(contains(r.err, "is in use by another sedpack run")) << r.err;
  c.signal(SIGINT);
  EXPECT_EQ(c.wait(20s), 130);
}

}  // namespace
}  // namespace sedpack::regression
