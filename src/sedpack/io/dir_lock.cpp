// DirLock (see dir_lock.hpp).
#include "sedpack/io/dir_lock.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <utility>

#include "sedpack/io/input_error.hpp"

namespace sedpack {
namespace {

/// The holder's pid as written into the lock file, or 0 when the file holds none.
long holder_pid(int fd) {
  char buf[32] = {};
  const ssize_t n = ::pread(fd, buf, sizeof buf - 1, 0);
  if (n <= 0) return 0;
  char* end = nullptr;
  const long pid = std::strtol(buf, &end, 10);
  return end != buf && pid > 0 ? pid : 0;
}

}  // namespace

DirLock DirLock::acquire(const std::filesystem::path& dir, const std::string& what, LockMode mode,
                         const std::string& file_name) {
  const std::filesystem::path path = dir / file_name;
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) {
    const int err = errno;
    throw std::runtime_error(
        fmt::format("cannot create the lock file {}: {}", path.string(), std::strerror(err)));
  }
  const int op = (mode == LockMode::Exclusive ? LOCK_EX : LOCK_SH) | LOCK_NB;
  int rc = 0;
  do {
    rc = ::flock(fd, op);
  } while (rc != 0 && errno == EINTR);
  if (rc != 0) {
    const int err = errno;
    if (err == EWOULDBLOCK) {
      const long pid = holder_pid(fd);
      ::close(fd);
      throw InputError(fmt::format(
          "{} is in use by another sedpack {}{}: wait for it to finish or choose another --out",
          dir.string(), what, pid > 0 ? fmt::format(" (pid {})", pid) : std::string()));
    }
    ::close(fd);
    throw std::runtime_error(fmt::format("cannot lock {}: {}", path.string(), std::strerror(err)));
  }
  // A holder killed without releasing leaves its pid behind; no live exclusive holder exists
  // now, so the content is stale either way and goes. Shared holders leave the file empty (there
  // may be several of them); an exclusive holder writes its own pid.
  if (::ftruncate(fd, 0) != 0) {
    const int err = errno;
    ::close(fd);
    throw std::runtime_error(
        fmt::format("cannot write the lock file {}: {}", path.string(), std::strerror(err)));
  }
  if (mode == LockMode::Exclusive) {
    const std::string text = fmt::format("{}\n", static_cast<long>(::getpid()));
    if (::pwrite(fd, text.data(), text.size(), 0) != static_cast<ssize_t>(text.size())) {
      const int err = errno;
      ::close(fd);
      throw std::runtime_error(
          fmt::format("cannot write the lock file {}: {}", path.string(), std::strerror(err)));
    }
  }
  return DirLock(fd, path, mode);
}

DirLock::DirLock(DirLock&& other) noexcept
    : fd_(std::exchange(other.fd_, -1)), path_(std::move(other.path_)), mode_(other.mode_) {}

DirLock& DirLock::operator=(DirLock&& other) noexcept {
  if (this != &other) {
    release();
    fd_ = std::exchange(other.fd_, -1);
    path_ = std::move(other.path_);
    mode_ = other.mode_;
  }
  return *this;
}

DirLock::~DirLock() {
  release();
}

void DirLock::release() noexcept {
  if (fd_ < 0) return;
  // Emptied while still held, so that the file never names a process that has let go.
  if (mode_ == LockMode::Exclusive) (void)::ftruncate(fd_, 0);
  ::close(fd_);  // closing the only descriptor of the open file releases the flock
  fd_ = -1;
}

}  // namespace sedpack
