// Child processes: start one with posix_spawn, wait for it, read its exit status. Shared by the
// sweep (one `sedpack run` per case, docs/SWEEP.md) and the CLI (the plot script of `sedpack
// render`), so both start, redirect and reap children the same way.
#pragma once

#include <sys/types.h>
#include <unistd.h>  // environ (a GNU extension, declared with _GNU_SOURCE)

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace sedpack {

/// Where a child's standard streams go. stdin always reads /dev/null (a child never competes
/// with the parent for the terminal).
struct ChildStreams {
  /// Not empty: stdout and stderr appended to this file (created 0644 if missing).
  std::filesystem::path log;
  /// With no log: stdout to /dev/null; stderr is inherited either way.
  bool quiet_stdout = false;
};

/// Starts args[0] (a path; no PATH search) with args as its argv and the environment `envp`
/// (default: this process's). The child stays in this process's group. Throws
/// std::runtime_error("cannot start ARGS[0]: reason") when it cannot be started.
pid_t spawn_child(const std::vector<std::string>& args, const ChildStreams& streams = {},
                  char* const* envp = environ);

/// The exit status as a number: the exit code, or 128 + signal for a process killed by one.
int exit_code_of(int status);

/// Waits for `pid` to end (EINTR retried) and returns exit_code_of its status.
int wait_for_child(pid_t pid);

/// exit_code_of the status of `pid` when it has ended (it is reaped), nullopt while it runs.
std::optional<int> child_exit_if_done(pid_t pid);

/// The signals process `pid` has handlers installed for (SigCgt of /proc/PID/status: bit
/// sig - 1), or nullopt when that cannot be read.
std::optional<std::uint64_t> caught_signals(pid_t pid);

/// The cores this process may run on (its affinity mask), at least 1.
int available_cores();

/// A copy of this process's environment with `name` set to `value` (any value it had replaced),
/// for a child; this process's own environment is untouched.
class ChildEnvironment {
 public:
  ChildEnvironment(const std::string& name, const std::string& value);
  ChildEnvironment(const ChildEnvironment&) = delete;
  ChildEnvironment& operator=(const ChildEnvironment&) = delete;
  [[nodiscard]] char* const* envp() const { return pointers_.data(); }

 private:
  std::vector<std::string> text_;
  std::vector<char*> pointers_;
};

}  // namespace sedpack
