// `sedpack run` and `sedpack analyze` end to end (docs/FORMATS.md, docs/RELIABILITY.md): the output
// files and their headers, bitwise resume and thread determinism through the command line,
// analyze reproducing a run's own summary, fixed grains, and a failing run's diagnostic.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <regex>

#include "cli_harness.hpp"

namespace sedpack::regression {
namespace {

/// Runs `sedpack run CFG --out DIR --quiet [--set ...]` and expects success.
void run_ok(const TempDir& tmp, const fs::path& cfg, const fs::path& out,
            const std::vector<std::string>& sets = {}) {
  std::vector<std::string> args{"run", cfg.string(), "--out", out.string(), "--quiet"};
  for (const auto& s : sets) {
    args.push_back("--set");
    args.push_back(s);
  }
  const Outcome r = sedpack(tmp, args);
  ASSERT_EQ(r.code, 0) << r.err;
}

/// The largest value of series.csv column `name`.
double series_max(const fs::path& series, const std::string& name) {
  const auto rows = lines_of(series);
  std::vector<std::string> header;
  std::stringstream hs(rows.at(0));
  for (std::string c; std::getline(hs, c, ',');) header.push_back(c);
  const auto col = std::find(header.begin(), header.end(), name) - header.begin();
  double best = -INFINITY;
  for (std::size_t r = 1; r < rows.size(); ++r) {
    std::stringstream ss(rows[r]);
    std::string c;
    for (long k = 0; k <= col; ++k) std::getline(ss, c, ',');
    best = std::max(best, std::stod(c));
  }
  return best;
}

/// The comma-separated fields of one CSV line.
std::vector<std::string> fields_of(const std::string& line) {
  std::vector<std::string> f;
  std::stringstream ss(line);
  for (std::string c; std::getline(ss, c, ',');) f.push_back(c);
  return f;
}

TEST(CliRun, WritesEveryOutputWithTheSpecHeadersAndSummaryKeys) {
  TempDir tmp;
  const fs::path cfg = tmp / "tiny.toml";
  // 1000 steps with a frame every 2e-4 s: the initial frame, the periodic ones, the final one.
  write_text(cfg, tiny_config() + run_section(1000) + "[output]\nframe_interval = 2e-4\n");
  const fs::path out = tmp / "run";
  run_ok(tmp, cfg, out);

  const auto j = read_json(out / "summary.json");
  for (const char* key :
       {"packing_fraction", "contact_number", "contact_number_no_rattlers", "chi", "s2", "qzz",
        "bed_bottom", "bed_top", "slab", "n_particles", "n_in_slab", "settled", "sim_time", "steps",
        "time_step", "wall_seconds", "threads", "compaction_per_doubling", "config"}) {
    EXPECT_TRUE(j.contains(key)) << "summary.json lacks " << key;
  }
  EXPECT_EQ(j["steps"].get<long>(), 1000);
  EXPECT_EQ(j["n_particles"].get<long>(), 30);
  EXPECT_EQ(j["threads"].get<int>(), 1);
  EXPECT_FALSE(j["settled"].get<bool>());
  EXPECT_EQ(j["slab"].size(), 2u);
  // sim_time is a sum of 1000 steps: 1000 dt up to rounding
  EXPECT_NEAR(j["sim_time"].get<double>(), 1000 * j["time_step"].get<double>(),
              1e-12 * j["sim_time"].get<double>());
  EXPECT_EQ(j["config"]["run"]["max_steps"].get<long>(), 1000);
  EXPECT_EQ(j["config"]["domain"]["width"].get<double>(), 0.015);

  EXPECT_EQ(first_line(out / "particles.csv"), "id,x,y,z,qw,qx,qy,qz,vx,vy,vz,wx,wy,wz,a,b,fixed");
  EXPECT_EQ(first_line(out / "contacts.csv"), "i,j,xc,yc,zc,nx,ny,nz,overlap,fn,ft");
  EXPECT_EQ(first_line(out / "profile.csv"), "z_lo,z_hi,phi,n_centres,contact_number,chi");
  EXPECT_EQ(first_line(out / "series.csv"),
            "t,kinetic_energy,max_speed,contacts,settled_grains,max_overlap_ratio,pair_list_builds,"
            "asleep_grains,mean_height");
  // The compaction projection of summary.json, recomputed from series.csv by the rule of
  // docs/PHYSICS.md section 11, "Compaction": the last row t, the latest row t_old <= t / 2.
  {
    const auto rows = lines_of(out / "series.csv");
    std::vector<std::pair<double, double>> th;  // (t, mean_height)
    for (std::size_t r = 1; r < rows.size(); ++r) {
      const auto f = fields_of(rows[r]);
      th.emplace_back(std::stod(f.at(0)), std::stod(f.at(8)));
    }
    ASSERT_GE(th.size(), 3u);
    const auto [t, h] = th.back();
    std::pair<double, double> old{0.0, 0.0};
    for (const auto& row : th) {
      if (row.first > 0.0 && row.first <= 0.5 * t) old = row;
    }
    ASSERT_GT(old.first, 0.0);
    EXPECT_GT(h, 0.0);
    const double p = std::abs(old.second - h) / h * std::log(2.0) / std::log(t / old.first);
    EXPECT_NEAR(j["compaction_per_doubling"].get<double>(), p, 1e-12 * p + 1e-300);
    EXPECT_GT(p, 0.0);  // 1000 steps into the fall: the grains are moving
  }
  // Every grain, base layer included, one row each.
  const long n_total = j["n_grains_total"].get<long>();
  EXPECT_GT(n_total, 30);
  EXPECT_EQ(static_cast<long>(lines_of(out / "particles.csv").size()), n_total + 1);
  EXPECT_EQ(first_line(out / "packing.xyz"), std::to_string(n_total));
  EXPECT_TRUE(fs::is_regular_file(out / "checkpoint.bin"));
  EXPECT_TRUE(fs::is_regular_file(out / "config.toml"));

  // frames.pvd lists frames/*.vtu, each present, and nothing else is in frames/.
  const std::string pvd = slurp(out / "frames.pvd");
  const std::regex file_attr("file=\"([^\"]+)\"");
  std::size_t listed = 0;
  for (auto it = std::sregex_iterator(pvd.begin(), pvd.end(), file_attr);
       it != std::sregex_iterator(); ++it) {
    const std::string f = (*it)[1];
    EXPECT_EQ(f.rfind("frames/", 0), 0u) << f;
    EXPECT_TRUE(fs::is_regular_file(out / f)) << f;
    ++listed;
  }
  const double t_end = j["sim_time"].get<double>();
  // frames at t = 0, 2e-4, 4e-4, ... up to t_end, and the final state
  EXPECT_GE(listed, static_cast<std::size_t>(t_end / 2e-4));
  std::size_t on_disk = 0;
  for (const auto& e : fs::directory_iterator(out / "frames"))
    on_disk += e.path().extension() == ".vtu";
  EXPECT_EQ(on_disk, listed);
}

// series.csv's mean_height is the mean centre height of the mobile grains above the bed's bottom
// (summary.json's bed_bottom, the top of the fixed base layer): with a row at every step the last
// row is the final state of particles.csv.
TEST(CliRun, MeanHeightIsTheMobileGrainsMeanHeightAboveTheBaseLayer) {
  TempDir tmp;
  const fs::path cfg = tmp / "tiny.toml";
  write_text(cfg, tiny_config() + run_section(200) + "[output]\nseries_interval = 1e-12\n");
  const fs::path out = tmp / "run";
  run_ok(tmp, cfg, out);
  const auto j = read_json(out / "summary.json");
  const double bottom = j["bed_bottom"].get<double>();
  EXPECT_GT(bottom, 0.0) << "no base layer";
  const auto particles = lines_of(out / "particles.csv");
  double sum = 0.0;
  long mobile = 0;
  for (std::size_t r = 1; r < particles.size(); ++r) {
    const auto f = fields_of(particles[r]);
    if (f.back() == "1") continue;  // fixed
    sum += std::stod(f.at(3));
    ++mobile;
  }
  EXPECT_EQ(mobile, 30);
  const auto series = lines_of(out / "series.csv");
  EXPECT_EQ(series.size(), 202u);  // header, t = 0, one row per step
  EXPECT_NEAR(std::stod(fields_of(series.back()).at(8)), sum / mobile - bottom, 1e-13);
}

// A fresh run into the folder of an earlier, longer run with more frames keeps nothing of it: a
// failure of the second run must not leave the first one's results looking like its own.
TEST(CliRun, FreshRunReplacesAnEarlierRunInTheSameFolder) {
  TempDir tmp;
  const fs::path cfg = tmp / "tiny.toml";
  write_text(cfg, tiny_config() + run_section(1000) + "[output]\nframe_interval = 2e-4\n");
  const fs::path out = tmp / "run";
  run_ok(tmp, cfg, out);
  const std::size_t frames_before = lines_of(out / "frames.pvd").size();
  run_ok(tmp, cfg, out, {"run.max_steps=50"});  // 50 dt < 2e-4 s: no periodic frame
  std::size_t on_disk = 0;
  for (const auto& e : fs::directory_iterator(out / "frames"))
    on_disk += e.path().extension() == ".vtu";
  EXPECT_EQ(on_disk, 2u);  // t = 0 and the final state
  EXPECT_LT(lines_of(out / "frames.pvd").size(), frames_before);
  EXPECT_EQ(read_json(out / "summary.json")["steps"].get<long>(), 50);
  // and a failing rerun leaves no summary behind
  const Outcome r = sedpack(tmp, {"run", cfg.string(), "--out", out.string(), "-q", "--set",
                                  "run.time_step=1e-3", "--set", "run.max_steps=100000"});
  EXPECT_EQ(r.code, 3) << r.err;
  EXPECT_FALSE(fs::exists(out / "summary.json"));
  EXPECT_FALSE(fs::exists(out / "particles.csv"));
  // The checkpoint on disk is the failing run's own first one (written at its first series
  // row, before the overlap ran away), and the message says so; the earlier run's is gone.
  EXPECT_NE(r.err.find("the last good checkpoint (step "), std::string::npos) << r.err;
  EXPECT_TRUE(fs::exists(out / "checkpoint.bin"));
}

// A run ends with its headline figures on stdout, the values of summary.json (4 decimals).
TEST(CliRun, TheEndLinePrintsPhiZChiAndS2OfTheSummary) {
  TempDir tmp;
  const fs::path cfg = tmp / "tiny.toml";
  write_text(cfg, tiny_config() + run_section(300));
  const Outcome r = sedpack(tmp, {"run", cfg.string(), "--out", (tmp / "run").string()});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = read_json(tmp / "run" / "summary.json");
  ASSERT_TRUE(j["chi"].is_number());  // alpha = 0.6: chi and S2 are defined
  const std::string line =
      fmt::format("Phi = {:.4f}, Z = {:.3f}, chi = {:.4f}, S2 = {:.4f} (summary.json)",
                  j["packing_fraction"].get<double>(), j["contact_number"].get<double>(),
                  j["chi"].get<double>(), j["s2"].get<double>());
  EXPECT_NE(r.out.find(line), std::string::npos) << r.out;
}

// `sedpack convert`: a run's final state to a LAMMPS data file and back keeps every column but
// the angular velocity bit for bit (it travels as an angular momentum), and a run started from
// the LAMMPS file equals, bit for bit, one started from the CSV converted back from it.
TEST(CliRun, ConvertToLammpsAndBackAndRunFromTheLammpsFile) {
  TempDir tmp;
  const fs::path cfg = tmp / "tiny.toml";
  write_text(cfg, tiny_config() + run_section(300));
  run_ok(tmp, cfg, tmp / "run");
  const fs::path data = tmp / "state.data", back = tmp / "back.csv";
  Outcome r = sedpack(tmp, {"convert", (tmp / "run" / "particles.csv").string(), data.string()});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(slurp(data).find("Atoms # ellipsoid"), std::string::npos);
  r = sedpack(tmp, {"convert", data.string(), back.string(), "-q"});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto before = lines_of(tmp / "run" / "particles.csv"), after = lines_of(back);
  ASSERT_EQ(before.size(), after.size());
  ASSERT_EQ(before[0], after[0]);
  for (std::size_t k = 1; k < before.size(); ++k) {
    // id,x,y,z,qw,qx,qy,qz,vx,vy,vz | wx,wy,wz | a,b,fixed
    const auto cut = [](const std::string& line, int from, int to) {
      std::size_t p = 0;
      for (int c = 0; c < from; ++c) p = line.find(',', p) + 1;
      std::size_t q = p;
      for (int c = from; c < to; ++c) q = line.find(',', q) + 1;
      return line.substr(p, q - p);
    };
    EXPECT_EQ(cut(before[k], 0, 11), cut(after[k], 0, 11)) << k;
    EXPECT_EQ(cut(before[k], 14, 17), cut(after[k], 14, 17)) << k;
  }
  run_ok(tmp, cfg, tmp / "from_data", {"particles.initial=" + data.string(), "run.max_steps=200"});
  run_ok(tmp, cfg, tmp / "from_csv", {"particles.initial=" + back.string(), "run.max_steps=200"});
  EXPECT_EQ(slurp(tmp / "from_data" / "particles.csv"), slurp(tmp / "from_csv" / "particles.csv"));
  // A LAMMPS box of another width than domain.width is refused, naming both.
  r = sedpack(tmp, {"run", cfg.string(), "--out", (tmp / "wide").string(), "-q", "--set",
                    "particles.initial=" + data.string(), "--set", "domain.width=0.02"});
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("but domain.width = 0.02 m"), std::string::npos) << r.err;
}

// `--resume DIR --out OTHER` is refused (the run continues in DIR, so OTHER would be ignored):
// exit 2, nothing created or changed; `--out DIR` itself is accepted.
TEST(CliRun, ResumeIntoAnotherFolderIsRefused) {
  TempDir tmp;
  const fs::path cfg = tmp / "tiny.toml";
  write_text(cfg, tiny_config() + run_section(200));
  const fs::path out = tmp / "run";
  run_ok(tmp, cfg, out);
  const std::string summary = slurp(out / "summary.json");
  const Outcome r = sedpack(tmp, {"run", "--resume", out.string(), "--out",
                                  (tmp / "other").string(), "-q", "--set", "run.max_steps=400"});
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("--out " + (tmp / "other").string() + " is refused"), std::string::npos)
      << r.err;
  EXPECT_FALSE(fs::exists(tmp / "other"));
  EXPECT_EQ(slurp(out / "summary.json"), summary);
  const Outcome same = sedpack(tmp, {"run", "--resume", out.string(), "--out", out.string(), "-q",
                                     "--set", "run.max_steps=400"});
  EXPECT_EQ(same.code, 0) << same.err;
  EXPECT_EQ(read_json(out / "summary.json")["steps"].get<long>(), 400);
}

