#include "sedpack/io/lammps_data.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include "sedpack/io/atomic_file.hpp"
#include "sedpack/io/csv_text.hpp"

namespace sedpack {

namespace fs = std::filesystem;

namespace {

constexpr int kMobileType = 1;
constexpr int kFixedType = 2;

/// Whitespace-separated fields of a line without its trailing '#' comment.
std::vector<std::string_view> fields_of(std::string_view line) {
  if (const auto hash = line.find('#'); hash != std::string_view::npos) line = line.substr(0, hash);
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
    std::size_t j = i;
    while (j < line.size() && line[j] != ' ' && line[j] != '\t' && line[j] != '\r') ++j;
    if (j > i) out.push_back(line.substr(i, j - i));
    i = j;
  }
  return out;
}

std::string g17(double v) {
  return fmt::format("{:.17g}", v);
}

}  // namespace

bool is_lammps_data_path(const fs::path& path) {
  const std::string ext = path.extension().string();
  return ext == ".data" || ext == ".lmp" || ext == ".lammps";
}

void write_lammps_data(const Grains& g, const PeriodicXY& box, const fs::path& path) {
  // The box's z range: every grain's bounding sphere (a prolate spheroid's b), and room above.
  double zlo = 0.0, zhi = 0.0, bmax = 0.0;
  for (std::size_t k = 0; k < g.size(); ++k) {
    const double r = g.ellipsoid(k).bounding_radius();
    zlo = std::min(zlo, g.x[k].z() - r);
    zhi = std::max(zhi, g.x[k].z() + r);
    bmax = std::max(bmax, r);
  }
  zhi += 2.0 * bmax;
  write_file_atomically(path, [&](std::ostream& os) {
    os << "LAMMPS data file from sedpack (atom_style ellipsoid, units si; type 1 mobile, 2 fixed; "
          "LAMMPS id = sedpack id + 1)\n\n";
    os << g.size() << " atoms\n" << g.size() << " ellipsoids\n2 atom types\n\n";
    os << "0 " << g17(box.lx) << " xlo xhi\n0 " << g17(box.ly) << " ylo yhi\n"
       << g17(zlo) << ' ' << g17(zhi) << " zlo zhi\n";
    // Masses are required by LAMMPS's read_data for every type only in styles without a
    // per-atom mass; atom_style ellipsoid takes the density per atom instead.
    os << "\nAtoms # ellipsoid\n\n";
    for (std::size_t k = 0; k < g.size(); ++k) {
      const double volume = g.is_triaxial(k) ? g.ellipsoid(k).volume() : g.shape[k].volume();
      const double density = g.mass[k] / volume;
      os << g.id[k] + 1 << ' ' << (g.fixed[k] ? kFixedType : kMobileType) << " 1 " << g17(density)
         << ' ' << g17(g.x[k].x()) << ' ' << g17(g.x[k].y()) << ' ' << g17(g.x[k].z()) << '\n';
    }
    os << "\nEllipsoids\n\n";
    for (std::size_t k = 0; k < g.size(); ++k) {
      // LAMMPS's shape is the three diameters along body x, y, z: 2a, 2c, 2b.
      const double a2 = 2.0 * g.shape[k].a, c2 = 2.0 * g.semi_axis_y(k), b2 = 2.0 * g.shape[k].b;
      const Quat& q = g.q[k];
      os << g.id[k] + 1 << ' ' << g17(a2) << ' ' << g17(c2) << ' ' << g17(b2) << ' ' << g17(q.w())
         << ' ' << g17(q.x()) << ' ' << g17(q.y()) << ' ' << g17(q.z()) << '\n';
    }
    os << "\nVelocities\n\n";
    for (std::size_t k = 0; k < g.size(); ++k) {
      // Angular momentum in the lab frame: L = R I_body R^T w.
      const Vec3 l = g.q[k] * g.inertia[k].cwiseProduct(g.q[k].conjugate() * g.w[k]);
      os << g.id[k] + 1 << ' ' << g17(g.v[k].x()) << ' ' << g17(g.v[k].y()) << ' '
         << g17(g.v[k].z()) << ' ' << g17(l.x()) << ' ' << g17(l.y()) << ' ' << g17(l.z()) << '\n';
    }
  });
}

