// `sedpack sweep` (see sweep.hpp and docs/SWEEP.md): run_sweep takes the output folder's lock
// (DirLock), checks the case folders already on disk (finished, interrupted, or holding another
// config's results), starts one `sedpack run` child per case, at most `jobs` at once (each with
// SEDPACK_PARENT_PID in its environment, so it dies with the sweep), passes a stop signal on to
// them, and finally collects every case's summary.json into the tables and figures.
#include <fmt/format.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <thread>

#include "sedpack/config/config.hpp"
#include "sedpack/io/atomic_file.hpp"
#include "sedpack/io/dir_lock.hpp"
#include "sedpack/io/process.hpp"
#include "sedpack/io/scripts.hpp"
#include "sedpack/sweep/internal.hpp"
#include "sedpack/sweep/sweep.hpp"

namespace sedpack {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using namespace sweep_detail;

constexpr std::uint64_t signal_bit(int sig) {
  return std::uint64_t{1} << (sig - 1);
}

/// A child's exit code that means it stopped on SIGINT, SIGTERM or SIGHUP (its checkpoint
/// written, or killed by that signal before it could catch it): a resumable interruption.
bool is_stop_code(int code) {
  return code == 128 + SIGINT || code == 128 + SIGTERM || code == 128 + SIGHUP;
}

}  // namespace