// `--resume` continues bit for bit (docs/RELIABILITY.md, "Checkpoints"). 2N steps in one go equal N
// steps, then a resume to 2N: the final state (written with round-trip precision) and the time
// series agree as text. In the compressed lattice every grain is in contact from the start, so the
// checkpoint must carry the tangential spring history, the pair list and the driver state for this
// to hold.
TEST(CliRun, ResumeEqualsAnUninterruptedRunBitwise) {
  TempDir tmp;
  const double width = lattice_csv(tmp / "lattice.csv", 5, 2, 11);
  const fs::path cfg = tmp / "lattice.toml";
  const long n = 1500;
  // a frame every 400 steps of 2 us (and one at the end): the split point is not a frame
  write_text(cfg, lattice_config(tmp / "lattice.csv", width, 2 * n) +
                      "frame_interval = " + std::string("8e-4") + "\n");
  run_ok(tmp, cfg, tmp / "whole");
  run_ok(tmp, cfg, tmp / "split", {"run.max_steps=" + std::to_string(n)});
  const Outcome r = sedpack(tmp, {"run", "--resume", (tmp / "split").string(), "--quiet", "--set",
                                  "run.max_steps=" + std::to_string(2 * n)});
  ASSERT_EQ(r.code, 0) << r.err;

  EXPECT_EQ(read_json(tmp / "split" / "summary.json")["steps"].get<long>(), 2 * n);
  EXPECT_GT(series_max(tmp / "whole" / "series.csv", "contacts"), 100)
      << "the grains never collided";
  // The compaction window travels in the checkpoint: the same projection, to the bit.
  EXPECT_EQ(read_json(tmp / "whole" / "summary.json")["compaction_per_doubling"].get<double>(),
            read_json(tmp / "split" / "summary.json")["compaction_per_doubling"].get<double>());
  EXPECT_EQ(slurp(tmp / "whole" / "particles.csv"), slurp(tmp / "split" / "particles.csv"));
  EXPECT_EQ(slurp(tmp / "whole" / "series.csv"), slurp(tmp / "split" / "series.csv"));
  EXPECT_EQ(slurp(tmp / "whole" / "contacts.csv"), slurp(tmp / "split" / "contacts.csv"));
  // The frame series too: same .pvd, same .vtu files (none left over from the interrupted run).
  EXPECT_EQ(slurp(tmp / "whole" / "frames.pvd"), slurp(tmp / "split" / "frames.pvd"));
  std::vector<std::string> whole_frames, split_frames;
  for (const auto& e : fs::directory_iterator(tmp / "whole" / "frames")) {
    whole_frames.push_back(e.path().filename().string());
    EXPECT_EQ(slurp(e.path()), slurp(tmp / "split" / "frames" / e.path().filename())) << e.path();
  }
  for (const auto& e : fs::directory_iterator(tmp / "split" / "frames")) {
    split_frames.push_back(e.path().filename().string());
  }
  std::sort(whole_frames.begin(), whole_frames.end());
  std::sort(split_frames.begin(), split_frames.end());
  EXPECT_EQ(whole_frames, split_frames);
  EXPECT_EQ(whole_frames.size(), 2 * n / 400 + 2);  // t = 0, every 400 steps, the final state
}

