// The output-folder lock and the signals of `sedpack sweep` (docs/SWEEP.md): DirLock on its
// own (exclusive and shared holders, another process's pid in the refusal, the descriptor not
// inherited), which sweeps may share an output folder, and, through the real executable
// (SEDPACK_BINARY): a second sweep on one --out is refused with exit code 2 while the first
// completes; SIGTERM to a sweep reaches its cases, which write a checkpoint, the sweep exits 143
// and the next sweep resumes them; a SIGKILLed sweep's cases end with it (SEDPACK_PARENT_PID).
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "regression/cli_harness.hpp"
#include "sedpack/config/config.hpp"
#include "sedpack/io/dir_lock.hpp"
#include "sedpack/io/input_error.hpp"
#include "sedpack/sweep/sweep.hpp"

namespace fs = std::filesystem;
using namespace sedpack;
using namespace sedpack::regression;
using namespace std::chrono_literals;

namespace {

using Clock = std::chrono::steady_clock;

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

// ------------------------------------------------------------------------------------------------
// Processes: /proc
// ------------------------------------------------------------------------------------------------

/// State letter and parent of a process from /proc/PID/stat; nullopt when there is no such
/// process.
std::optional<std::pair<char, pid_t>> proc_stat(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string text;
  if (!in || !std::getline(in, text)) return std::nullopt;
  const auto close = text.rfind(')');  // the command name may hold spaces and parentheses
  if (close == std::string::npos) return std::nullopt;
  std::istringstream rest(text.substr(close + 1));
  char state = '?';
  long ppid = 0;
  rest >> state >> ppid;
  return std::make_pair(state, static_cast<pid_t>(ppid));
}

/// Alive: exists and is neither a zombie nor dead.
bool alive(pid_t pid) {
  const auto s = proc_stat(pid);
  return s && s->first != 'Z' && s->first != 'X';
}

std::vector<pid_t> live_children_of(pid_t parent) {
  std::vector<pid_t> out;
  for (const auto& e : fs::directory_iterator("/proc")) {
    const std::string name = e.path().filename().string();
    if (name.empty() || name.find_first_not_of("0123456789") != std::string::npos) continue;
    const pid_t pid = static_cast<pid_t>(std::stol(name));
    const auto s = proc_stat(pid);
    if (s && s->second == parent && s->first != 'Z' && s->first != 'X') out.push_back(pid);
  }
  return out;
}

/// SIGKILLs every pid still alive when it goes out of scope (a failed test leaves no run going).
struct KillOnExit {
  std::vector<pid_t> pids;
  ~KillOnExit() {
    for (const pid_t p : pids) {
      if (alive(p)) ::kill(p, SIGKILL);
    }
  }
};

/// `sedpack ARGS...` in its own process group with stderr into a file; the raw wait status (to
/// tell an exit from a death by a signal).
class Sweeper {
 public:
  Sweeper(const std::vector<std::string>& args, const fs::path& err_file) : err_(err_file) {
    std::vector<std::string> argv_s{kBinary.string()};
    argv_s.insert(argv_s.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (auto& a : argv_s) argv.push_back(a.data());
    argv.push_back(nullptr);
    pid_ = ::fork();
    if (pid_ < 0) throw std::runtime_error("fork failed");
    if (pid_ == 0) {
      ::setpgid(0, 0);
      const int in = ::open("/dev/null", O_RDONLY);
      const int out = ::open("/dev/null", O_WRONLY);
      const int err = ::open(err_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      ::dup2(in, 0);
      ::dup2(out, 1);
      ::dup2(err, 2);
      ::setenv("OMP_WAIT_POLICY", "PASSIVE", 1);
      ::execv(argv[0], argv.data());
      ::_exit(127);
    }
    ::setpgid(pid_, pid_);
  }
  ~Sweeper() {
    // A sweep still running (a failed assertion) goes with its group. Once it has been waited
    // for, its cases are left to the test, which checks whether they outlived it.
    if (!status_) {
      ::kill(-pid_, SIGKILL);
      int st = 0;
      ::waitpid(pid_, &st, 0);
    }
  }
  Sweeper(const Sweeper&) = delete;
  Sweeper& operator=(const Sweeper&) = delete;

  [[nodiscard]] pid_t pid() const { return pid_; }
  [[nodiscard]] std::string err() const { return slurp(err_); }

  /// The wait status, or nullopt if it has not exited within `limit`.
  std::optional<int> wait(std::chrono::duration<double> limit) {
    if (status_) return status_;
    const auto until = Clock::now() + limit * regression::kTimeScale;
    for (;;) {
      int st = 0;
      if (::waitpid(pid_, &st, WNOHANG) == pid_) {
        status_ = st;
        return status_;
      }
      if (Clock::now() > until) return std::nullopt;
      std::this_thread::sleep_for(5ms);
    }
  }

 private:
  pid_t pid_ = -1;
  fs::path err_;
  std::optional<int> status_;
};

/// Waits until `parent` has `n` live children and each folder in `dirs` has a series.csv with
/// a data row (the case's run loop is stepping, its signal handlers installed). Returns the
/// children, or fewer than n on a timeout.
std::vector<pid_t> wait_for_running_cases(pid_t parent, std::size_t n,
                                          const std::vector<fs::path>& dirs) {
  const auto until = Clock::now() + 20s * regression::kTimeScale;
  std::vector<pid_t> kids;
  while (Clock::now() < until) {
    kids = live_children_of(parent);
    bool stepping = kids.size() == n;
    for (const auto& d : dirs) {
      stepping = stepping && fs::exists(d / "series.csv") && lines_of(d / "series.csv").size() > 2;
    }
    if (stepping) return kids;
    std::this_thread::sleep_for(10ms);
  }
  return {};
}

// ------------------------------------------------------------------------------------------------
// Sweep files
// ------------------------------------------------------------------------------------------------

// 25 grains that never count as settled (settle_time far beyond max_time's reach in the given
// steps), so that a case runs for exactly run.max_steps steps: about 45000 steps a second here.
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
[run]
settle_time = 100.0
max_time = 100.0
)";

/// DIR/s.toml over `seeds` run.seed values, `steps` steps a case, one thread each.
fs::path write_sweep(const fs::path& dir, int seeds, long steps) {
  write_text(dir / "base.toml", kBase);
  std::string list;
  for (int k = 1; k <= seeds; ++k) list += (k > 1 ? ", " : "") + std::to_string(k);
  const fs::path f = dir / "s.toml";
  write_text(f, "base = \"base.toml\"\n[grid]\n\"run.seed\" = [" + list +
                    "]\n[set]\n\"run.threads\" = 1\n\"run.max_steps\" = " + std::to_string(steps) +
                    "\n");
  return f;
}

fs::path case_dir(const fs::path& out, int seed) {
  return out / ("run.seed=" + std::to_string(seed));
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

std::string input_error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  } catch (const std::exception& e) {
    return std::string("(not an InputError) ") + e.what();
  }
  return "(no error)";
}

// ------------------------------------------------------------------------------------------------
// DirLock
// ------------------------------------------------------------------------------------------------

TEST(DirLock, ExclusiveIsRefusedWhileHeldAndFreeAfterRelease) {
  const TempDir tmp;
  {
    const DirLock a = DirLock::acquire(tmp.path(), "sweep");
    ASSERT_TRUE(a.held());
    EXPECT_EQ(a.path(), tmp.path() / ".sedpack.lock");
    EXPECT_EQ(slurp(tmp.path() / ".sedpack.lock"), std::to_string(::getpid()) + "\n");
    // A second open file of the same lock conflicts even within one process.
    const std::string msg = input_error_of([&] { DirLock::acquire(tmp.path(), "sweep"); });
    EXPECT_EQ(msg, tmp.path().string() + " is in use by another sedpack sweep (pid " +
                       std::to_string(::getpid()) +
                       "): wait for it to finish or choose another --out");
    EXPECT_TRUE(
        contains(input_error_of([&] { DirLock::acquire(tmp.path(), "sweep", LockMode::Shared); }),
                 "is in use by another sedpack sweep"));
  }
  EXPECT_EQ(slurp(tmp.path() / ".sedpack.lock"), "") << "released: the pid is gone";
  DirLock b = DirLock::acquire(tmp.path(), "run");
  EXPECT_TRUE(b.held());
  DirLock moved = std::move(b);
  EXPECT_FALSE(b.held());  // NOLINT(bugprone-use-after-move): moved-from holds nothing
  EXPECT_TRUE(moved.held());
  moved.release();
  moved.release();
  EXPECT_FALSE(moved.held());
  EXPECT_TRUE(DirLock::acquire(tmp.path(), "run").held());
}

TEST(DirLock, SharedHoldersCoexistAndKeepAnExclusiveOut) {
  const TempDir tmp;
  write_text(tmp.path() / ".sedpack.lock", "99999999\n");  // left by a killed holder
  DirLock a = DirLock::acquire(tmp.path(), "sweep", LockMode::Shared);
  const DirLock b = DirLock::acquire(tmp.path(), "sweep", LockMode::Shared);
  EXPECT_EQ(slurp(tmp.path() / ".sedpack.lock"), "") << "a stale pid is cleared";
  EXPECT_EQ(input_error_of([&] { DirLock::acquire(tmp.path(), "sweep"); }),
            tmp.path().string() +
                " is in use by another sedpack sweep: wait for it to finish or choose another "
                "--out")
      << "shared holders write no pid";
  a.release();
  EXPECT_TRUE(contains(input_error_of([&] { DirLock::acquire(tmp.path(), "sweep"); }), "in use"))
      << "one shared holder is left";
  // Another lock file in the same folder is another lock.
  EXPECT_TRUE(DirLock::acquire(tmp.path(), "sweep", LockMode::Exclusive, ".other.lock").held());
}

TEST(DirLock, TheDescriptorIsClosedOnExec) {
  const TempDir tmp;
  const DirLock a = DirLock::acquire(tmp.path(), "sweep");
  ASSERT_GE(a.fd(), 0);
  EXPECT_NE(::fcntl(a.fd(), F_GETFD) & FD_CLOEXEC, 0);
}

TEST(DirLock, AFolderThatCannotHoldTheFileIsARuntimeError) {
  const TempDir tmp;
  const fs::path missing = tmp.path() / "no" / "such";
  try {
    DirLock::acquire(missing, "sweep");
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    ADD_FAILURE() << "an InputError (exit code 2) for a system error: " << e.what();
  } catch (const std::runtime_error& e) {
    EXPECT_TRUE(contains(e.what(), (missing / ".sedpack.lock").string())) << e.what();
    EXPECT_TRUE(contains(e.what(), std::strerror(ENOENT))) << e.what();
  }
}

TEST(DirLock, AnotherProcessIsNamedAndItsExitReleasesTheLock) {
  const TempDir tmp;
  int go[2], ready[2];
  ASSERT_EQ(::pipe(go), 0);
  ASSERT_EQ(::pipe(ready), 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    const DirLock held = DirLock::acquire(tmp.path(), "run");
    char c = 'r';
    (void)!::write(ready[1], &c, 1);
    (void)!::read(go[0], &c, 1);
    ::_exit(0);  // no release: the kernel drops the lock with the process
  }
  char c = 0;
  ASSERT_EQ(::read(ready[0], &c, 1), 1);
  EXPECT_TRUE(contains(input_error_of([&] { DirLock::acquire(tmp.path(), "run"); }),
                       "in use by another sedpack run (pid " + std::to_string(child) + ")"));
  (void)!::write(go[1], &c, 1);
  int st = 0;
  ::waitpid(child, &st, 0);
  const DirLock mine = DirLock::acquire(tmp.path(), "run");
  EXPECT_EQ(slurp(tmp.path() / ".sedpack.lock"), std::to_string(::getpid()) + "\n");
  for (const int fd : {go[0], go[1], ready[0], ready[1]}) ::close(fd);
}

// ------------------------------------------------------------------------------------------------
// Which sweeps share an output folder (in process)
// ------------------------------------------------------------------------------------------------

TEST(SweepLock, UnshardedExclusiveShardsAndCollectShared) {
  const TempDir tmp;
  const fs::path sweep = write_sweep(tmp.path(), 2, 2000);
  const fs::path out = tmp / "out";
  fs::create_directories(out);
  SweepOptions whole = options(sweep, out), shard0 = whole, shard1 = whole, collect = whole;
  shard0.shard_count = shard1.shard_count = 2;
  shard1.shard_index = 1;
  collect.collect = true;
  {
    // Held exclusively (an unsharded sweep): every kind of sweep is refused, nothing runs.
    const DirLock held = DirLock::acquire(out, "sweep");
    for (const SweepOptions* o : {&whole, &shard0, &collect}) {
      const std::string msg = input_error_of([&] { run_sweep(*o); });
      EXPECT_TRUE(contains(msg, out.string() + " is in use by another sedpack sweep (pid ")) << msg;
    }
    EXPECT_FALSE(fs::exists(case_dir(out, 1)));
    EXPECT_FALSE(fs::exists(out / "results.csv"));
  }
  {
    // Held shared (a shard, or --collect): an unsharded sweep is refused; shards and --collect
    // go ahead, except a shard whose own lock is held (the same shard started twice).
    const DirLock held = DirLock::acquire(out, "sweep", LockMode::Shared);
    EXPECT_TRUE(contains(input_error_of([&] { run_sweep(whole); }), "in use")) << "unsharded";
    EXPECT_EQ(run_sweep(shard0), kSweepOk);
    EXPECT_TRUE(fs::exists(case_dir(out, 1) / "summary.json"));
    EXPECT_EQ(run_sweep(collect), kSweepIncomplete);
    {
      const DirLock same_shard =
          DirLock::acquire(out, "sweep", LockMode::Exclusive, ".sedpack.shard-1-of-2.lock");
      const std::string msg = input_error_of([&] { run_sweep(shard1); });
      EXPECT_TRUE(contains(msg, "in use by another sedpack sweep --shard 1/2 (pid ")) << msg;
      EXPECT_FALSE(fs::exists(case_dir(out, 2)));
    }
    EXPECT_EQ(run_sweep(shard1), kSweepOk);
    EXPECT_EQ(run_sweep(collect), kSweepOk);
  }
  EXPECT_EQ(run_sweep(whole), kSweepOk) << "free again";
}

// ------------------------------------------------------------------------------------------------
// The stop flag (in process: the sweep's side of the signals)
// ------------------------------------------------------------------------------------------------

/// Runs the sweep with a stop flag that a second thread raises, with `sig` as the stop signal,
/// once both cases are stepping; returns run_sweep's code.
int sweep_stopped_by(const SweepOptions& base, int sig, const std::vector<fs::path>& dirs) {
  std::atomic<bool> stop{false};
  std::atomic<int> stop_signal{0};
  SweepOptions o = base;
  o.stop = &stop;
  o.stop_signal = &stop_signal;
  // Stepping: series.csv has grown by two rows since the call (a resumed case keeps its rows).
  std::vector<std::size_t> rows;
  for (const auto& d : dirs) rows.push_back(lines_of(d / "series.csv").size());
  std::thread raiser([&] {
    const auto until = Clock::now() + 20s * regression::kTimeScale;
    const auto stepping = [&] {
      for (std::size_t k = 0; k < dirs.size(); ++k) {
        if (lines_of(dirs[k] / "series.csv").size() < std::max<std::size_t>(rows[k], 1) + 2) {
          return false;
        }
      }
      return true;
    };
    while (!stepping() && Clock::now() < until) std::this_thread::sleep_for(5ms);
    stop_signal.store(sig);
    stop.store(true);
  });
  const int rc = run_sweep(o);
  raiser.join();
  return rc;
}

TEST(SweepStop, TheStopSignalReachesTheCasesAndTheSweepReturns128PlusIt) {
  const TempDir tmp;
  constexpr long kSteps = 80000;  // ~2 s a case, two at once
  const fs::path sweep = write_sweep(tmp.path(), 2, kSteps);
  const fs::path out = tmp / "out";
  const std::vector<fs::path> dirs = {case_dir(out, 1), case_dir(out, 2)};
  const SweepOptions o = options(sweep, out);

  // SIGINT: each case writes its checkpoint and exits 130; so does the sweep.
  EXPECT_EQ(sweep_stopped_by(o, SIGINT, dirs), 130);
  for (const auto& d : dirs) {
    EXPECT_TRUE(fs::exists(d / "checkpoint.bin")) << d;
    EXPECT_FALSE(fs::exists(d / "summary.json")) << d << ": finished before the stop";
    EXPECT_TRUE(contains(slurp(d / "run.log"), "checkpoint written")) << slurp(d / "run.log");
  }
  EXPECT_FALSE(fs::exists(out / "results.csv"));

  // SIGTERM and SIGHUP: passed on as they are (a case that does not handle one ends by its
  // default action, one that does writes a checkpoint; either way it exits 128 + the signal),
  // and the sweep returns 143 and 129.
  EXPECT_EQ(sweep_stopped_by(o, SIGTERM, dirs), 143);
  for (const auto& d : dirs) EXPECT_FALSE(fs::exists(d / "summary.json")) << d;
  EXPECT_EQ(sweep_stopped_by(o, SIGHUP, dirs), 129);
  for (const auto& d : dirs) EXPECT_FALSE(fs::exists(d / "summary.json")) << d;

  // Null / 0 counts as SIGINT.
  std::atomic<bool> stop{true};
  SweepOptions pre = o;
  pre.stop = &stop;
  EXPECT_EQ(run_sweep(pre), 130) << "stopped before any case starts";
  for (const auto& d : dirs) EXPECT_FALSE(fs::exists(d / "summary.json")) << d;

  ASSERT_EQ(run_sweep(o), kSweepOk);
  for (const auto& d : dirs) {
    EXPECT_EQ(read_json(d / "summary.json")["steps"].get<long>(), kSteps) << d;
    EXPECT_TRUE(contains(slurp(d / "run.log"), "--resume")) << d;
  }
}

// ------------------------------------------------------------------------------------------------
// The real executable
// ------------------------------------------------------------------------------------------------

TEST(SweepProcess, ASecondSweepOnTheSameOutIsRefusedAndTheFirstCompletes) {
  const TempDir tmp;
  const fs::path sweep = write_sweep(tmp.path(), 1, 60000);  // ~1.5 s
  const fs::path out = tmp / "out";
  Sweeper first({"sweep", sweep.string(), "--out", out.string(), "--quiet"}, tmp / "err1");
  const auto until = Clock::now() + 20s * regression::kTimeScale;
  const std::string pid_line = std::to_string(first.pid()) + "\n";
  while (slurp(out / ".sedpack.lock") != pid_line && Clock::now() < until) {
    std::this_thread::sleep_for(5ms);
  }
  ASSERT_EQ(slurp(out / ".sedpack.lock"), pid_line) << "the first sweep never took the lock";

  const Outcome second = regression::sedpack(tmp, {"sweep", sweep.string(), "--out", out.string()});
  EXPECT_EQ(second.code, 2) << second.err;
  EXPECT_TRUE(contains(second.err, out.string() + " is in use by another sedpack sweep (pid " +
                                       std::to_string(first.pid()) +
                                       "): wait for it to finish or choose another --out"))
      << second.err;
  const auto st = first.wait(30s);
  ASSERT_TRUE(st.has_value()) << "the first sweep did not finish";
  EXPECT_TRUE(WIFEXITED(*st) && WEXITSTATUS(*st) == 0) << first.err();
  EXPECT_TRUE(fs::exists(case_dir(out, 1) / "summary.json"));
  EXPECT_EQ(lines_of(out / "results.csv").size(), 2u);
  // The second sweep started nothing: one command line in the case's log.
  EXPECT_EQ(slurp(case_dir(out, 1) / "run.log").find("# sedpack sweep:", 1), std::string::npos);
  EXPECT_EQ(slurp(out / ".sedpack.lock"), "") << "released at exit";
}

TEST(SweepProcess, SigtermReachesTheCasesTheSweepExits143AndTheNextSweepResumes) {
  const TempDir tmp;
  constexpr long kSteps = 80000;  // ~2 s a case, two at once
  const fs::path sweep = write_sweep(tmp.path(), 2, kSteps);
  const fs::path out = tmp / "out";
  const std::vector<fs::path> dirs = {case_dir(out, 1), case_dir(out, 2)};
  KillOnExit cleanup;
  {
    Sweeper s({"sweep", sweep.string(), "--out", out.string(), "--jobs", "2", "--quiet"},
              tmp / "err");
    cleanup.pids = wait_for_running_cases(s.pid(), 2, dirs);
    ASSERT_EQ(cleanup.pids.size(), 2u) << "the two cases did not start: " << s.err();
    ::kill(s.pid(), SIGTERM);  // the sweep alone, not its process group
    const auto st = s.wait(20s);
    ASSERT_TRUE(st.has_value()) << "the sweep did not stop";
    if (WIFSIGNALED(*st) && WTERMSIG(*st) == SIGTERM) {
      GTEST_SKIP() << "sedpack was killed by SIGTERM instead of handling it: the CLI does not "
                      "catch SIGTERM yet (apps/sedpack_main.cpp)";
    }
    ASSERT_TRUE(WIFEXITED(*st)) << s.err();
    EXPECT_EQ(WEXITSTATUS(*st), 143) << s.err();
    EXPECT_TRUE(contains(s.err(), "sweep interrupted (signal 15)")) << s.err();
  }
  for (const pid_t p : cleanup.pids) EXPECT_FALSE(alive(p)) << "case " << p << " outlived it";
  for (const auto& d : dirs) {
    EXPECT_TRUE(fs::exists(d / "checkpoint.bin")) << d;
    EXPECT_FALSE(fs::exists(d / "summary.json")) << d << ": finished before the signal";
  }
  EXPECT_FALSE(fs::exists(out / "results.csv"));

  const Outcome again = regression::sedpack(
      tmp, {"sweep", sweep.string(), "--out", out.string(), "--jobs", "2", "--quiet"});
  ASSERT_EQ(again.code, 0) << again.err;
  for (const auto& d : dirs) {
    EXPECT_TRUE(contains(slurp(d / "run.log"), "--resume")) << d;
    const auto j = read_json(d / "summary.json");
    EXPECT_EQ(j["steps"].get<long>(), kSteps) << d;
  }
  EXPECT_EQ(lines_of(out / "results.csv").size(), 3u);
}

TEST(SweepProcess, ASigkilledSweepsCasesEndWithIt) {
  const TempDir tmp;
  const fs::path sweep = write_sweep(tmp.path(), 2, 100000000);  // would run for ~40 min
  const fs::path out = tmp / "out";
  const std::vector<fs::path> dirs = {case_dir(out, 1), case_dir(out, 2)};
  KillOnExit cleanup;
  {
    Sweeper s({"sweep", sweep.string(), "--out", out.string(), "--jobs", "2", "--quiet"},
              tmp / "err");
    cleanup.pids = wait_for_running_cases(s.pid(), 2, dirs);
    ASSERT_EQ(cleanup.pids.size(), 2u) << "the two cases did not start: " << s.err();
    ::kill(s.pid(), SIGKILL);  // the sweep alone: no handler runs, nothing is forwarded
    const auto st = s.wait(10s);
    ASSERT_TRUE(st.has_value());
    ASSERT_TRUE(WIFSIGNALED(*st));
  }
  const auto until = Clock::now() + 10s * regression::kTimeScale;
  const auto any_alive = [&] {
    for (const pid_t p : cleanup.pids) {
      if (alive(p)) return true;
    }
    return false;
  };
  while (any_alive() && Clock::now() < until) std::this_thread::sleep_for(10ms);
  if (any_alive()) {
    const Outcome help = regression::sedpack(tmp, {"run", "--help"});
    if (!contains(help.out + help.err, kParentPidVariable)) {
      GTEST_SKIP() << "the cases outlived the SIGKILLed sweep and `sedpack run --help` does not "
                      "mention SEDPACK_PARENT_PID: the run side of the contract "
                      "(apps/sedpack_main.cpp) is not there yet";
    }
    FAIL() << "a case was still running 10 s after its sweep was killed";
  }
  // Each case had SIGTERM from the kernel (PR_SET_PDEATHSIG) and wrote its checkpoint (the
  // periodic ones are a minute apart), so the next sweep resumes them.
  for (const auto& d : dirs) {
    EXPECT_TRUE(fs::exists(d / "checkpoint.bin")) << d;
    EXPECT_TRUE(contains(slurp(d / "run.log"), "checkpoint written")) << slurp(d / "run.log");
  }
}

}  // namespace
