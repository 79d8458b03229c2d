#include "sedpack/engine/run.hpp"

#include <fmt/format.h>
#include <omp.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string_view>
#include <type_traits>

#include "sedpack/analysis/packing.hpp"
#include "sedpack/analysis/structure.hpp"
#include "sedpack/config/config.hpp"
#include "sedpack/engine/checkpoint.hpp"
#include "sedpack/engine/compaction.hpp"
#include "sedpack/engine/factory.hpp"
#include "sedpack/engine/stages.hpp"
#include "sedpack/io/atomic_file.hpp"
#include "sedpack/io/build_info.hpp"
#include "sedpack/io/contacts_csv.hpp"
#include "sedpack/io/dir_lock.hpp"
#include "sedpack/io/input_error.hpp"
#include "sedpack/io/particles_csv.hpp"
#include "sedpack/io/series.hpp"
#include "sedpack/io/vtk.hpp"
#include "sedpack/io/xyz.hpp"
#include "sedpack/setup/initial_state.hpp"

namespace sedpack {

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

std::string signal_name(int sig) {
  switch (sig) {
    case SIGINT:
      return "SIGINT";
    case SIGTERM:
      return "SIGTERM";
    case SIGHUP:
      return "SIGHUP";
    default:
      return fmt::format("signal {}", sig);
  }
}

const char* reason_name(StopReason r) {
  switch (r) {
    case StopReason::Settled:
      return "settled";
    case StopReason::MaxTime:
      return "max_time";
    case StopReason::MaxSteps:
      return "max_steps";
    case StopReason::Interrupted:
      return "interrupted";
  }
  return "unknown";
}

/// What the driver loop keeps besides the engine (saved in checkpoints too).
struct DriverState {
  double settle_since = -1.0;  ///< sim time since which every grain meets the criterion, or -1
  double wall_before = 0.0;    ///< wall seconds of earlier sessions of this run
  double dt = 0.0;
  double contact_time = 0.0;
  StageTimes stages;            ///< time per stage of the run so far (engine/stages.hpp)
  CompactionWindow compaction;  ///< mean height of the last rows (engine/compaction.hpp)
  template <class Ar>
  void archive(Ar& ar) {
    ar(settle_since);
    ar(wall_before);
    ar(dt);
    ar(contact_time);
    ar(stages);
    compaction.archive(ar);
  }
};

template <class E>
void write_checkpoint(const fs::path& dir, const Config& cfg, DriverState ds, double wall_now,
                      E& e) {
  ds.wall_before = wall_now;
  write_file_atomically(dir / kCheckpointFile, [&](std::ostream& os) {
    ArchiveWriter ar(os);
    std::string magic = kCheckpointMagic;
    ar(magic);
    std::string toml = config_to_toml(cfg);
    ar(toml);
    ds.archive(ar);
    e.archive(ar);
    // The trailer (engine/checkpoint.hpp), written past the archive: not part of the CRC.
    const std::uint64_t size = ar.bytes();
    const std::uint32_t crc = ar.crc();
    os.write(reinterpret_cast<const char*>(&size), sizeof size);
    os.write(reinterpret_cast<const char*>(&crc), sizeof crc);
    os.write(kCheckpointEndTag, sizeof kCheckpointEndTag);
  });
}

// ------------------------------------------------------------------------------------------------
// Reading a checkpoint (engine/checkpoint.hpp has the format)
// ------------------------------------------------------------------------------------------------

[[noreturn]] void refuse_checkpoint(const std::string& name, const std::string& why) {
  throw InputError(fmt::format("cannot resume from '{}': {}", name, why));
}

/// Checks the framing of a checkpoint of `size` bytes in `is` (magic and version, end marker,
/// length, and the CRC unless `verify_crc` is false); returns the payload size. Leaves `is` at
/// the start.
std::uint64_t verify_checkpoint_frame(std::istream& is, std::uint64_t size, const std::string& name,
                                      bool verify_crc) {
  constexpr std::uint64_t kMagicLen = sizeof(kCheckpointMagic) - 1;
  if (size < 8 + kMagicLen + kCheckpointTrailerBytes) {
    refuse_checkpoint(name, fmt::format("the file is {} bytes long: truncated, or not a sedpack "
                                        "checkpoint",
                                        size));
  }
  is.seekg(0);
  std::uint64_t magic_len = 0;
  is.read(reinterpret_cast<char*>(&magic_len), sizeof magic_len);
  std::string head(std::min<std::uint64_t>(magic_len, 64), '\0');
  is.read(head.data(), static_cast<std::streamsize>(head.size()));
  if (!is) refuse_checkpoint(name, "cannot read the file");
  const std::string prefix = "SEDPACK-CHECKPOINT-";
  if (head.rfind(prefix, 0) != 0 || magic_len > 64) {
    refuse_checkpoint(name, "not a sedpack checkpoint (no SEDPACK-CHECKPOINT header)");
  }
  if (head != kCheckpointMagic) {
    refuse_checkpoint(name, fmt::format("checkpoint format '{}' is from another sedpack version "
                                        "(this one reads '{}'); rerun the case with this build",
                                        head, kCheckpointMagic));
  }
  std::uint64_t payload = 0;
  std::uint32_t crc = 0;
  char tag[4] = {};
  is.seekg(static_cast<std::streamoff>(size - kCheckpointTrailerBytes));
  is.read(reinterpret_cast<char*>(&payload), sizeof payload);
  is.read(reinterpret_cast<char*>(&crc), sizeof crc);
  is.read(tag, sizeof tag);
  if (!is) refuse_checkpoint(name, "cannot read the file's trailer");
  if (std::memcmp(tag, kCheckpointEndTag, sizeof tag) != 0) {
    refuse_checkpoint(name, "no end marker: the file is truncated or has bytes appended");
  }
  if (payload != size - kCheckpointTrailerBytes) {
    refuse_checkpoint(name,
                      fmt::format("the file is {} bytes long but its trailer records {} + {}: "
                                  "truncated or appended to",
                                  size, payload, kCheckpointTrailerBytes));
  }
  if (verify_crc) {
    is.seekg(0);
    std::vector<char> buf(1 << 20);
    std::uint32_t c = 0;
    for (std::uint64_t left = payload; left > 0;) {
      const auto chunk = std::min<std::uint64_t>(left, buf.size());
      is.read(buf.data(), static_cast<std::streamsize>(chunk));
      if (!is) refuse_checkpoint(name, "cannot read the file");
      c = crc32_update(c, buf.data(), chunk);
      left -= chunk;
    }
    if (c != crc) {
      refuse_checkpoint(name, fmt::format("checksum mismatch (CRC-32 {:08x}, recorded {:08x}): the "
                                          "file is corrupt",
                                          c, crc));
    }
  }
  is.clear();
  is.seekg(0);
  return payload;
}

/// What a checkpoint holds before the engine state.
struct CheckpointHead {
  Config cfg;        ///< the embedded config (no overrides applied)
  std::string toml;  ///< its text
  DriverState ds;
  Grains grains;  ///< read ahead to build the engine; the engine reads them again
};

/// Whether every array of `g` has one entry per grain and every grain a usable shape, mass and
/// inertia (a checkpoint that passed its CRC always has; this guards against crafted files).
bool grains_consistent(const Grains& g) {
  const std::size_t n = g.x.size();
  if (g.q.size() != n || g.v.size() != n || g.w.size() != n || g.angmom.size() != n ||
      g.force.size() != n || g.torque.size() != n || g.shape.size() != n || g.mass.size() != n ||
      g.inertia.size() != n || g.fixed.size() != n || g.id.size() != n) {
    return false;
  }
  for (std::size_t k = 0; k < n; ++k) {
    const Spheroid& s = g.shape[k];
    if (!(s.a > 0.0 && s.b > 0.0 && std::isfinite(s.a) && std::isfinite(s.b)) ||
        !(g.mass[k] > 0.0) || !std::isfinite(g.mass[k]) || !(g.inertia[k].minCoeff() > 0.0) ||
        !g.inertia[k].allFinite() || !g.x[k].allFinite() || !g.q[k].coeffs().allFinite() ||
        g.fixed[k] > 1) {
      return false;
    }
  }
  return true;
}

/// Parses the head of a verified checkpoint; `ar` is left at the engine state.
CheckpointHead read_checkpoint_head(std::istream& is, ArchiveReader& ar, const std::string& name,
                                    const fs::path& dir) {
  CheckpointHead h;
  std::string magic;
  try {
    ar(magic);
    ar(h.toml);
  } catch (const ArchiveError& ex) {
    refuse_checkpoint(name, ex.what());
  }
  try {
    h.cfg = parse_config(h.toml, name + " (embedded config)", dir);
  } catch (const ConfigError& ex) {
    refuse_checkpoint(name, fmt::format("its embedded config does not parse: {}", ex.what()));
  }
  try {
    h.ds.archive(ar);
    if (!(h.ds.dt > 0.0) || !std::isfinite(h.ds.dt)) {
      refuse_checkpoint(name, "its time step is not a positive number (corrupt)");
    }
    if (!h.ds.compaction.consistent()) {
      refuse_checkpoint(name, "its mean-height rows are not increasing finite times (corrupt)");
    }
    const std::streampos pos = is.tellg();
    const std::uint64_t at = ar.bytes();
    archive_grains(ar, h.grains);
    ar.reread_from(pos, at);  // the engine's archive() reads the grains again
  } catch (const ArchiveError& ex) {
    refuse_checkpoint(name, ex.what());
  }
  if (!grains_consistent(h.grains)) {
    refuse_checkpoint(name, "the grain arrays do not match (corrupt)");
  }
  return h;
}

/// Reads the engine state into `e`; throws InputError naming `name` for anything wrong,
/// including bytes left over after the state.
template <class E>
void read_checkpoint_engine(E& e, ArchiveReader& ar, const std::string& name) {
  try {
    e.archive(ar);
  } catch (const std::exception& ex) {  // ArchiveError, or a consistency check of the engine
    refuse_checkpoint(name, ex.what());
  }
  if (ar.bytes() != ar.limit()) {
    refuse_checkpoint(name, fmt::format("{} bytes after the engine state were not read (corrupt)",
                                        ar.limit() - ar.bytes()));
  }
}

/// The run loop, for any engine instantiation (QuiescentEngine, StokesEngine, EllipsoidEngine).
template <class E>
class Driver {
 public:
  Driver(Config cfg, E engine, DriverState ds, RunOptions opt, bool resumed)
      : cfg_(std::move(cfg)),
        e_(std::move(engine)),
        ds_(std::move(ds)),
        opt_(std::move(opt)),
        resumed_(resumed) {
    if (!opt_.log) {
      opt_.log = [](const std::string& s) { std::fprintf(stderr, "%s\n", s.c_str()); };
    }
    for (std::size_t k = 0; k < e_.grains().size(); ++k) n_mobile_ += e_.grains().fixed[k] ? 0 : 1;
    bed_bottom_ = base_layer_top(e_.grains(), e_.settings().floor_z);
  }

