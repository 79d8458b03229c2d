#include "sedpack/io/xyz.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "sedpack/io/atomic_file.hpp"
#include "sedpack/io/csv_text.hpp"

namespace sedpack {

void write_extended_xyz(const Grains& g, const PeriodicXY& box, const std::filesystem::path& path,
                        double time) {
  const std::size_t n = g.size();
  double z_lo = 0.0, z_top = 0.0, max_b = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    double h = 0.0, bound = 0.0;
    if (g.is_triaxial(i)) {
      const Ellipsoid e = g.ellipsoid(i);
      h = e.support_distance(g.q[i].normalized().toRotationMatrix(), Vec3::UnitZ());
      bound = e.bounding_radius();
    } else {
      h = g.shape[i].half_height(long_axis(g.q[i]));
      bound = g.shape[i].bounding_radius();
    }
    z_lo = std::min(z_lo, g.x[i].z() - h);
    z_top = std::max(z_top, g.x[i].z() + h);
    max_b = std::max(max_b, bound);
  }
  // Margin of one grain length above the top; an empty state still gets a non-degenerate cell.
  const double margin = max_b > 0.0 ? 2.0 * max_b : std::max(box.lx, box.ly);
  const double lz = z_top + margin - z_lo;

  write_file_atomically(path, [&](std::ostream& os) {
    std::string s = fmt::format("{}\n", n);
    s += "Lattice=\"";
    for (double v : {box.lx, 0.0, 0.0, 0.0, box.ly, 0.0, 0.0, 0.0, lz}) {
      csv::append_double(s, v);
      s += ' ';
    }
    s.back() = '"';
    s += " Origin=\"0 0 ";
    csv::append_double(s, z_lo);
    s += fmt::format("\" Properties={} pbc=\"T T F\"", kXyzProperties);
    if (std::isfinite(time)) {
      s += " Time=";
      csv::append_double(s, time);
    }
    s += '\n';
    os << s;
    for (std::size_t i = 0; i < n; ++i) {
      s.clear();
      fmt::format_to(std::back_inserter(s), "G {}", g.id[i]);
      const Quat& q = g.q[i];
      const double a = g.shape[i].a, b = g.shape[i].b, c = g.semi_axis_y(i);
      const double vals[] = {g.x[i].x(), g.x[i].y(), g.x[i].z(), g.v[i].x(), g.v[i].y(),
                             g.v[i].z(), a,          c,          b,          q.x(),
                             q.y(),      q.z(),      q.w()};
      for (double v : vals) {
        s += ' ';
        csv::append_double(s, v);
      }
      s += g.fixed[i] ? " 1 " : " 0 ";
      csv::append_double(s, std::abs(long_axis(q).z()));
      s += '\n';
      os << s;
    }
  });
}

}  // namespace sedpack