// 1 and 2 threads give bitwise identical results (docs/RELIABILITY.md, "Determinism"). 300 grains
// (the engine shares the work between threads from 256 grains on) in a compressed lattice on the
// floor: ~900 contacts from the first step on, 300 steps.
TEST(CliRun, OneAndTwoThreadsAgreeBitwise) {
  TempDir tmp;
  const double width = lattice_csv(tmp / "lattice.csv", 10, 3, 5);
  const fs::path cfg = tmp / "lattice.toml";
  write_text(cfg, lattice_config(tmp / "lattice.csv", width, 300));
  run_ok(tmp, cfg, tmp / "t1", {"run.threads=1"});
  run_ok(tmp, cfg, tmp / "t2", {"run.threads=2"});
  EXPECT_EQ(read_json(tmp / "t2" / "summary.json")["threads"].get<int>(), 2);
  EXPECT_GT(series_max(tmp / "t1" / "series.csv", "contacts"), 600) << "too few contacts to test";
  EXPECT_EQ(slurp(tmp / "t1" / "particles.csv"), slurp(tmp / "t2" / "particles.csv"));
  EXPECT_EQ(slurp(tmp / "t1" / "series.csv"), slurp(tmp / "t2" / "series.csv"));
  EXPECT_EQ(slurp(tmp / "t1" / "contacts.csv"), slurp(tmp / "t2" / "contacts.csv"));
}