  RunResult run() {
    const fs::path& dir = opt_.out_dir;
    const double dt = ds_.dt;
    const auto per = [dt](double interval) {
      return std::max<std::int64_t>(1, std::llround(interval / dt));
    };
    const std::int64_t n_series = per(cfg_.output.series_interval);
    const std::int64_t n_frame =
        cfg_.output.frame_interval > 0 ? per(cfg_.output.frame_interval) : 0;
    const SettleCriterion crit{cfg_.run.settle_force_ratio, cfg_.run.settle_torque_ratio,
                               cfg_.run.settle_speed};
    SeriesWriter series(dir / "series.csv",
                        {"t", "kinetic_energy", "max_speed", "contacts", "settled_grains",
                         "max_overlap_ratio", "pair_list_builds", "asleep_grains", "mean_height"},
                        resumed_, e_.time());
    // On resume, frames after the checkpoint are dropped. So is the one at the checkpoint itself
    // unless it is a regular frame (step a multiple of the frame period): the end-of-session
    // frame of a run stopped at max_steps or max_time is not one, and keeping it would give the
    // resumed run one frame more than an uninterrupted run.
    const bool regular_frame_at_start = n_frame > 0 && e_.steps() % n_frame == 0;
    FrameWriter frames(dir, resumed_,
                       regular_frame_at_start ? e_.time() : std::nextafter(e_.time(), -HUGE_VAL));
    if (!resumed_) {
      e_.refresh_forces();
      emit_series(series, e_.diagnostics(crit));
      if (n_frame) frames.write(e_.grains(), e_.time());
    }
    const auto t0 = Clock::now();
    auto last_ckpt = t0, last_progress = t0;
    if (resumed_) {
      // The checkpoint this session started from is on disk until the next one replaces it.
      ckpt_step_ = e_.steps();
      ckpt_time_ = e_.time();
    }
    const std::int64_t steps0 = e_.steps();
    const double time0 = e_.time();
    auto row_wall = t0;  // the last series row: the stage table's intervals start there
    std::int64_t row_steps = steps0;
    double row_time = time0;
    StopReason reason = StopReason::MaxTime;
    for (;;) {
      if (opt_.stop && opt_.stop->load()) {
        reason = StopReason::Interrupted;
        break;
      }
      if (cfg_.run.max_steps > 0 && e_.steps() >= cfg_.run.max_steps) {
        reason = StopReason::MaxSteps;
        break;
      }
      if (e_.time() >= cfg_.run.max_time - 0.5 * dt) {
        reason = StopReason::MaxTime;
        break;
      }
      try {
        e_.step();
      } catch (const SimulationError& ex) {
        // The engine names the grain and the step; add what is left to continue from.
        throw SimulationError(fmt::format("{}; {}", ex.what(), checkpoint_note()));
      } catch (const FluidSolveError& ex) {
        throw SimulationError(fmt::format("{} at step {} (t = {:.6g} s); {}", ex.what(), e_.steps(),
                                          e_.time(), checkpoint_note()));
      }
      const std::int64_t s = e_.steps();
      if (s % n_series == 0) {
        e_.synchronize();  // grains on a long step to the current time (a no-op without)
        const StepDiagnostics d = e_.diagnostics(crit);
        emit_series(series, d);
        settled_now_ = d.settled;
        asleep_now_ = d.asleep;
        long_now_ = d.long_steps;
        const auto now = Clock::now();
        stage_now_ = ds_.stages.classify(d, n_mobile_);
        ds_.stages.add(stage_now_, e_.time() - row_time, seconds(now - row_wall), s - row_steps);
        row_wall = now;
        row_time = e_.time();
        row_steps = s;
        ds_.compaction.add(e_.time(), d.mean_z - bed_bottom_);
        if (d.settled == n_mobile_ && compaction_bounded()) {
          if (ds_.settle_since < 0.0) ds_.settle_since = e_.time();
          if (e_.time() - ds_.settle_since >= cfg_.run.settle_time - 0.5 * dt) {
            reason = StopReason::Settled;
            break;
          }
        } else {
          ds_.settle_since = -1.0;
        }
        // The first checkpoint at the first series row of the loop (the t = 0 row comes before
        // it), then one per checkpoint_interval: a job killed (or stopped by SIGKILL after its
        // scheduler's SIGTERM) early still has a state to resume from.
        if (ckpt_step_ < 0 || seconds(now - last_ckpt) >= cfg_.run.checkpoint_interval) {
          write_checkpoint(dir, cfg_, ds_, ds_.wall_before + seconds(now - t0), e_);
          last_ckpt = now;
          ckpt_step_ = e_.steps();
          ckpt_time_ = e_.time();
        }
        if (opt_.on_row) {
          opt_.on_row(RunProgress{e_.time(), s, d.settled, n_mobile_, d.kinetic_energy, d.max_speed,
                                  d.contacts, kStageNames[static_cast<int>(stage_now_)],
                                  seconds(now - t0)});
        }
        if (!opt_.quiet && seconds(now - last_progress) >= (tty_ ? 1.0 : 30.0)) {
          progress(seconds(now - t0), e_.steps() - steps0, e_.time() - time0);
          last_progress = now;
        }
      }
      if (n_frame && s % n_frame == 0) {
        e_.synchronize();
        frames.write(e_.grains(), e_.time());
      }
    }
    if (tty_ && !opt_.quiet && printed_progress_) std::fprintf(stderr, "\n");
    const double wall = ds_.wall_before + seconds(Clock::now() - t0);
    write_checkpoint(dir, cfg_, ds_, wall, e_);
    RunResult r;
    r.reason = reason;
    r.settled = reason == StopReason::Settled;
    r.sim_time = e_.time();
    r.steps = e_.steps();
    r.time_step = dt;
    r.wall_seconds = wall;
    r.n_grains = static_cast<std::int64_t>(e_.grains().size());
    if (reason == StopReason::Interrupted) {
      const int sig = opt_.stop_signal != nullptr ? opt_.stop_signal->load() : 0;
      opt_.log(fmt::format(
          "{} at t = {:.6g} s (step {}): checkpoint written; continue "
          "with `sedpack run --resume {}`",
          sig != 0 ? fmt::format("stopped by {}", signal_name(sig)) : std::string("interrupted"),
          e_.time(), e_.steps(), dir.string()));
      return r;
    }
    // The checkpoint above keeps a long step in progress (a resumed run continues it as this
    // run would have); the outputs need every grain at the current time.
    e_.synchronize();
    write_outputs(r, frames);  // also fills r.packing (the figures of summary.json)
    return r;
  }

