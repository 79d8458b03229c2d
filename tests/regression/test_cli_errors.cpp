// Bad input is rejected before anything runs (docs/RELIABILITY.md, "Refusals before anything
// runs"): exit code 2, no output folder, and a message that names the key, the file, or for a
// malformed CSV the file, the line and the column.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>

#include "cli_harness.hpp"
#include "sedpack/config/config.hpp"
#include "sedpack/io/build_info.hpp"

namespace sedpack::regression {
namespace {

/// Runs `sedpack run CONFIG --out DIR ...` on a bad config and checks the rejection contract.
void expect_rejected(const TempDir& tmp, const std::string& toml,
                     const std::vector<std::string>& sets,
                     const std::vector<std::string>& needles) {
  const fs::path cfg = tmp / "bad.toml";
  const fs::path out = tmp / "out";
  write_text(cfg, toml);
  std::vector<std::string> args{"run", cfg.string(), "--out", out.string(), "--quiet"};
  for (const auto& s : sets) {
    args.push_back("--set");
    args.push_back(s);
  }
  const Outcome r = sedpack(tmp, args);
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_FALSE(fs::exists(out)) << "a rejected run created its output folder";
  for (const auto& n : needles)
    EXPECT_NE(r.err.find(n), std::string::npos) << "'" << n << "' not in: " << r.err;
}

TEST(CliErrors, UnknownKeyIsNamedWithTheFileLine) {
  TempDir tmp;
  expect_rejected(tmp, tiny_config("[fluid]\nviscosty = 0.1\n") + run_section(10), {},
                  {"bad.toml:9", "fluid.viscosty", "fluid.viscosity"});
}

TEST(CliErrors, WrongTypeIsNamed) {
  TempDir tmp;
  expect_rejected(tmp, "[particles]\ncount = \"many\"\n", {}, {"bad.toml:2", "particles.count"});
}

TEST(CliErrors, OutOfRangeIsNamedWithTheRange) {
  TempDir tmp;
  expect_rejected(tmp, "[contact]\nrestitution = 1.5\n", {}, {"contact.restitution", "(0, 1]"});
}

TEST(CliErrors, BadOverridesAreNamed) {
  TempDir tmp;
  expect_rejected(tmp, tiny_config() + run_section(10), {"run.threadz=2"},
                  {"--set run.threadz=2", "run.threadz"});
  expect_rejected(tmp, tiny_config() + run_section(10), {"run.max_steps=-5"},
                  {"run.max_steps", "[0, inf)"});
}

// `sedpack keys --markdown` prints the key table of docs/CONFIG.md; `sedpack keys KEY` one key;
// an unknown key is bad input (exit 2) with the closest key named.
TEST(CliErrors, KeysListsTheKeyTableAndNamesAnUnknownKey) {
  TempDir tmp;
  const Outcome md = sedpack(tmp, {"keys", "--markdown"});
  EXPECT_EQ(md.code, 0) << md.err;
  EXPECT_EQ(md.out, sedpack::config_keys_markdown());
  const Outcome one = sedpack(tmp, {"keys", "contact.friction"});
  EXPECT_EQ(one.code, 0) << one.err;
  EXPECT_EQ(one.out.rfind("contact.friction = 1000  [–]  allowed: [0, inf)\n", 0), 0u) << one.out;
  const Outcome bad = sedpack(tmp, {"keys", "contact.fricton"});
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.err.find("did you mean 'contact.friction'"), std::string::npos) << bad.err;
  const Outcome help = sedpack(tmp, {"run", "--help"});
  EXPECT_EQ(help.code, 0);
  EXPECT_NE(help.out.find("fluid.viscosity"), std::string::npos) << help.out;
}

TEST(CliErrors, VersionNamesTheBuildsCommitAndCompiler) {
  TempDir tmp;
  const Outcome v = sedpack(tmp, {"--version"});
  EXPECT_EQ(v.code, 0) << v.err;  // no subcommand needed
  const sedpack::BuildInfo b = sedpack::build_info();
  EXPECT_EQ(v.out, sedpack::build_line(b) + "\n");
  // The commit is the source tree's (40 hex digits) or "unknown" outside a git work tree.
  const std::string c(b.commit);
  EXPECT_TRUE(c == "unknown" ||
              (c.size() == 40 && c.find_first_not_of("0123456789abcdef") == std::string::npos))
      << c;
  EXPECT_NE(v.out.find(c.substr(0, 12)), std::string::npos) << v.out;
  EXPECT_NE(v.out.find(std::string(b.compiler)), std::string::npos) << v.out;
  EXPECT_FALSE(b.compiler.empty());
}

TEST(CliErrors, MissingConfigFileIsNamed) {
  TempDir tmp;
  const fs::path out = tmp / "out";
  const fs::path missing = tmp / "no-such-config.toml";
  const Outcome r = sedpack(tmp, {"run", missing.string(), "--out", out.string()});
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_FALSE(fs::exists(out));
  EXPECT_NE(r.err.find(missing.string()), std::string::npos) << r.err;
}

TEST(CliErrors, MissingInitialCsvIsNamed) {
  TempDir tmp;
  expect_rejected(tmp, "[particles]\ninitial = \"states/none.csv\"\n", {},
                  {"particles.initial", (tmp / "states/none.csv").string()});
}

// A particles CSV with a non-numeric z on its third line (second grain): the message names the
// file, line 3 and column 'z', both as a run's initial state and for `analyze`.
TEST(CliErrors, MalformedParticlesCsvNamesLineAndColumn) {
  TempDir tmp;
  const fs::path csv = tmp / "state.csv";
  write_text(csv,
             "id,x,y,z,qw,qx,qy,qz,vx,vy,vz,wx,wy,wz,a,b,fixed\n"
             "0,0.005,0.005,0.005,1,0,0,0,0,0,0,0,0,0,0.001,0.002,1\n"
             "1,0.005,0.005,zz,1,0,0,0,0,0,0,0,0,0,0.001,0.002,0\n");
  expect_rejected(tmp, "[domain]\nwidth = 0.015\n[particles]\ninitial = \"state.csv\"\n", {},
                  {csv.string() + ":3", "column 'z'", "'zz'"});

  const fs::path cfg = tmp / "ok.toml";
  write_text(cfg, "[domain]\nwidth = 0.015\n");
  const fs::path out = tmp / "analysis";
  const Outcome r =
      sedpack(tmp, {"analyze", csv.string(), "--config", cfg.string(), "--out", out.string()});
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_FALSE(fs::exists(out));
  EXPECT_NE(r.err.find(csv.string() + ":3"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("column 'z'"), std::string::npos) << r.err;
}

// A missing column is reported on the header line.
TEST(CliErrors, MissingCsvColumnIsNamed) {
  TempDir tmp;
  const fs::path csv = tmp / "state.csv";
  write_text(csv,
             "id,x,y,z,qw,qx,qy,qz,vx,vy,vz,wx,wy,wz,a,fixed\n"
             "0,0.005,0.005,0.005,1,0,0,0,0,0,0,0,0,0,0.001,1\n");
  expect_rejected(tmp, "[domain]\nwidth = 0.015\n[particles]\ninitial = \"state.csv\"\n", {},
                  {csv.string() + ":1", "'b'"});
}

TEST(CliErrors, ResumeWithoutCheckpointIsRejected) {
  TempDir tmp;
  fs::create_directories(tmp / "empty");
  const Outcome r = sedpack(tmp, {"run", "--resume", (tmp / "empty").string()});
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find((tmp / "empty" / "checkpoint.bin").string()), std::string::npos) << r.err;
  EXPECT_TRUE(fs::is_empty(tmp / "empty"));
}

TEST(CliErrors, ResumeFromAnotherCheckpointFormatIsRejectedAndLeftAlone) {
  // A checkpoint starts with its format string (a 64-bit length, then the characters); one of
  // another format version (here version 1, before the pair list kept its build reference) is
  // refused with a message saying so, and one that is not a checkpoint at all likewise.
  TempDir tmp;
  for (const std::string& magic : {std::string("SEDPACK-CHECKPOINT-1"), std::string("GARBAGE!")}) {
    const fs::path dir = tmp / ("old_" + std::to_string(magic.size()));
    fs::create_directories(dir);
    std::string bytes(8, '\0');
    const std::uint64_t n = magic.size();
    std::memcpy(bytes.data(), &n, sizeof n);
    bytes += magic + "rest of an old checkpoint";
    write_text(dir / "checkpoint.bin", bytes);
    const Outcome r = sedpack(tmp, {"run", "--resume", dir.string()});
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find((dir / "checkpoint.bin").string()), std::string::npos) << r.err;
    const char* why = magic == "GARBAGE!" ? "not a sedpack checkpoint" : "another sedpack version";
    EXPECT_NE(r.err.find(why), std::string::npos) << r.err;
    EXPECT_EQ(slurp(dir / "checkpoint.bin"), bytes);  // nothing overwritten
  }
}

}  // namespace
}  // namespace sedpack::regression
