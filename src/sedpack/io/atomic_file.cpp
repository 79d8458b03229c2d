#include "sedpack/io/atomic_file.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <fstream>
#include <stdexcept>

namespace sedpack {

void write_file_atomically(const std::filesystem::path& dest,
                           const std::function<void(std::ostream&)>& fill) {
  namespace fs = std::filesystem;
  const fs::path tmp = dest.string() + fmt::format(".tmp.{}", ::getpid());
  try {
    {
      std::ofstream os(tmp, std::ios::binary | std::ios::trunc);
      if (!os) {
        throw std::runtime_error(fmt::format("cannot open '{}' for writing", tmp.string()));
      }
      fill(os);
      os.flush();
      if (!os) {
        throw std::runtime_error(fmt::format("write to '{}' failed", tmp.string()));
      }
    }
    fs::rename(tmp, dest);
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw;
  }
}

}  // namespace sedpack