 private:
  static double seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

  [[nodiscard]] std::string checkpoint_note() const {
    return ckpt_step_ >= 0
               ? fmt::format("the last good checkpoint (step {}, t = {:.6g} s) is kept in {}",
                             ckpt_step_, ckpt_time_, (opt_.out_dir / kCheckpointFile).string())
               : std::string("no checkpoint had been written yet");
  }

  void emit_series(SeriesWriter& series, const StepDiagnostics& d) {
    const double row[] = {e_.time(),
                          d.kinetic_energy,
                          d.max_speed,
                          static_cast<double>(d.contacts),
                          static_cast<double>(d.settled),
                          d.max_overlap_ratio,
                          static_cast<double>(e_.pairs().builds),
                          static_cast<double>(d.asleep),
                          d.mean_z - bed_bottom_};
    series.row(row);
  }

  /// Whether the bed's projected compaction is within `run.settle_compaction` (always, when
  /// that is 0: off).
  [[nodiscard]] bool compaction_bounded() const {
    if (!(cfg_.run.settle_compaction > 0.0)) return true;
    const auto p = ds_.compaction.per_doubling();
    return p && *p < cfg_.run.settle_compaction;
  }

  /// ", asleep N %" and ", on long steps N %" when those methods are on.
  [[nodiscard]] std::string share_text() const {
    const auto share = [this](std::int64_t k) {
      return 100.0 * static_cast<double>(k) /
             static_cast<double>(std::max<std::int64_t>(1, n_mobile_));
    };
    std::string t;
    if (cfg_.run.sleep) t += fmt::format(", asleep {:.0f} %", share(asleep_now_));
    if (cfg_.run.multirate) t += fmt::format(", on long steps {:.0f} %", share(long_now_));
    return t;
  }

