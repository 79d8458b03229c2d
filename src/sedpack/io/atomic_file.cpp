#include "sedpack/io/atomic_file.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <string>

namespace sedpack {

namespace {
std::string reason(int err) {
  return err != 0 ? std::string(std::strerror(err)) : std::string("unknown I/O error");
}

/// fsync of a file or a folder; failures are ignored (some file systems cannot sync a folder,
/// and the data was written already).
void sync_path(const std::filesystem::path& p, int flags) {
  const int fd = ::open(p.c_str(), flags | O_CLOEXEC);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}
}  // namespace

void write_file_atomically(const std::filesystem::path& dest,
                           const std::function<void(std::ostream&)>& fill) {
  namespace fs = std::filesystem;
  const fs::path tmp = dest.string() + fmt::format(".tmp.{}", ::getpid());
  try {
    {
      errno = 0;
      std::ofstream os(tmp, std::ios::binary | std::ios::trunc);
      if (!os) {
        throw std::runtime_error(
            fmt::format("cannot open '{}' for writing: {}", tmp.string(), reason(errno)));
      }
      fill(os);
      os.flush();
      if (!os) {
        // errno is the failing write's (ENOSPC for a full disk, EDQUOT, EIO, ...).
        throw std::runtime_error(fmt::format("write to '{}' failed: {} (the previous '{}' is kept)",
                                             tmp.string(), reason(errno), dest.string()));
      }
      os.close();
      if (!os) {
        throw std::runtime_error(fmt::format("closing '{}' failed: {} (the previous '{}' is kept)",
                                             tmp.string(), reason(errno), dest.string()));
      }
    }
    // On disk before the rename: after a crash of the machine the new name holds the whole
    // new file or the old one, never an empty or partial file in place of a good checkpoint.
    sync_path(tmp, O_RDONLY);
    fs::rename(tmp, dest);
    sync_path(dest.parent_path().empty() ? fs::path(".") : dest.parent_path(),
              O_RDONLY | O_DIRECTORY);
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw;
  }
}

}  // namespace sedpack