// Triaxial grains through the command line (particles.initial with column c): the run steps them
// with the triaxial engine (docs/PHYSICS.md, "Triaxial ellipsoids"), writes column c and
// summary.json's per-axis order, resumes bit for bit, gives the same bits on 1 and 2 threads, and
// `analyze` of its particles.csv reproduces its summary.
TEST(CliRun, TriaxialRunResumesBitwiseIsThreadIndependentAndReanalyses) {
  TempDir tmp;
  // c = 1.5 a: 9 x 6 x 5 = 270 grains (the threads share the work from 256 on); the rows along y
  // meet their periodic images 4 d deep instead of d.
  const double width = lattice_csv(tmp / "tri.csv", 9, 5, 31, 6, 1.5);
  const fs::path cfg = tmp / "tri.toml";
  const long n = 600;
  write_text(cfg, lattice_config(tmp / "tri.csv", width, 2 * n));
  run_ok(tmp, cfg, tmp / "t1");
  run_ok(tmp, cfg, tmp / "t2", {"run.threads=2"});
  run_ok(tmp, cfg, tmp / "split", {"run.max_steps=" + std::to_string(n)});
  const Outcome r = sedpack(tmp, {"run", "--resume", (tmp / "split").string(), "--quiet", "--set",
                                  "run.max_steps=" + std::to_string(2 * n)});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_GT(series_max(tmp / "t1" / "series.csv", "contacts"), 500) << "too few contacts to test";
  EXPECT_EQ(lines_of(tmp / "t1" / "particles.csv").at(0),
            "id,x,y,z,qw,qx,qy,qz,vx,vy,vz,wx,wy,wz,a,b,c,fixed");
  for (const char* f : {"particles.csv", "series.csv", "contacts.csv"}) {
    EXPECT_EQ(slurp(tmp / "t1" / f), slurp(tmp / "t2" / f)) << f << ": 1 and 2 threads";
    EXPECT_EQ(slurp(tmp / "t1" / f), slurp(tmp / "split" / f)) << f << ": resumed";
  }
  const auto run = read_json(tmp / "t1" / "summary.json");
  ASSERT_TRUE(run.contains("body_axes"));
  EXPECT_EQ(run["body_axes"].size(), 3U);
  const Outcome a = sedpack(tmp, {"analyze", (tmp / "t1" / "particles.csv").string(), "--out",
                                  (tmp / "again").string(), "--quiet"});
  ASSERT_EQ(a.code, 0) << a.err;
  const auto again = read_json(tmp / "again" / "summary.json");
  for (const char* key : {"packing_fraction", "contact_number", "chi", "s2", "body_axes"}) {
    EXPECT_EQ(run[key], again[key]) << key;
  }
}