  void progress(double wall, std::int64_t steps, double simulated) {
    const double rate =
        wall > 0 ? static_cast<double>(n_mobile_) * static_cast<double>(steps) / wall : 0.0;
    // An upper bound: the run ends at max_time or max_steps, whichever comes first (or earlier,
    // when it settles).
    double eta = simulated > 0 ? (cfg_.run.max_time - e_.time()) / simulated * wall : 0.0;
    if (cfg_.run.max_steps > 0 && steps > 0) {
      eta = std::min(eta, static_cast<double>(cfg_.run.max_steps - e_.steps()) /
                              static_cast<double>(steps) * wall);
    }
    const std::string line = fmt::format(
        "t = {:.4f} s of max {:.4g} s | {} | settled {}/{}{} | {:.3g} grain-steps/s | ETA <= "
        "{:.0f} s",
        e_.time(), cfg_.run.max_time, kStageNames[static_cast<int>(stage_now_)], settled_now_,
        n_mobile_, share_text(), rate, eta);
    if (tty_) {
      std::fprintf(stderr, "\r%s   ", line.c_str());
    } else {
      std::fprintf(stderr, "%s\n", line.c_str());
    }
    std::fflush(stderr);
    printed_progress_ = true;
  }

  void write_outputs(RunResult& r, FrameWriter& frames) {
    const fs::path& dir = opt_.out_dir;
    const Grains& g = e_.grains();
    const PeriodicXY box = e_.settings().box;
    // contacts.csv is the engine's own network (with the real fn and ft). The analysis uses the
    // geometric network of the saved state instead, found by the same call `sedpack analyze`
    // makes, so that analysing particles.csv later reproduces this summary exactly (the engine's
    // list comes from its own pair list and overlap evaluation, which need not agree with the
    // analysis's contact finder on borderline pairs).
    // The state first, then the analysis of it: should the analysis fail, the final state is
    // on disk (and in the checkpoint written just before).
    const ContactList contacts = e_.contact_network();
    write_particles_csv(g, dir / "particles.csv");
    write_contacts_csv(g, contacts, dir / "contacts.csv");
    write_extended_xyz(g, box, dir / "packing.xyz", e_.time());
    frames.write(g, e_.time());
    const ContactList geometric = find_contacts(g, box, cfg_.contact.normal_stiffness);
    const AnalysisResult a = analyze_packing(g, geometric, box, cfg_.analysis);
    r.packing = PackingFigures{a.packing_fraction, a.contact_number, a.chi, a.s2};
    write_profile_csv(a, dir / "profile.csv");
    const std::string empty_slab = empty_slab_warning(a);
    if (!empty_slab.empty()) opt_.log("WARNING: " + empty_slab);
    nlohmann::json j = analysis_to_json(a);
    j["structure"] =
        structure_to_json(analyze_structure(g, geometric, box, a, cfg_.analysis.rattler_contacts));
    if (!empty_slab.empty()) j["warnings"] = nlohmann::json::array({empty_slab});
    j["settled"] = r.settled;
    j["stop_reason"] = reason_name(r.reason);
    j["sim_time"] = r.sim_time;
    j["steps"] = r.steps;
    j["time_step"] = r.time_step;
    j["contact_time"] = ds_.contact_time;
    j["wall_seconds"] = r.wall_seconds;
    j["threads"] = omp_get_max_threads();
    j["build"] = build_info_json(build_info());
    j["n_grains_total"] = r.n_grains;
    j["pair_list_builds"] = e_.pairs().builds;
    {
      nlohmann::json st = nlohmann::json::object();
      for (int i = 0; i < static_cast<int>(Stage::Count); ++i) {
        st[std::string(kStageNames[i])] = {{"sim_time", ds_.stages.sim[i]},
                                           {"wall_seconds", ds_.stages.wall[i]},
                                           {"steps", ds_.stages.steps[i]}};
      }
      j["stages"] = st;
    }
    j["asleep_grains"] = e_.diagnostics(SettleCriterion{}).asleep;
    if (const auto p = ds_.compaction.per_doubling()) {
      j["compaction_per_doubling"] = *p;
    } else {
      j["compaction_per_doubling"] = nullptr;
    }
    if constexpr (requires { e_.fluid().updates(); }) {
      const auto& f = e_.fluid();
      j["fluid"] = {{"grid", {f.grid().nx, f.grid().ny, f.grid().nz}},
                    {"cell_size", f.grid().h},
                    {"updates", f.updates()},
                    {"wall_seconds_this_session", f.seconds()}};
    }
    j["config"] = config_to_json(cfg_);
    write_file_atomically(dir / "summary.json", [&](std::ostream& os) { os << j.dump(2) << "\n"; });
  }

