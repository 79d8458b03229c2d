// Crash-safe output: write everything to DEST.tmp.<pid>, flush, then rename over DEST, so a
// reader never sees a half-written file and an interrupted write leaves the old file intact.
#pragma once

#include <filesystem>
#include <functional>
#include <ostream>

namespace sedpack {

/// Calls `fill` with a stream to a temporary file beside `dest`, then renames it to `dest`.
/// Throws std::runtime_error naming the file if anything fails (the temporary is removed).
void write_file_atomically(const std::filesystem::path& dest,
                           const std::function<void(std::ostream&)>& fill);

}  // namespace sedpack
