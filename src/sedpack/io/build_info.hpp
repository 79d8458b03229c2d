// What built this binary: summary.json's "build" (docs/FORMATS.md) and `sedpack --version`. A
// chaotic run changes with any rounding change, so a study names the build of every case.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

namespace sedpack {

struct BuildInfo {
  std::string_view version;     ///< the project's version (CMakeLists.txt `project`)
  std::string_view commit;      ///< the source tree's git commit (40 hex digits), or "unknown"
  bool dirty = false;           ///< tracked files differed from `commit` when this was built
  std::string_view compiler;    ///< compiler id and version, e.g. "GNU 12.2.0"
  std::string_view build_type;  ///< CMAKE_BUILD_TYPE, e.g. "Release"
  std::string_view flags;       ///< the compiler flags of the build type and the build's options
};

/// The build of this binary; its source is written by cmake/build_info.cmake at every build.
[[nodiscard]] BuildInfo build_info();

/// The object summary.json's "build" holds: {"version", "commit", "dirty", "compiler",
/// "build_type", "flags"} (docs/FORMATS.md); also the Python module's `sedpack.build`.
[[nodiscard]] nlohmann::json build_info_json(const BuildInfo& b);

/// One line for `sedpack --version`: "sedpack 0.1.0 (commit 1a2b3c4d5e6f[, modified]; GNU 12.2.0,
/// Release)"; the commit is shortened to 12 digits.
[[nodiscard]] std::string build_line(const BuildInfo& b);

/// The identity of a build that decides its trajectories: the commit (12 digits, "+modified"
/// when dirty), the compiler and the flags. Two summaries with the same label come from builds
/// that should give the same numbers; `sweep --collect` warns when a table mixes labels.
[[nodiscard]] std::string build_label(const BuildInfo& b);

}  // namespace sedpack