  Config cfg_;
  E e_;
  DriverState ds_;
  double bed_bottom_ = 0.0;  ///< [m] top of the fixed base layer, or the floor: the bed's bottom
  RunOptions opt_;
  bool resumed_;
  bool tty_ = ::isatty(2) != 0;
  bool printed_progress_ = false;
  std::int64_t n_mobile_ = 0;
  std::int64_t settled_now_ = 0;
  std::int64_t asleep_now_ = 0;
  std::int64_t long_now_ = 0;
  Stage stage_now_ = Stage::Fall;
  std::int64_t ckpt_step_ = -1;  ///< step of the checkpoint now on disk for this run, -1: none
  double ckpt_time_ = 0.0;
};

/// A fresh run into a folder that holds an earlier run: its results go first. Otherwise a run
/// that fails or is interrupted would leave the old summary.json and particles.csv looking like
/// its own, `--resume` could pick up the old checkpoint, and frames.pvd would share frames/ with
/// the old run's surplus frames.
void remove_previous_outputs(const fs::path& dir) {
  std::error_code ec;
  for (const char* name : {"summary.json", "particles.csv", "contacts.csv", "profile.csv",
                           "series.csv", "packing.xyz", "frames.pvd", kCheckpointFile}) {
    fs::remove(dir / name, ec);
    fs::remove(dir / (std::string(name) + ".superseded"), ec);
  }
  if (fs::is_directory(dir / "frames", ec)) {
    for (const auto& e : fs::directory_iterator(dir / "frames", ec)) {
      const std::string name = e.path().filename().string();
      if (name.rfind("frame_", 0) == 0 && e.path().extension() == ".vtu") fs::remove(e.path(), ec);
    }
  }
}

/// Checks of a config against this machine, before anything is allocated: the memory the
/// grains need (an estimate of 4 KB per grain, engine and setup together, measured ~1.5 KB for
/// the engine alone; docs/PERFORMANCE.md) against the physical memory, refused above 90 %; more
/// threads than cores is a warning (the results are the same, only slower).
void check_against_machine(const Config& cfg, const std::function<void(const std::string&)>& log) {
  const int cores = omp_get_num_procs();
  if (cfg.run.threads > cores) {
    log(
        fmt::format("warning: run.threads = {} is more than the {} cores of this machine: the "
                    "results are the same, but the run is slower",
                    cfg.run.threads, cores));
  }
  if (cfg.particles.initial != "random") return;  // a CSV's size bounds its grains
  const Spheroid shape =
      Spheroid::from_equivalent_radius(cfg.particles.equivalent_radius, cfg.particles.aspect_ratio);
  const double base = cfg.domain.base == BaseKind::RandomLayer
                          ? cfg.domain.width * cfg.domain.width / (kPi * shape.a * shape.a)
                          : 0.0;
  const double need = 4096.0 * (static_cast<double>(cfg.particles.count) + base);
  const double have = static_cast<double>(::sysconf(_SC_PHYS_PAGES)) *
                      static_cast<double>(::sysconf(_SC_PAGE_SIZE));
  if (have > 0 && need > 0.9 * have) {
    throw InputError(fmt::format(
        "particles.count = {} grains (and up to {:.3g} in the base layer) need about {:.3g} GB of "
        "memory (4 KB per grain); this machine has {:.3g} GB",
        cfg.particles.count, base, need / 1e9, have / 1e9));
  }
}

/// output.frame_interval against the time step. Frames come at most once per step. An interval
/// shorter than a step that would write more than 1e5 frames (a unit slip: a frame file every
/// step, filling the disk) is refused; a longer one that could write more than 1e5 frames before
/// run.max_time is a warning (the run may settle long before).
void check_frame_count(const Config& cfg, double dt,
                       const std::function<void(const std::string&)>& log) {
  if (!(cfg.output.frame_interval > 0.0)) return;
  const double every = std::max(cfg.output.frame_interval, dt);
  double frames = cfg.run.max_time / every;
  if (cfg.run.max_steps > 0) {
    frames = std::min(frames, static_cast<double>(cfg.run.max_steps) * dt / every);
  }
  if (frames <= 1e5) return;
  if (cfg.output.frame_interval < dt) {
    throw ConfigError(fmt::format(
        "output.frame_interval = {} s is shorter than the time step {:.3g} s: a frame file every "
        "step, up to {:.3g} of them; is it in seconds?",
        cfg.output.frame_interval, dt, frames));
  }
  log(
      fmt::format("warning: output.frame_interval = {} s may write up to {:.3g} frame files "
                  "before run.max_time = {} s",
                  cfg.output.frame_interval, frames, cfg.run.max_time));
}

void set_threads(const Config& cfg) {
  omp_set_num_threads(cfg.run.threads > 0 ? cfg.run.threads : omp_get_num_procs());
}

}  // namespace