// `analyze` on a run's particles.csv reproduces the run's own summary exactly
// (same state read back bit for bit, same contact finder, same analysis).
TEST(CliRun, AnalyzeReproducesTheRunSummaryExactly) {
  TempDir tmp;
  const double width = lattice_csv(tmp / "lattice.csv", 5, 3, 23);
  const fs::path cfg = tmp / "lattice.toml";
  write_text(cfg, lattice_config(tmp / "lattice.csv", width, 3000) +
                      "[analysis]\nslab_thickness = 0.005\n");
  run_ok(tmp, cfg, tmp / "run");
  const Outcome r = sedpack(tmp, {"analyze", (tmp / "run" / "particles.csv").string(), "--out",
                                  (tmp / "again").string(), "--quiet"});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto run = read_json(tmp / "run" / "summary.json");
  const auto again = read_json(tmp / "again" / "summary.json");
  ASSERT_TRUE(run["contact_number"].is_number());
  EXPECT_GT(run["contact_number"].get<double>(), 0.5) << "a packing without contacts tests little";
  for (const char* key :
       {"packing_fraction", "contact_number", "contact_number_no_rattlers", "chi", "s2", "qzz",
        "bed_bottom", "bed_top", "slab", "n_in_slab", "n_particles"}) {
    EXPECT_EQ(run[key], again[key]) << key << ": run " << run[key] << ", analyze " << again[key];
  }
  EXPECT_EQ(slurp(tmp / "run" / "profile.csv"), slurp(tmp / "again" / "profile.csv"));
}

