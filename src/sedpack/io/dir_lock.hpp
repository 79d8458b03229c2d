// An advisory lock on an output folder, so that two sedpack processes never write into the same
// folder at once (two sweeps into one --out, two runs into one run folder).
//
// The lock is flock(2) on DIR/.sedpack.lock, taken without waiting. The kernel drops it when the
// holder exits in any way (SIGKILL, a crash), so a lock file left on disk never blocks anyone: a
// folder is in use only while a live process holds the lock. An exclusive holder writes its pid
// into the file, which names it in the refusal of the next comer. The file is not removed on
// release (removing it would let a process that opened the old file and one that creates a new
// file both hold "the" lock); an exclusive holder empties it instead.
//
// The descriptor is opened with O_CLOEXEC, so child processes (a sweep's `sedpack run` cases,
// the plotting script) do not inherit the lock and cannot keep it alive after the holder exits.
#pragma once

#include <filesystem>
#include <string>

namespace sedpack {

/// The lock file's name inside the locked folder.
inline constexpr const char* kDirLockFile = ".sedpack.lock";

enum class LockMode {
  Exclusive,  ///< no other holder of either kind (LOCK_EX)
  Shared,     ///< other shared holders allowed, no exclusive one (LOCK_SH)
};

class DirLock {
 public:
  /// Takes the lock on `dir`/`file_name` (the folder must exist). `what` names the kind of
  /// process that would hold it ("sweep", "run") for the refusal:
  ///   "<dir> is in use by another sedpack <what> (pid N): wait for it to finish or choose
  ///   another --out"
  /// thrown as InputError (exit code 2) when another process holds a conflicting lock. The pid
  /// is left out when the holder is a shared one (shared holders write no pid). Throws
  /// std::runtime_error naming the file and the system's reason when the file cannot be opened
  /// or locked for any other reason.
  static DirLock acquire(const std::filesystem::path& dir, const std::string& what,
                         LockMode mode = LockMode::Exclusive,
                         const std::string& file_name = kDirLockFile);

  DirLock() = default;  ///< holds nothing
  DirLock(DirLock&& other) noexcept;
  DirLock& operator=(DirLock&& other) noexcept;
  DirLock(const DirLock&) = delete;
  DirLock& operator=(const DirLock&) = delete;
  ~DirLock();

  /// Releases the lock now (an exclusive holder first empties the file). Idempotent.
  void release() noexcept;

  [[nodiscard]] bool held() const { return fd_ >= 0; }
  [[nodiscard]] const std::filesystem::path& path() const { return path_; }
  /// The open descriptor (-1 when nothing is held); for tests that check FD_CLOEXEC.
  [[nodiscard]] int fd() const { return fd_; }

 private:
  DirLock(int fd, std::filesystem::path path, LockMode mode)
      : fd_(fd), path_(std::move(path)), mode_(mode) {}

  int fd_ = -1;
  std::filesystem::path path_;
  LockMode mode_ = LockMode::Exclusive;
};

}  // namespace sedpack