RunResult run_simulation(const Config& cfg, const RunOptions& options) {
  auto log = options.log ? options.log
                         : [](const std::string& s) { std::fprintf(stderr, "%s\n", s.c_str()); };
  check_against_machine(cfg, log);
  set_threads(cfg);
  // The initial state first: a malformed particles.initial CSV or a column too small for the
  // grains is an input error, and a rejected run must leave no output folder behind.
  Grains g = make_initial_state(cfg);
  if (g.has_triaxial()) require_triaxial_support(cfg);
  {
    const TimeStepInfo ts = auto_time_step(g, cfg.contact, cfg.run.steps_per_collision);
    check_frame_count(cfg, cfg.run.time_step > 0 ? cfg.run.time_step : ts.dt, log);
  }
  fs::create_directories(options.out_dir);
  const DirLock lock = DirLock::acquire(options.out_dir, "run");
  remove_previous_outputs(options.out_dir);
  DriverState ds;
  const TimeStepInfo ts = auto_time_step(g, cfg.contact, cfg.run.steps_per_collision);
  ds.contact_time = ts.contact_time;
  ds.dt = cfg.run.time_step > 0 ? cfg.run.time_step : ts.dt;
  if (!(ds.dt > 0)) {
    // No mobile grains: nothing collides; any step will do.
    ds.dt = 1e-5;
  }
  if (cfg.run.time_step > 0 && ts.contact_time > 0 && cfg.run.time_step > ts.contact_time / 10) {
    log(
        fmt::format("warning: run.time_step = {:.3g} s is more than t_c/10 = {:.3g} s "
                    "(contact time {:.3g} s): contacts will be poorly resolved",
                    cfg.run.time_step, ts.contact_time / 10, ts.contact_time));
  }
  write_file_atomically(options.out_dir / "config.toml",
                        [&](std::ostream& os) { os << config_to_toml(cfg); });
  if (!options.quiet) {
    log(fmt::format(
        "sedpack run: {} grains ({} fixed), dt = {:.3g} s (t_c = {:.3g} s), {} threads, "
        "output in {}",
        g.size(), std::count(g.fixed.begin(), g.fixed.end(), 1), ds.dt, ds.contact_time,
        omp_get_max_threads(), options.out_dir.string()));
  }
  if (g.has_triaxial()) {
    Driver<EllipsoidEngine> d(cfg, make_ellipsoid_engine(cfg, std::move(g), ds.dt), ds, options,
                              false);
    return d.run();
  }
  if (cfg.fluid.model == FluidModel::Stokes) {
    Driver<StokesEngine> d(cfg, make_stokes_engine(cfg, std::move(g), ds.dt), ds, options, false);
    return d.run();
  }
  Driver<QuiescentEngine> d(cfg, make_quiescent_engine(cfg, std::move(g), ds.dt), ds, options,
                            false);
  return d.run();
}