// A two-grain initial state: a fixed grain and a mobile one dropped onto it. The mobile grain
// hits it (contacts appear in the series), and the fixed grain's position and orientation come
// out exactly as given, with zero velocity and spin.
TEST(CliRun, FixedGrainOfAnInitialCsvStaysExactlyInPlace) {
  TempDir tmp;
  const fs::path csv = tmp / "two.csv";
  // b = 2 mm, a = 1.2 mm. The fixed grain lies on its side (q = (1,1,1,1)/2, exactly unit, a
  // 120 degree turn about (1,1,1) that takes the long body z axis to x), its top at z = 4.5 mm;
  // the mobile one stands upright 0.1 mm above it, falling at 0.1 m/s.
  write_text(csv,
             "id,x,y,z,qw,qx,qy,qz,vx,vy,vz,wx,wy,wz,a,b,fixed\n"
             "7,0.0061,0.0072,0.0033,0.5,0.5,0.5,0.5,0,0,0,0,0,0,0.0012,0.002,1\n"
             "8,0.0063,0.0072,0.0066,1,0,0,0,0,0,-0.1,0,0,0,0.0012,0.002,0\n");
  const fs::path cfg = tmp / "two.toml";
  write_text(cfg,
             "[domain]\nwidth = 0.015\nheight = 0.02\nbase = \"floor\"\n[particles]\ninitial = \"" +
                 csv.string() + "\"\n" + run_section(4000) + "[output]\nseries_interval = 2e-5\n");
  run_ok(tmp, cfg, tmp / "run");
  EXPECT_GT(series_max(tmp / "run" / "series.csv", "contacts"), 0) << "the grains never touched";

  const auto in = lines_of(csv), out = lines_of(tmp / "run" / "particles.csv");
  ASSERT_EQ(out.size(), 3u);
  const auto fields = [](const std::string& line) {
    std::vector<double> v;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) v.push_back(std::strtod(c.c_str(), nullptr));
    return v;
  };
  const auto before = fields(in[1]), after = fields(out[1]);
  ASSERT_EQ(after.size(), 17u);
  EXPECT_EQ(after[0], 7);
  for (int c = 1; c <= 7; ++c) EXPECT_EQ(after[c], before[c]) << "column " << c;  // x..qz
  for (int c = 8; c <= 13; ++c) EXPECT_EQ(after[c], 0.0) << "column " << c;       // v, w
  EXPECT_EQ(after[16], 1);
  // and the mobile grain did move
  EXPECT_NE(fields(out[2])[3], fields(in[2])[3]);
}

// A blown-up run (docs/PHYSICS.md section 12) stops with exit code 3 and names the grain and the
// step. A time step of 1 ms (twenty times the contact time) makes the first collision run away.
TEST(CliRun, UnstableRunFailsWithExitCode3NamingGrainAndStep) {
  TempDir tmp;
  const fs::path cfg = tmp / "tiny.toml";
  write_text(cfg, tiny_config() + run_section(100000));
  const fs::path out = tmp / "run";
  const Outcome r = sedpack(
      tmp, {"run", cfg.string(), "--out", out.string(), "--quiet", "--set", "run.time_step=1e-3"});
  EXPECT_EQ(r.code, 3) << r.err;
  EXPECT_TRUE(std::regex_search(r.err, std::regex("grains? id [0-9]+.* at step [0-9]+"))) << r.err;
  EXPECT_FALSE(fs::exists(out / "summary.json"));
}

}  // namespace
}  // namespace sedpack::regression
