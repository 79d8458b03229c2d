#include "sedpack/io/particles_csv.hpp"

#include <fmt/format.h>

#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include "sedpack/io/atomic_file.hpp"
#include "sedpack/io/csv_text.hpp"

namespace sedpack {

namespace {

// Column positions in kParticleColumns.
enum Col : std::size_t {
  kId,
  kX,
  kY,
  kZ,
  kQw,
  kQx,
  kQy,
  kQz,
  kVx,
  kVy,
  kVz,
  kWx,
  kWy,
  kWz,
  kA,
  kB,
  kFixed,
  kNumCols
};

// Quaternions this close to unit norm are already normalised to rounding; re-normalising them
// would only perturb the last bits and break the bitwise round trip of particles.csv.
constexpr double kUnitNormRounding = 4.0 * std::numeric_limits<double>::epsilon();
// Larger deviations up to this are accepted (hand-written files with 7-digit values) and fixed.
constexpr double kQuatNormTolerance = 1e-6;

void check_density(double density, const char* function) {
  if (!(density > 0.0) || !std::isfinite(density)) {
    throw std::invalid_argument(
        fmt::format("{}: density must be positive and finite, got {}", function, density));
  }
}

}  // namespace

void write_particles_csv(const Grains& g, const std::filesystem::path& path) {
  const bool with_c = !g.c.empty();  // the body-y semi-axis, after b, when a grain has one
  write_file_atomically(path, [&](std::ostream& os) {
    std::string line;
    for (std::size_t c = 0; c < kParticleColumns.size(); ++c) {
      if (c) line += ',';
      line += kParticleColumns[c];
      if (with_c && c == kB) {
        line += ',';
        line += kParticleColumnC;
      }
    }
    line += '\n';
    os << line;
    for (std::size_t i = 0; i < g.size(); ++i) {
      line.clear();
      fmt::format_to(std::back_inserter(line), "{}", g.id[i]);
      const double vals[] = {g.x[i].x(), g.x[i].y(), g.x[i].z(), g.q[i].w(),   g.q[i].x(),
                             g.q[i].y(), g.q[i].z(), g.v[i].x(), g.v[i].y(),   g.v[i].z(),
                             g.w[i].x(), g.w[i].y(), g.w[i].z(), g.shape[i].a, g.shape[i].b};
      for (double v : vals) {
        line += ',';
        csv::append_double(line, v);
      }
      if (with_c) {
        line += ',';
        csv::append_double(line, g.c[i]);
      }
      line += g.fixed[i] ? ",1\n" : ",0\n";
      os << line;
    }
  });
}

Grains read_particles_csv(const std::filesystem::path& path, double density) {
  check_density(density, "read_particles_csv");  // before the file: a caller's error first
  const std::string file = path.string();
  // 512 MiB is about 1.5 million grains (a row of 17 round-trip numbers is ~350 bytes), far
  // beyond any state this engine runs on one machine; a larger file is a mistake, and reading it
  // whole would take that much memory and more.
  constexpr std::uint64_t kMaxParticlesCsvBytes = std::uint64_t{512} << 20;
  return parse_particles_csv(csv::read_file_text(file, kMaxParticlesCsvBytes), file, density);
}

Grains parse_particles_csv(std::string_view text, const std::string& file, double density) {
  check_density(density, "parse_particles_csv");
  const std::vector<std::string_view> lines = csv::split_lines(csv::strip_bom(text));
  const auto skip = [](std::string_view l) {
    const std::string_view t = csv::trim(l);
    return t.empty() || t.front() == '#';
  };

  // --- header ---
  std::size_t li = 0;
  while (li < lines.size() && skip(lines[li])) ++li;
  if (li == lines.size()) {
    throw InputError(fmt::format("{}:1: empty file: expected the header line '{}'", file,
                                 fmt::join(kParticleColumns, ",")));
  }
  const std::size_t header_line = li + 1;
  const std::vector<std::string_view> header = csv::split(lines[li]);
  std::array<std::optional<std::size_t>, kNumCols> pos{};
  std::optional<std::size_t> pos_c;  // the optional body-y semi-axis
  std::unordered_map<std::string_view, std::size_t> seen;
  for (std::size_t f = 0; f < header.size(); ++f) {
    if (auto [it, fresh] = seen.emplace(header[f], f); !fresh && !header[f].empty()) {
      throw InputError(
          fmt::format("{}:{}: column '{}': appears twice in the header (fields {} "
                      "and {})",
                      file, header_line, header[f], it->second + 1, f + 1));
    }
    for (std::size_t c = 0; c < kNumCols; ++c) {
      if (header[f] == kParticleColumns[c]) pos[c] = f;
    }
    if (header[f] == kParticleColumnC) pos_c = f;
  }
  for (std::size_t c = 0; c < kNumCols; ++c) {
    if (!pos[c]) {
      throw InputError(fmt::format("{}:{}: column '{}': missing from the header (need {})", file,
                                   header_line, kParticleColumns[c],
                                   fmt::join(kParticleColumns, ",")));
    }
  }

  // --- rows ---
  Grains g;
  std::unordered_map<std::int64_t, std::size_t> id_line;  // id -> line it was first seen on
  for (++li; li < lines.size(); ++li) {
    if (skip(lines[li])) continue;
    const std::size_t line_no = li + 1;
    const std::vector<std::string_view> fields = csv::split(lines[li]);
    if (fields.size() != header.size()) {
      throw InputError(fmt::format(
          "{}:{}: column '{}': row has {} fields, header has {}", file, line_no,
          fields.size() < header.size() ? header[fields.size()] : std::string_view("(extra)"),
          fields.size(), header.size()));
    }
    const auto fail = [&](std::size_t c, const std::string& what) {
      return InputError(
          fmt::format("{}:{}: column '{}': {}", file, line_no, kParticleColumns[c], what));
    };
    std::array<double, kNumCols> val{};
    for (std::size_t c = 0; c < kNumCols; ++c) {
      const std::string_view f = fields[*pos[c]];
      if (c == kId) continue;
      const auto d = csv::parse_double(f);
      if (!d) throw fail(c, fmt::format("'{}' is not a number", f));
      if (!std::isfinite(*d)) throw fail(c, fmt::format("'{}' is not finite", f));
      val[c] = *d;
    }
    const std::string_view id_field = fields[*pos[kId]];
    const auto id = csv::parse_int(id_field);
    if (!id) throw fail(kId, fmt::format("'{}' is not an integer", id_field));
    if (auto [it, fresh] = id_line.emplace(*id, line_no); !fresh) {
      throw fail(kId, fmt::format("duplicate id {} (first on line {})", *id, it->second));
    }
    if (!(val[kA] > 0.0)) throw fail(kA, fmt::format("semi-axis a = {} must be > 0", val[kA]));
    if (!(val[kB] > 0.0)) throw fail(kB, fmt::format("semi-axis b = {} must be > 0", val[kB]));
    if (val[kFixed] != 0.0 && val[kFixed] != 1.0) {
      throw fail(kFixed, fmt::format("'{}' must be 0 or 1", fields[*pos[kFixed]]));
    }
    Quat q(val[kQw], val[kQx], val[kQy], val[kQz]);
    const double norm = q.norm();
    if (!(std::abs(norm - 1.0) <= kQuatNormTolerance)) {
      throw InputError(fmt::format(
          "{}:{}: column 'qw': quaternion (qw,qx,qy,qz) = ({}, {}, {}, {}) has norm {:.9g}, "
          "which differs from 1 by more than {:g}",
          file, line_no, val[kQw], val[kQx], val[kQy], val[kQz], norm, kQuatNormTolerance));
    }
    if (std::abs(norm - 1.0) > kUnitNormRounding) q.coeffs() /= norm;

    const Vec3 x(val[kX], val[kY], val[kZ]);
    if (pos_c) {
      const std::string_view f = fields[*pos_c];
      const auto c = csv::parse_double(f);
      const auto fail_c = [&](const std::string& what) {
        return InputError(
            fmt::format("{}:{}: column '{}': {}", file, line_no, kParticleColumnC, what));
      };
      if (!c) throw fail_c(fmt::format("'{}' is not a number", f));
      if (!(*c > 0.0) || !std::isfinite(*c)) {
        throw fail_c(fmt::format("semi-axis c = {} must be > 0 and finite", f));
      }
      g.add(*id, Ellipsoid{val[kA], *c, val[kB]}, density, x, q, val[kFixed] == 1.0);
    } else {
      g.add(*id, Spheroid{val[kA], val[kB]}, density, x, q, val[kFixed] == 1.0);
    }
    g.q.back() = q;  // add() normalises again; keep the file's unit quaternion bit for bit
    g.v.back() = Vec3(val[kVx], val[kVy], val[kVz]);
    g.w.back() = Vec3(val[kWx], val[kWy], val[kWz]);
  }
  if (g.size() == 0) {
    throw InputError(
        fmt::format("{}:{}: column 'id': no grain rows after the header", file, header_line));
  }
  return g;
}

}  // namespace sedpack