namespace {

/// The keys `sedpack run --resume --set` may change: none of them changes the trajectory.
constexpr std::array<std::string_view, 11> kResumeKeys = {"run.max_time",
                                                          "run.max_steps",
                                                          "run.threads",
                                                          "run.checkpoint_interval",
                                                          "run.settle_force_ratio",
                                                          "run.settle_torque_ratio",
                                                          "run.settle_speed",
                                                          "run.settle_time",
                                                          "run.settle_compaction",
                                                          "output.",
                                                          "analysis."};

bool resume_may_change(std::string_view key) {
  return std::any_of(kResumeKeys.begin(), kResumeKeys.end(), [&](std::string_view a) {
    return key == a || (a.back() == '.' && key.rfind(a, 0) == 0);
  });
}

/// The first key (section.leaf) whose value differs between two config_to_json objects,
/// skipping the keys a resume may change; empty when they agree.
std::string first_physics_difference(const nlohmann::json& a, const nlohmann::json& b,
                                     std::string& va, std::string& vb) {
  for (const auto& [section, keys] : a.items()) {
    for (const auto& [leaf, value] : keys.items()) {
      std::string key = section;
      key += '.';
      key += leaf;
      if (resume_may_change(key)) continue;
      const nlohmann::json other =
          b.contains(section) && b[section].contains(leaf) ? b[section][leaf] : nlohmann::json();
      if (value != other) {
        va = value.dump();
        vb = other.dump();
        return key;
      }
    }
  }
  return {};
}

/// A folder's config.toml must describe the run its checkpoint holds: a checkpoint copied from
/// another run, or a config.toml edited by hand, is refused before anything is written.
void check_folder_config(const fs::path& dir, const Config& embedded, const std::string& name) {
  const fs::path toml = dir / "config.toml";
  std::error_code ec;
  if (!fs::exists(toml, ec)) return;
  Config folder;
  try {
    folder = load_config(toml);
  } catch (const ConfigError& ex) {
    throw InputError(
        fmt::format("cannot resume from '{}': the folder's config.toml does not parse "
                    "({}); it must describe the checkpoint's run",
                    name, ex.what()));
  }
  std::string vf, vc;
  const std::string key =
      first_physics_difference(config_to_json(folder), config_to_json(embedded), vf, vc);
  if (!key.empty()) {
    throw InputError(fmt::format(
        "cannot resume from '{}': {} disagrees with the checkpoint ({} = {} there, {} in the "
        "checkpoint): the checkpoint belongs to another run; restore the folder's config.toml "
        "or start the run anew",
        name, toml.string(), key, vf, vc));
  }
}

/// Before a resumed run continues, the final outputs already in the folder (a finished run being
/// extended) are renamed NAME.superseded: until the resumed run writes its own, nothing in the
/// folder looks final (`sedpack sweep` takes a folder with summary.json for a finished case).
void supersede_outputs(const fs::path& dir) {
  for (const char* name :
       {"summary.json", "particles.csv", "contacts.csv", "profile.csv", "packing.xyz"}) {
    std::error_code ec;
    if (fs::exists(dir / name, ec))
      fs::rename(dir / name, dir / (std::string(name) + ".superseded"));
  }
}

template <class E>
E make_engine_for(const Config& cfg, Grains g, double dt) {
  if constexpr (std::is_same_v<E, StokesEngine>) {
    return make_stokes_engine(cfg, std::move(g), dt);
  } else if constexpr (std::is_same_v<E, EllipsoidEngine>) {
    return make_ellipsoid_engine(cfg, std::move(g), dt);
  } else {
    return make_quiescent_engine(cfg, std::move(g), dt);
  }
}

}  // namespace

