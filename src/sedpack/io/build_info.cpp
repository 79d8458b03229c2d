#include "sedpack/io/build_info.hpp"

#include <fmt/format.h>

namespace sedpack {

namespace {

std::string_view short_commit(std::string_view commit) {
  return commit.substr(0, 12);
}

}  // namespace

nlohmann::json build_info_json(const BuildInfo& b) {
  return {{"version", b.version},   {"commit", b.commit},         {"dirty", b.dirty},
          {"compiler", b.compiler}, {"build_type", b.build_type}, {"flags", b.flags}};
}

std::string build_line(const BuildInfo& b) {
  return fmt::format("sedpack {} (commit {}{}; {}, {})", b.version, short_commit(b.commit),
                     b.dirty ? ", modified" : "", b.compiler, b.build_type);
}

std::string build_label(const BuildInfo& b) {
  return fmt::format("{}{} {} [{}]", short_commit(b.commit), b.dirty ? "+modified" : "", b.compiler,
                     b.flags);
}

}  // namespace sedpack