int run_sweep(const SweepOptions& opt) {
  if (opt.shard_count < 1 || opt.shard_index < 0 || opt.shard_index >= opt.shard_count) {
    throw ConfigError(fmt::format("--shard {}/{}: expected i/n with 0 <= i < n", opt.shard_index,
                                  opt.shard_count));
  }
  if (opt.collect && opt.shard_count > 1) {
    throw ConfigError("--collect merges the results of every shard: give it without --shard");
  }
  if (opt.jobs < 0) throw ConfigError(fmt::format("--jobs {}: must be >= 0", opt.jobs));
  for (const auto& d : opt.summaries) {
    if (!fs::is_directory(d)) {
      throw ConfigError(fmt::format("--summaries {}: no such folder", d.string()));
    }
  }
  const SweepPlan plan = load_sweep(opt.sweep_file, opt.out);
  const fs::path binary = opt.sedpack_binary.empty() ? self_executable() : opt.sedpack_binary;
  const bool sharded = opt.shard_count > 1;

  // The output folder's lock, held until the sweep returns. An unsharded sweep holds it
  // exclusively: it runs every case and writes the tables. A shard holds it shared (shards of
  // one sweep run side by side by design) plus its own shard's lock exclusively (the same shard
  // twice is refused); --collect holds it shared, so it may read the shards' partial results
  // but never writes the tables while an unsharded sweep runs. The case folders are inspected
  // under the lock, so never while another sweep is writing them.
  fs::create_directories(plan.out);
  const DirLock out_lock = DirLock::acquire(
      plan.out, "sweep", sharded || opt.collect ? LockMode::Shared : LockMode::Exclusive);
  DirLock shard_lock;
  if (sharded) {
    shard_lock = DirLock::acquire(
        plan.out, fmt::format("sweep --shard {}/{}", opt.shard_index, opt.shard_count),
        LockMode::Exclusive,
        fmt::format(".sedpack.shard-{}-of-{}.lock", opt.shard_index, opt.shard_count));
  }

  // Every case folder already on disk is checked before anything runs (stale results refused).
  std::vector<const SweepCase*> mine;
  std::vector<CaseState> state;
  for (const auto& c : plan.cases) {
    if (!opt.collect &&
        static_cast<int>(c.index % static_cast<std::size_t>(opt.shard_count)) != opt.shard_index) {
      continue;
    }
    mine.push_back(&c);
    state.push_back(inspect_case(plan.out / c.dir_name, c.config));
  }
  if (opt.collect) {
    return collect(plan, binary, opt.quiet, opt.summaries) == 0 ? kSweepOk : kSweepIncomplete;
  }

  // A case not yet begun in OUT that a --summaries folder holds finished is not run again.
  std::vector<std::size_t> todo;  // positions in `mine`
  std::size_t kept = 0;
  for (std::size_t k = 0; k < mine.size(); ++k) {
    if (state[k] == CaseState::Fresh && kept_summary(opt.summaries, *mine[k])) {
      ++kept;
      continue;
    }
    if (state[k] != CaseState::Done) todo.push_back(k);
  }
  const int cores = available_cores();
  const int jobs = std::max(1, std::min(opt.jobs > 0 ? opt.jobs : cores,
                                        static_cast<int>(std::max<std::size_t>(1, todo.size()))));
  // Each case gets its share of the cores, unless the sweep file chose run.threads itself
  // (results do not depend on the thread count: the engine is deterministic across threads).
  const int threads = std::max(1, cores / jobs);
  write_cases_csv(plan);
  const std::size_t n_total = plan.cases.size();
  if (!opt.quiet) {
    say(fmt::format(
        "sweep {}: {} cases{}, {} already finished{}, {} to run, {} at once x {}, "
        "output in {}",
        plan.sweep_file.string(), n_total,
        sharded ? fmt::format(" (shard {}/{}: {})", opt.shard_index, opt.shard_count, mine.size())
                : "",
        mine.size() - todo.size(), kept ? fmt::format(" ({} in --summaries)", kept) : "",
        todo.size(), jobs,
        plan.sets_threads ? std::string("run.threads from the sweep file")
                          : fmt::format("{} thread{}", threads, threads > 1 ? "s" : ""),
        plan.out.string()));
  }

  struct Running {
    pid_t pid;
    std::size_t pos;
    Clock::time_point start;
    bool signalled = false;    ///< the stop signal has been passed on to it (or had reached it)
    std::uint64_t caught = 0;  ///< every signal it has been seen with a handler for
  };
  std::vector<Running> running;
  std::size_t next = 0, finished = 0, failed = 0;
  bool interrupted = false;
  // The signal that stops this sweep: the one that set opt.stop, or the one a case stopped on
  // when a case was signalled on its own (0 until either happens).
  int stop_sig = 0;
  const auto stop_requested = [&] { return opt.stop != nullptr && opt.stop->load(); };
  const auto requested_signal = [&] {
    const int sig = opt.stop_signal != nullptr ? opt.stop_signal->load() : 0;
    return sig > 0 ? sig : SIGINT;
  };
  const ChildEnvironment child_env(kParentPidVariable, std::to_string(::getpid()));
  std::vector<std::string> failures;
  const auto t0 = Clock::now();
  double case_seconds = 0;  // wall time of the cases finished in this invocation

  const auto start_case = [&](std::size_t pos) {
    const SweepCase& c = *mine[pos];
    const fs::path dir = plan.out / c.dir_name;
    fs::create_directories(dir);
    std::vector<std::string> args = {binary.string(), "run"};
    const std::string threads_set = fmt::format("run.threads={}", threads);
    if (state[pos] == CaseState::Interrupted) {
      args.insert(args.end(), {"--resume", dir.string(), "--quiet"});
      if (!plan.sets_threads) args.insert(args.end(), {"--set", threads_set});
    } else {
      Config cfg = c.config;
      if (!plan.sets_threads) apply_override(cfg, threads_set);
      write_file_atomically(dir / "config.toml",
                            [&](std::ostream& os) { os << config_to_toml(cfg); });
      args.insert(args.end(), {(dir / "config.toml").string(), "--out", dir.string(), "--quiet"});
    }
    const fs::path log = dir / "run.log";
    {
      std::ofstream os(log, std::ios::app);
      std::string cmd;
      for (const auto& a : args) cmd += (cmd.empty() ? "" : " ") + a;
      os << "# sedpack sweep: " << cmd << "\n";
    }
    running.push_back({spawn_child(args, {log}, child_env.envp()), pos, Clock::now()});
    if (!opt.quiet) {
      say(fmt::format("[{}/{}] {} {}", c.index + 1, n_total,
                      state[pos] == CaseState::Interrupted ? "resume" : "start ",
                      case_label(plan, c)));
    }
  };

  const auto finish_case = [&](const Running& r, int code) {
    const SweepCase& c = *mine[r.pos];
    const fs::path dir = plan.out / c.dir_name;
    const double wall = std::chrono::duration<double>(Clock::now() - r.start).count();
    const auto s = code == 0 ? read_summary(dir) : std::nullopt;
    if (is_stop_code(code) || (stop_requested() && code != 0)) {
      interrupted = true;
      if (stop_sig == 0 && is_stop_code(code)) stop_sig = code - 128;
      say(fmt::format("[{}/{}] interrupted after {}; the next sweep resumes it", c.index + 1,
                      n_total, duration_text(wall)));
      return;
    }
    ++finished;
    case_seconds += wall;
    if (!s) {
      ++failed;
      const std::string why = code == 0
                                  ? std::string("exited 0 but wrote no summary.json")
                                  : (code > 128 ? fmt::format("killed by signal {}", code - 128)
                                                : fmt::format("exit code {}", code));
      const std::string msg =
          fmt::format("[{}/{}] FAILED ({}) after {}: {}; last lines of {}:\n{}", c.index + 1,
                      n_total, why, duration_text(wall), case_label(plan, c),
                      (dir / "run.log").string(), tail_lines(dir / "run.log", 12));
      failures.push_back(fmt::format("{} ({})", c.dir_name, why));
      say(msg);
    } else if (!opt.quiet) {
      const auto show = [&](const char* key, const char* f) {
        const auto v = figure_of(*s, key);
        return v ? fmt::format(fmt::runtime(f), *v) : std::string("null");
      };
      say(fmt::format("[{}/{}] done in {}: Phi = {}, Z = {}, chi = {}{}", c.index + 1, n_total,
                      duration_text(wall), show("packing_fraction", "{:.4f}"),
                      show("contact_number", "{:.3f}"), show("chi", "{:.3f}"),
                      s->value("settled", false) ? " (settled)" : " (NOT settled)"));
    }
    if (!opt.quiet) {
      const std::size_t left = todo.size() - finished;
      const double elapsed = std::chrono::duration<double>(Clock::now() - t0).count();
      const double eta =
          case_seconds / static_cast<double>(finished) * static_cast<double>(left) / jobs;
      say(fmt::format("sweep: {} of {} finished ({} failed), {} running, {} elapsed{}", finished,
                      todo.size(), failed, running.size() - 1, duration_text(elapsed),
                      left ? fmt::format(", about {} left", duration_text(eta)) : ""));
    }
  };

  while (next < todo.size() || !running.empty()) {
    if (stop_requested() && stop_sig == 0) stop_sig = requested_signal();
    const bool stopping = interrupted || stop_requested();
    if (stop_requested()) {
      // The stop signal goes to every running case once. A signal sent to the whole process
      // group (a terminal's Ctrl-C or hang-up, `kill -- -PGID`, a batch system signalling every
      // process of the job) has reached the cases already, and a case that restores the default
      // action on its first stop signal would be ended by a second delivery before its
      // checkpoint is written. So a case that was seen catching the signal and no longer does
      // has had it and is left to finish; any other case gets it: one that still catches it
      // (a second delivery to a handler that keeps catching is the same stop), and one never
      // seen catching it (just started, or not a sedpack that handles it), whose default action
      // then ends it.
      for (auto& r : running) {
        if (r.signalled) continue;
        const auto now = caught_signals(r.pid);
        const bool catching = !now || (*now & signal_bit(stop_sig)) != 0;
        const bool had_handler = (r.caught & signal_bit(stop_sig)) != 0;
        if (catching || !had_handler) ::kill(r.pid, stop_sig);
        r.signalled = true;
      }
    } else {
      for (auto& r : running) {
        if (const auto now = caught_signals(r.pid)) r.caught |= *now;
      }
    }
    while (!stopping && running.size() < static_cast<std::size_t>(jobs) && next < todo.size()) {
      start_case(todo[next++]);
    }
    bool reaped = false;
    for (std::size_t k = 0; k < running.size();) {
      if (const auto code = child_exit_if_done(running[k].pid)) {
        const Running r = running[k];
        finish_case(r, *code);
        running.erase(running.begin() + static_cast<std::ptrdiff_t>(k));
        reaped = true;
      } else {
        ++k;
      }
    }
    if (stopping && running.empty()) break;
    if (!reaped) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }

  if (interrupted || stop_requested()) {
    if (stop_sig == 0) stop_sig = requested_signal();  // the stop came after the last pass
    say(fmt::format(
        "sweep interrupted (signal {}): {} of {} cases finished by this invocation; run "
        "the same command again to continue",
        stop_sig, finished, todo.size()));
    return sweep_interrupted_code(stop_sig);
  }
  if (!sharded) {
    collect(plan, binary, opt.quiet, opt.summaries);
  } else if (!opt.quiet) {
    say(
        fmt::format("sweep: shard {}/{} finished; when every shard is done, `sedpack sweep {} "
                    "{}--collect` writes the tables and figures",
                    opt.shard_index, opt.shard_count, plan.sweep_file.string(),
                    opt.out ? fmt::format("--out {} ", opt.out->string()) : std::string()));
  }
  if (failed) {
    say(fmt::format("sweep: {} case{} failed:", failed, failed > 1 ? "s" : ""));
    for (const auto& f : failures) say("  " + f);
    return kSweepCaseFailed;
  }
  return kSweepOk;
}

}  // namespace sedpack