RunResult resume_simulation(const fs::path& dir, const std::vector<std::string>& overrides,
                            RunOptions options) {
  const fs::path file = dir / kCheckpointFile;
  const std::string name = file.string();
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) {
    throw InputError(fmt::format("cannot resume: no checkpoint '{}'", name));
  }
  // The lock first: a run still writing into the folder would otherwise look like a corrupt
  // checkpoint (its next checkpoint renamed over this one while it is read).
  const DirLock lock = DirLock::acquire(dir, "run");
  std::ifstream is(file, std::ios::binary);
  if (!is) {
    throw std::runtime_error(fmt::format("cannot open '{}': {}", name, std::strerror(errno)));
  }
  is.seekg(0, std::ios::end);
  const auto size = static_cast<std::uint64_t>(is.tellg());
  const std::uint64_t payload = verify_checkpoint_frame(is, size, name, true);
  ArchiveReader ar(is, payload);
  CheckpointHead head = read_checkpoint_head(is, ar, name, dir);
  check_folder_config(dir, head.cfg, name);
  Config cfg = head.cfg;
  for (const auto& o : overrides) {
    const std::string key = o.substr(0, o.find('='));
    if (!resume_may_change(key)) {
      throw ConfigError(fmt::format(
          "--set {}: cannot be changed on resume (it would change the physics of the run); "
          "allowed: run.max_time, run.max_steps, run.threads, run.checkpoint_interval, "
          "run.settle_*, output.*, analysis.*",
          key));
    }
    apply_override(cfg, o);
  }
  set_threads(cfg);
  options.out_dir = dir;
  const auto go = [&](auto e) {
    read_checkpoint_engine(e, ar, name);
    // config.toml first: once the old outputs are set aside, the folder describes this run.
    write_file_atomically(dir / "config.toml",
                          [&](std::ostream& os) { os << config_to_toml(cfg); });
    supersede_outputs(dir);
    if (!options.quiet) {
      (options.log ? options.log
                   : [](const std::string& s) { std::fprintf(stderr, "%s\n", s.c_str()); })(
          fmt::format("sedpack run --resume: continuing {} from t = {:.6g} s (step {})",
                      dir.string(), e.time(), e.steps()));
    }
    Driver<decltype(e)> d(cfg, std::move(e), head.ds, options, true);
    return d.run();
  };
  if (head.grains.has_triaxial()) {
    return go(make_ellipsoid_engine(cfg, std::move(head.grains), head.ds.dt));
  }
  if (cfg.fluid.model == FluidModel::Stokes) {
    return go(make_stokes_engine(cfg, std::move(head.grains), head.ds.dt));
  }
  return go(make_quiescent_engine(cfg, std::move(head.grains), head.ds.dt));
}

void check_checkpoint(std::string_view bytes, const std::string& name, bool verify_checksum) {
  std::istringstream is{std::string(bytes)};
  const std::uint64_t payload = verify_checkpoint_frame(is, bytes.size(), name, verify_checksum);
  ArchiveReader ar(is, payload);
  CheckpointHead head = read_checkpoint_head(is, ar, name, fs::current_path());
  const auto load = [&](auto tag) {
    using E = std::remove_pointer_t<decltype(tag)>;
    E e = [&] {
      try {
        return make_engine_for<E>(head.cfg, std::move(head.grains), head.ds.dt);
      } catch (const ConfigError& ex) {
        refuse_checkpoint(name, ex.what());
      }
    }();
    read_checkpoint_engine(e, ar, name);
  };
  if (head.grains.has_triaxial()) {
    load(static_cast<EllipsoidEngine*>(nullptr));
  } else if (head.cfg.fluid.model == FluidModel::Stokes) {
    load(static_cast<StokesEngine*>(nullptr));
  } else {
    load(static_cast<QuiescentEngine*>(nullptr));
  }
}

}  // namespace sedpack