Grains read_lammps_data(const fs::path& path, double density, LammpsBox* box_out) {
  const std::string file = path.string();
  constexpr std::uint64_t kMaxBytes = std::uint64_t{1} << 30;
  const std::string text = csv::read_file_text(file, kMaxBytes);
  const std::vector<std::string_view> lines = csv::split_lines(text);
  const auto fail = [&](std::size_t li, const std::string& what) {
    return InputError(fmt::format("{}:{}: {}", file, li + 1, what));
  };
  const auto number = [&](std::size_t li, std::string_view f, const char* what) {
    const auto v = csv::parse_double(f);
    if (!v || !std::isfinite(*v)) {
      throw fail(li, fmt::format("{} '{}' is not a finite number", what, f));
    }
    return *v;
  };
  const auto integer = [&](std::size_t li, std::string_view f, const char* what) {
    const auto v = csv::parse_int(f);
    if (!v) throw fail(li, fmt::format("{} '{}' is not an integer", what, f));
    return *v;
  };

  // --- header (the first line is a title, skipped as LAMMPS does) ---
  std::optional<std::int64_t> n_atoms, n_ellipsoids;
  std::int64_t n_types = 0;
  LammpsBox box;
  bool have_x = false, have_y = false, have_z = false;
  std::size_t li = 1;
  for (; li < lines.size(); ++li) {
    const auto f = fields_of(lines[li]);
    if (f.empty()) continue;
    if (f.size() == 2 && f[1] == "atoms") {
      n_atoms = integer(li, f[0], "atom count");
    } else if (f.size() == 2 && f[1] == "ellipsoids") {
      n_ellipsoids = integer(li, f[0], "ellipsoid count");
    } else if (f.size() == 3 && f[1] == "atom" && f[2] == "types") {
      n_types = integer(li, f[0], "atom type count");
    } else if (f.size() == 4 && f[2] == "xlo" && f[3] == "xhi") {
      box.xlo = number(li, f[0], "xlo");
      box.xhi = number(li, f[1], "xhi");
      have_x = true;
    } else if (f.size() == 4 && f[2] == "ylo" && f[3] == "yhi") {
      box.ylo = number(li, f[0], "ylo");
      box.yhi = number(li, f[1], "yhi");
      have_y = true;
    } else if (f.size() == 4 && f[2] == "zlo" && f[3] == "zhi") {
      box.zlo = number(li, f[0], "zlo");
      box.zhi = number(li, f[1], "zhi");
      have_z = true;
    } else if (f.size() >= 4 && f[3] == "xy") {
      throw fail(li, "a triclinic box (xy xz yz) is not supported: sedpack's box is orthogonal");
    } else if (f.size() == 1 && std::isalpha(static_cast<unsigned char>(f[0][0]))) {
      break;  // the first section keyword
    } else if (f.size() >= 2 && csv::parse_int(f[0]) == std::int64_t{0}) {
      continue;  // "0 bonds", "0 bond types", ...: nothing of that kind
    } else {
      throw fail(li, fmt::format("unsupported header line '{}' (sedpack reads atoms, "
                                 "ellipsoids, atom types and the box)",
                                 csv::trim(lines[li])));
    }
  }
  if (!n_atoms || *n_atoms <= 0) throw fail(0, "no 'N atoms' line with N > 0 in the header");
  if (!n_ellipsoids || *n_ellipsoids != *n_atoms) {
    throw fail(0, fmt::format("the header says {} ellipsoids for {} atoms: every atom must be an "
                              "ellipsoid (atom_style ellipsoid)",
                              n_ellipsoids.value_or(0), *n_atoms));
  }
  if (!have_x || !have_y || !have_z) throw fail(0, "the header lacks xlo xhi, ylo yhi or zlo zhi");
  if (n_types < 1 || n_types > 2) {
    throw fail(0,
               fmt::format("{} atom types: sedpack reads type 1 (mobile) and 2 (fixed)", n_types));
  }
  const auto n = static_cast<std::size_t>(*n_atoms);

  // --- sections ---
  struct Atom {
    std::int64_t id = 0;
    bool fixed = false;
    Vec3 x;
    std::size_t line = 0;
  };
  struct Shape {
    double sx = 0, sy = 0, sz = 0;
    Quat q;
    std::size_t line = 0;
  };
  std::vector<Atom> atoms;
  std::unordered_map<std::int64_t, Shape> shapes;
  std::unordered_map<std::int64_t, std::pair<Vec3, Vec3>> velocities;
  while (li < lines.size()) {
    const auto head = fields_of(lines[li]);
    if (head.empty()) {
      ++li;
      continue;
    }
    const std::string name(head[0]);
    const std::size_t section_line = li;
    if (name != "Atoms" && name != "Ellipsoids" && name != "Velocities" && name != "Masses") {
      throw fail(li, fmt::format("unsupported section '{}' (sedpack reads Atoms, Ellipsoids, "
                                 "Velocities and Masses)",
                                 name));
    }
    if (name == "Atoms") {
      // "Atoms # ellipsoid": the style hint, when present, must be ellipsoid.
      const auto hash = lines[li].find('#');
      if (hash != std::string_view::npos) {
        const auto hint = fields_of(lines[li].substr(hash + 1));
        if (!hint.empty() && hint[0] != "ellipsoid") {
          throw fail(li, fmt::format("Atoms section of style '{}': sedpack reads atom_style "
                                     "ellipsoid",
                                     hint[0]));
        }
      }
    }
    ++li;  // LAMMPS skips the line after a section keyword (blank by convention)
    if (li < lines.size() && !fields_of(lines[li]).empty()) {
      throw fail(li, fmt::format("expected a blank line after '{}'", name));
    }
    ++li;
    const std::size_t rows = name == "Masses" ? static_cast<std::size_t>(n_types) : n;
    for (std::size_t r = 0; r < rows; ++r, ++li) {
      if (li >= lines.size()) {
        throw fail(section_line,
                   fmt::format("section {} ends after {} of {} lines", name, r, rows));
      }
      const auto f = fields_of(lines[li]);
      if (name == "Masses") continue;
      if (name == "Atoms") {
        if (f.size() != 7 && f.size() != 10) {
          throw fail(li, fmt::format("{} fields; an ellipsoid atom is 'atom-ID atom-type "
                                     "ellipsoidflag density x y z' (and optionally 3 image flags)",
                                     f.size()));
        }
        Atom a;
        a.line = li;
        a.id = integer(li, f[0], "atom-ID");
        if (a.id < 1) throw fail(li, fmt::format("atom-ID {} must be >= 1", a.id));
        const auto type = integer(li, f[1], "atom-type");
        if (type != kMobileType && type != kFixedType) {
          throw fail(li, fmt::format("atom-type {}: sedpack reads 1 (mobile) or 2 (fixed)", type));
        }
        a.fixed = type == kFixedType;
        if (integer(li, f[2], "ellipsoidflag") != 1) {
          throw fail(li, "ellipsoidflag must be 1: every sedpack grain is an ellipsoid");
        }
        const double rho = number(li, f[3], "density");
        if (!(rho > 0.0)) throw fail(li, fmt::format("density {} must be > 0", rho));
        if (density <= 0.0) density = rho;  // the file's own, the same for every atom
        if (!(std::abs(rho - density) <= 1e-9 * density)) {
          throw fail(li, fmt::format("density {} differs from particles.density = {} (sedpack "
                                     "grains share one density: set particles.density)",
                                     rho, density));
        }
        a.x = Vec3(number(li, f[4], "x") - box.xlo, number(li, f[5], "y") - box.ylo,
                   number(li, f[6], "z"));
        if (f.size() == 10 && integer(li, f[9], "image flag iz") != 0) {
          throw fail(li, "image flag iz must be 0: the box is not periodic in z");
        }
        atoms.push_back(a);
      } else if (name == "Ellipsoids") {
        if (f.size() != 8) {
          throw fail(li, fmt::format("{} fields; an ellipsoid is 'atom-ID shapex shapey shapez "
                                     "quatw quati quatj quatk'",
                                     f.size()));
        }
        Shape s;
        s.line = li;
        const auto id = integer(li, f[0], "atom-ID");
        s.sx = number(li, f[1], "shapex");
        s.sy = number(li, f[2], "shapey");
        s.sz = number(li, f[3], "shapez");
        s.q = Quat(number(li, f[4], "quatw"), number(li, f[5], "quati"), number(li, f[6], "quatj"),
                   number(li, f[7], "quatk"));
        if (!shapes.emplace(id, s).second) {
          throw fail(li, fmt::format("atom-ID {} has a second Ellipsoids line", id));
        }
      } else {
        if (f.size() != 7) {
          throw fail(li, fmt::format("{} fields; an ellipsoid's velocity is 'atom-ID vx vy vz "
                                     "lx ly lz'",
                                     f.size()));
        }
        const auto id = integer(li, f[0], "atom-ID");
        velocities[id] = {
            Vec3(number(li, f[1], "vx"), number(li, f[2], "vy"), number(li, f[3], "vz")),
            Vec3(number(li, f[4], "lx"), number(li, f[5], "ly"), number(li, f[6], "lz"))};
      }
    }
  }
  if (atoms.size() != n) throw fail(0, fmt::format("no Atoms section ({} atoms declared)", n));

  Grains g;
  g.reserve(n);
  std::unordered_map<std::int64_t, std::size_t> seen;
  for (const Atom& a : atoms) {
    if (!seen.emplace(a.id, a.line).second) {
      throw fail(a.line, fmt::format("atom-ID {} appears twice in Atoms", a.id));
    }
    const auto it = shapes.find(a.id);
    if (it == shapes.end())
      throw fail(a.line, fmt::format("atom-ID {} has no Ellipsoids line", a.id));
    const Shape& s = it->second;
    if (!(s.sx > 0.0) || !(s.sy > 0.0) || !(s.sz > 0.0)) {
      throw fail(s.line, fmt::format("shape ({}, {}, {}): the three diameters along body x, y and "
                                     "z must be > 0 (a point particle is not a sedpack grain)",
                                     s.sx, s.sy, s.sz));
    }
    Quat q = s.q;
    const double norm = q.norm();
    if (!(std::abs(norm - 1.0) <= 1e-6)) {
      throw fail(s.line,
                 fmt::format("quaternion norm {:.9g} differs from 1 by more than 1e-6", norm));
    }
    if (std::abs(norm - 1.0) > 4.0 * std::numeric_limits<double>::epsilon()) q.coeffs() /= norm;
    // shapex = shapey: a spheroid about body z; otherwise a triaxial grain (Grains::c = shapey/2).
    if (s.sx == s.sy) {
      g.add(a.id - 1, Spheroid{0.5 * s.sx, 0.5 * s.sz}, density, a.x, q, a.fixed);
    } else {
      g.add(a.id - 1, Ellipsoid{0.5 * s.sx, 0.5 * s.sy, 0.5 * s.sz}, density, a.x, q, a.fixed);
    }
    g.q.back() = q;
    if (const auto v = velocities.find(a.id); v != velocities.end()) {
      g.v.back() = v->second.first;
      // w = R I^-1 R^T L
      g.w.back() = q * (q.conjugate() * v->second.second).cwiseQuotient(g.inertia.back());
      if (!g.w.back().allFinite()) {
        throw fail(s.line, fmt::format("atom-ID {}: its angular momentum gives a non-finite "
                                       "angular velocity (a shape too small for its moment of "
                                       "inertia to be represented)",
                                       a.id));
      }
    }
  }
  if (box_out) *box_out = box;
  return g;
}

}  // namespace sedpack
