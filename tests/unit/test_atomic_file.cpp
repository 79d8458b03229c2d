// write_file_atomically under a full disk: the failure names the temporary file and the system's
// reason, the previous file is intact, and no temporary is left behind.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "sedpack/io/atomic_file.hpp"

namespace fs = std::filesystem;

namespace {

std::string slurp(const fs::path& p) {
  std::ifstream is(p, std::ios::binary);
  std::ostringstream ss;
  ss << is.rdbuf();
  return ss.str();
}

TEST(AtomicFile, AFullDiskKeepsThePreviousFileAndSaysWhy) {
  // The temporary is DEST.tmp.PID; making it a link to /dev/full (every write fails with ENOSPC)
  // is a full disk for this one file.
  const fs::path dir = fs::temp_directory_path() / ("sedpack_atomic_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path dest = dir / "summary.json";
  sedpack::write_file_atomically(dest, [](std::ostream& os) { os << "old\n"; });
  const fs::path tmp = dest.string() + ".tmp." + std::to_string(::getpid());
  fs::create_symlink("/dev/full", tmp);
  try {
    sedpack::write_file_atomically(dest, [](std::ostream& os) {
      os << std::string(1 << 16, 'x');  // more than the stream's buffer: the write reaches the disk
    });
    FAIL() << "a write to /dev/full succeeded";
  } catch (const std::runtime_error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("write to '" + tmp.string() + "' failed: No space left on device"),
              std::string::npos)
        << msg;
    EXPECT_NE(msg.find("the previous '" + dest.string() + "' is kept"), std::string::npos) << msg;
  }
  EXPECT_EQ(slurp(dest), "old\n");
  EXPECT_FALSE(fs::exists(fs::symlink_status(tmp)));
  fs::remove_all(dir);
}

}  // namespace
