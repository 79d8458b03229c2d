// Text helpers of the sweep (see internal.hpp).
#include "sedpack/sweep/internal.hpp"

#include <fmt/format.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <vector>

namespace sedpack::sweep_detail {

namespace fs = std::filesystem;

std::string number_label(double v) {
  return fmt::format("{}", v);
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string out = "\"";
  for (const char c : s) out += (c == '"') ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string tail_lines(const fs::path& p, std::size_t n) {
  const std::string text = read_text(p);
  std::vector<std::string> lines;
  std::istringstream is(text);
  for (std::string line; std::getline(is, line);) lines.push_back(line);
  std::string out;
  for (std::size_t k = lines.size() > n ? lines.size() - n : 0; k < lines.size(); ++k) {
    out += "    " + lines[k] + "\n";
  }
  return out;
}

std::string duration_text(double s) {
  if (s < 60) return fmt::format("{:.1f} s", s);
  if (s < 3600)
    return fmt::format("{} min {:02d} s", static_cast<int>(s) / 60, static_cast<int>(s) % 60);
  return fmt::format("{} h {:02d} min", static_cast<int>(s) / 3600,
                     (static_cast<int>(s) % 3600) / 60);
}

void say(const std::string& line) {
  std::fprintf(stderr, "%s\n", line.c_str());
  std::fflush(stderr);
}

}  // namespace sedpack::sweep_detail
