#include "sedpack/setup/initial_state.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <numeric>

#include "sedpack/analysis/packing.hpp"
#include "sedpack/contact/perram_wertheim.hpp"
#include "sedpack/contact/perram_wertheim_3x3.hpp"
#include "sedpack/io/lammps_data.hpp"
#include "sedpack/io/particles_csv.hpp"
#include "sedpack/setup/size_distribution.hpp"

namespace sedpack {

SequentialPlacer::SequentialPlacer(Grains& g, const PeriodicXY& box, double max_radius,
                                   double z_top, std::size_t expected_grains)
    : g_(g), triaxial_(g.has_triaxial()), box_(box) {
  // Cells of side 2 max_radius from just below the floor to z_top; at most about four per grain
  // (the expected ones, those already placed, and a saturated base layer's worth).
  const double r = max_radius;
  const double grains = static_cast<double>(expected_grains + g.size()) + box.lx * box.ly / (r * r);
  grid_ = CellGrid(box, 2.0 * r, -r, std::max(z_top, 2.0 * r), 4.0 * grains + 64.0);
  buckets_.resize(grid_.size());
  for (std::size_t k = 0; k < g_.size(); ++k) insert(k);
}

void SequentialPlacer::insert(std::size_t index) {
  buckets_[static_cast<std::size_t>(grid_.cell_of(g_.x[index]))].push_back(
      static_cast<std::int64_t>(index));
}

bool SequentialPlacer::try_add(std::int64_t id, const Spheroid& shape, double density,
                               const Vec3& pos, const Quat& ori, bool fixed) {
  if (!fits(shape, pos, ori)) return false;
  g_.add(id, shape, density, box_.wrap(pos), ori, fixed);
  insert(g_.size() - 1);
  return true;
}

bool SequentialPlacer::try_add(std::int64_t id, const Ellipsoid& shape, double density,
                               const Vec3& pos, const Quat& ori, bool fixed) {
  if (!fits(shape, pos, ori)) return false;
  g_.add(id, shape, density, box_.wrap(pos), ori, fixed);
  triaxial_ = triaxial_ || g_.is_triaxial(g_.size() - 1);
  insert(g_.size() - 1);
  return true;
}

bool SequentialPlacer::fits(const Ellipsoid& shape, const Vec3& pos, const Quat& ori) const {
  const Vec3 p = box_.wrap(pos);
  const OrientedEllipsoid A(shape, p, ori.toRotationMatrix());
  std::array<std::int32_t, 27> cells;
  const int nc = grid_.neighbour_cells(p, cells);
  for (int m = 0; m < nc; ++m) {
    for (const std::int64_t o : buckets_[static_cast<std::size_t>(cells[m])]) {
      const auto k = static_cast<std::size_t>(o);
      const Vec3 d = box_.minimum_image(g_.x[k] - p);
      const Ellipsoid other = g_.ellipsoid(k);
      const double rr = shape.bounding_radius() + other.bounding_radius();
      if (d.squaredNorm() >= rr * rr) continue;
      const OrientedEllipsoid B(other, p + d, g_.q[k].toRotationMatrix());
      if (perram_wertheim_3x3(A, B).touching) return false;
    }
  }
  return true;
}

bool SequentialPlacer::fits(const Spheroid& shape, const Vec3& pos, const Quat& ori) const {
  if (triaxial_) return fits(Ellipsoid{shape.a, shape.a, shape.b}, pos, ori);
  const Vec3 p = box_.wrap(pos);
  const OrientedSpheroid A(shape, p, long_axis(ori));
  std::array<std::int32_t, 27> cells;
  const int nc = grid_.neighbour_cells(p, cells);
  for (int m = 0; m < nc; ++m) {
    for (const std::int64_t o : buckets_[static_cast<std::size_t>(cells[m])]) {
      const Vec3 d = box_.minimum_image(g_.x[o] - p);
      const double rr = shape.bounding_radius() + g_.shape[o].bounding_radius();
      if (d.squaredNorm() >= rr * rr) continue;
      const OrientedSpheroid B(g_.shape[o], p + d, long_axis(g_.q[o]));
      if (perram_wertheim(A, B).touching) return false;
    }
  }
  return true;
}

namespace {

// What the base layer and the fill ask of a grain shape, for a spheroid (symmetry axis body z)
// and a triaxial ellipsoid (body axes the columns of q's rotation).
double half_height_of(const Spheroid& s, const Quat& q) {
  return s.half_height(long_axis(q));
}
double half_height_of(const Ellipsoid& e, const Quat& q) {
  return e.half_height(q.toRotationMatrix());
}
double footprint_of(const Spheroid& s, const Quat& q) {
  return s.projected_area(long_axis(q), Vec3::UnitZ());
}
double footprint_of(const Ellipsoid& e, const Quat& q) {
  return e.projected_area(q.toRotationMatrix(), Vec3::UnitZ());
}
/// The layer's height unit: a spheroid's equatorial semi-axis, an ellipsoid's shortest one.
double lift_unit(const Spheroid& s) {
  return s.a;
}
double lift_unit(const Ellipsoid& e) {
  return e.inscribed_radius();
}
/// The upright probe of the hole-closing step (add_base_layer_of).
Spheroid hole_probe(const Spheroid& s) {
  return {0.8 * s.inscribed_radius(), s.b};
}
Spheroid hole_probe(const Ellipsoid& e) {
  return {0.8 * e.inscribed_radius(), e.bounding_radius()};
}

template <class Shape>
BaseLayerInfo add_base_layer_of(Grains& g, SequentialPlacer& placer, const Shape& shape,
                                double density, const PeriodicXY& box, Rng& rng,
                                int saturation_failures) {
  BaseLayerInfo info;
  double footprint = 0.0;
  const auto add = [&](const Vec3& pos, const Quat& q) {
    if (!placer.try_add(static_cast<std::int64_t>(g.size()), shape, density, pos, q, true)) {
      return false;
    }
    ++info.count;
    info.top = std::max(info.top, pos.z() + half_height_of(shape, q));
    footprint += footprint_of(shape, q);
    return true;
  };
  // 1. Orientation-first random sequential addition: draw a uniform orientation, then try many
  //    positions for it. (Drawing a new orientation at every attempt would favour upright grains,
  //    whose footprint is smallest, and bias the layer's orientations.)
  constexpr int kPositionsPerOrientation = 400;
  int failures = 0;
  while (failures < saturation_failures / 40 + 1) {
    const Quat q = rng.rotation();
    const double h = half_height_of(shape, q);
    bool placed = false;
    for (int t = 0; t < kPositionsPerOrientation && !placed; ++t) {
      placed = add(Vec3(rng.uniform(0.0, box.lx), rng.uniform(0.0, box.ly),
                        h + rng.uniform(0.0, 0.5 * lift_unit(shape))),
                   q);
    }
    failures = placed ? 0 : failures + 1;
  }
  // 2. Close the holes: wherever an upright probe slightly narrower than the grain's thinnest
  //    section (radius 0.8 r, r the smallest semi-axis: a prolate grain standing up, an oblate
  //    one on its edge) could still stand on the floor, a grain could slip through. Put one
  //    there, at the lowest height where it fits (resting partly on its neighbours): a random
  //    orientation if one fits, else upright.
  const double r_in = shape.inscribed_radius();
  const int nx = std::max(1, static_cast<int>(std::ceil(box.lx / (0.25 * r_in))));
  const int ny = std::max(1, static_cast<int>(std::ceil(box.ly / (0.25 * r_in))));
  const Quat upright = Quat::Identity();
  const Spheroid narrow = hole_probe(shape);
  for (int ix = 0; ix < nx; ++ix) {
    for (int iy = 0; iy < ny; ++iy) {
      const double px = (ix + 0.5) * box.lx / nx, py = (iy + 0.5) * box.ly / ny;
      if (!placer.fits(narrow, Vec3(px, py, narrow.b), upright)) continue;
      bool placed = false;
      for (int level = 0; level <= 16 && !placed; ++level) {
        // bottom from 0 up to 2a above the floor
        const double lift = level * 0.125 * lift_unit(shape);
        for (int t = 0; t < 16 && !placed; ++t) {
          const Quat q = t < 15 ? rng.rotation() : upright;
          placed = add(Vec3(px, py, half_height_of(shape, q) + lift), q);
        }
      }
    }
  }
  info.coverage = footprint / (box.lx * box.ly);
  return info;
}

template <class Shape>
void add_random_fill_of(Grains& g, SequentialPlacer& placer, const std::vector<Shape>& shapes,
                        double density, const PeriodicXY& box, double z_lo, double z_hi, Rng& rng) {
  const auto count = static_cast<std::int64_t>(shapes.size());
  if (count == 0) return;
  if (!(z_hi > z_lo)) {
    throw SetupError(fmt::format(
        "the fill column is empty (grain centres would need z in [{:.4g}, {:.4g}] m): increase "
        "domain.height",
        z_lo, z_hi));
  }
  double volume = 0.0, reach = 0.0;
  for (const Shape& s : shapes) {
    volume += s.volume();
    reach = std::max(reach, s.bounding_radius());
  }
  const double fraction = volume / (box.lx * box.ly * (z_hi - z_lo + 2 * reach));
  // Random sequential addition of spheroids jams near a solid fraction of 0.3-0.38; refuse early.
  if (fraction > 0.3) {
    throw SetupError(fmt::format(
        "particles.count = {} grains would fill {:.0f} % of the column (limit 30 % for random "
        "sequential addition): increase domain.height or domain.width, or lower particles.count",
        count, 100.0 * fraction));
  }
  g.reserve(g.size() + static_cast<std::size_t>(count));  // after the test: count is sane now
  constexpr int kAttemptsPerGrain = 20000;
  for (std::int64_t n = 0; n < count; ++n) {
    int attempt = 0;
    for (; attempt < kAttemptsPerGrain; ++attempt) {
      const Quat q = rng.rotation();
      const Vec3 pos(rng.uniform(0.0, box.lx), rng.uniform(0.0, box.ly), rng.uniform(z_lo, z_hi));
      if (placer.try_add(static_cast<std::int64_t>(g.size()), shapes[static_cast<std::size_t>(n)],
                         density, pos, q, false)) {
        break;
      }
    }
    if (attempt == kAttemptsPerGrain) {
      throw SetupError(fmt::format(
          "the column holds only {} of particles.count = {} grains without overlaps: increase "
          "domain.height or domain.width, or lower particles.count",
          n, count));
    }
  }
}

}  // namespace

BaseLayerInfo add_base_layer(Grains& g, SequentialPlacer& placer, const Spheroid& shape,
                             double density, const PeriodicXY& box, Rng& rng,
                             int saturation_failures) {
  return add_base_layer_of(g, placer, shape, density, box, rng, saturation_failures);
}

BaseLayerInfo add_base_layer(Grains& g, SequentialPlacer& placer, const Ellipsoid& shape,
                             double density, const PeriodicXY& box, Rng& rng,
                             int saturation_failures) {
  return add_base_layer_of(g, placer, shape, density, box, rng, saturation_failures);
}

void add_random_fill(Grains& g, SequentialPlacer& placer, std::int64_t count, const Spheroid& shape,
                     double density, const PeriodicXY& box, double z_lo, double z_hi, Rng& rng) {
  if (count <= 0) return;
  add_random_fill(g, placer, std::vector<Spheroid>(static_cast<std::size_t>(count), shape), density,
                  box, z_lo, z_hi, rng);
}

void add_random_fill(Grains& g, SequentialPlacer& placer, const std::vector<Spheroid>& shapes,
                     double density, const PeriodicXY& box, double z_lo, double z_hi, Rng& rng) {
  add_random_fill_of(g, placer, shapes, density, box, z_lo, z_hi, rng);
}

void add_random_fill(Grains& g, SequentialPlacer& placer, const std::vector<Ellipsoid>& shapes,
                     double density, const PeriodicXY& box, double z_lo, double z_hi, Rng& rng) {
  add_random_fill_of(g, placer, shapes, density, box, z_lo, z_hi, rng);
}

void validate_initial_state(const Grains& g, const Config& cfg, const std::string& file) {
  const double w = cfg.domain.width;
  const double column = std::max(cfg.domain.height, cfg.fluid.column_height);
  const double k_n = cfg.contact.normal_stiffness;
  const auto where = [&](std::size_t k) { return fmt::format("{}: grain id {}", file, g.id[k]); };
  double z_lo = std::numeric_limits<double>::infinity(), z_hi = -z_lo;
  for (std::size_t k = 0; k < g.size(); ++k) {
    // The spheroid's semi-axes (a, b, with c = a) or a triaxial grain's (a, c, b); the names
    // the messages give its longest and shortest.
    const Ellipsoid s = g.ellipsoid(k);
    const bool triaxial = g.is_triaxial(k), oblate = g.shape[k].is_oblate();
    const char* long_name = triaxial ? "a_max" : (oblate ? "a" : "b");
    const char* minor_name = triaxial ? "a_min" : (oblate ? "b" : "a");
    const Vec3& x = g.x[k];
    if (w < 4.0 * s.bounding_radius()) {
      throw SetupError(fmt::format(
          "{}: long semi-axis {} = {} m needs domain.width >= 4 {} = {} m (a grain must not "
          "touch its own periodic image), but domain.width = {} m",
          where(k), long_name, s.bounding_radius(), long_name, 4.0 * s.bounding_radius(), w));
    }
    if (std::abs(x.x()) > kMaxLateralWidths * w || std::abs(x.y()) > kMaxLateralWidths * w) {
      throw SetupError(
          fmt::format("{}: (x, y) = ({}, {}) m is more than {:g} box widths (domain.width "
                      "= {} m) from the box: is the file in metres, or the box?",
                      where(k), x.x(), x.y(), kMaxLateralWidths, w));
    }
    // A mobile centre below the floor would be pushed up through it; a fixed grain may sit
    // partly buried (a rough floor of spheres), down to its own length.
    const double z_min = g.fixed[k] ? -s.bounding_radius() : 0.0;
    if (x.z() < z_min || x.z() > kMaxColumns * column) {
      throw SetupError(
          fmt::format("{}: z = {} m lies outside [{}, {:g} x {} m] (the floor is at z = "
                      "0, a fixed grain may reach its long semi-axis below it; the column is "
                      "max(domain.height, fluid.column_height)): is the file in metres?",
                      where(k), x.z(), z_min, kMaxColumns, column));
    }
    // A grain approaching another head-on at speed v overlaps it by v sqrt(m* / k_n), m* <= m / 2;
    // above the minor semi-axis the two pass through each other. Spin counts by its tip speed.
    const double v_max = s.inscribed_radius() / std::sqrt(0.5 * g.mass[k] / k_n);
    const double v = g.v[k].norm(), tip = g.w[k].norm() * s.bounding_radius();
    if (!(v <= v_max) || !(tip <= v_max)) {
      throw SetupError(
          fmt::format("{}: speed |v| = {:.4g} m/s, tip speed |w| {} = {:.4g} m/s: above "
                      "{:.4g} m/s a head-on contact would overlap by more than the "
                      "minor semi-axis {} = {} m (contact.normal_stiffness = {} N/m)",
                      where(k), v, long_name, tip, v_max, minor_name, s.inscribed_radius(), k_n));
    }
    z_lo = std::min(z_lo, x.z() - s.bounding_radius());
    z_hi = std::max(z_hi, x.z() + s.bounding_radius());
  }
  if ((z_hi - z_lo) / cfg.analysis.profile_bin > 1e6) {
    throw SetupError(
        fmt::format("{}: the grains span z in [{}, {}] m, more than 1e6 bins of "
                    "analysis.profile_bin = {} m",
                    file, z_lo, z_hi, cfg.analysis.profile_bin));
  }
  // Overlaps: the engine stops at once on an overlap above its runaway limit (half the minor
  // semi-axis), so such a state is refused here, naming the grains, instead of being blamed on
  // the time step. A settled packing, even of soft contacts, stays well below it.
  const PeriodicXY box{w, w};
  for (const ContactRecord& c : find_contacts(g, box, k_n)) {
    const auto i = static_cast<std::size_t>(c.i);
    // A spheroid's a; a triaxial grain's shortest semi-axis.
    const auto minor = [&g](std::size_t k) {
      return g.is_triaxial(k) ? g.ellipsoid(k).inscribed_radius() : g.shape[k].a;
    };
    const double a = c.j < 0 ? minor(i) : std::min(minor(i), minor(static_cast<std::size_t>(c.j)));
    if (c.overlap > kMaxInitialOverlap * a) {
      throw SetupError(
          fmt::format("{}: grain id {} overlaps {} by {:.4g} m, {:.1f} % of the minor semi-axis "
                      "(at most {:g} %, where the engine would stop on a runaway overlap): the "
                      "grains must not interpenetrate",
                      file, g.id[i],
                      c.j < 0 ? std::string("the floor")
                              : fmt::format("grain id {}", g.id[static_cast<std::size_t>(c.j)]),
                      c.overlap, 100.0 * c.overlap / a, 100.0 * kMaxInitialOverlap));
    }
  }
}

namespace {

// A random state: the base layer of reference grains `shape` (when domain.base asks for one),
// then the fill's grains, drawn by `draw_fill(rng)` after the base layer, placed largest first
// (by bounding radius; the order among equal ones is the draw order) between the base layer and
// the top of the column, which keep the largest grain `largest` inside; the fill is numbered
// bottom up.
template <class Shape, class DrawFill>
Grains random_state(const Config& cfg, const PeriodicXY& box, const Shape& shape,
                    const Shape& largest, DrawFill draw_fill) {
  Rng rng(cfg.run.seed);
  Grains g;
  SequentialPlacer placer(g, box, std::max(shape.bounding_radius(), largest.bounding_radius()),
                          cfg.domain.height, static_cast<std::size_t>(cfg.particles.count));
  double base_top = 0.0;
  if (cfg.domain.base == BaseKind::RandomLayer) {
    base_top = add_base_layer(g, placer, shape, cfg.particles.density, box, rng).top;
  }
  const double z_lo = base_top + largest.bounding_radius();
  const double z_hi = cfg.domain.height - largest.bounding_radius();
  const std::size_t n_base = g.size();
  std::vector<Shape> shapes = draw_fill(rng);
  std::stable_sort(shapes.begin(), shapes.end(), [](const Shape& x, const Shape& y) {
    return x.bounding_radius() > y.bounding_radius();
  });
  add_random_fill(g, placer, shapes, cfg.particles.density, box, z_lo, z_hi, rng);
  number_bottom_up(g, n_base);
  return g;
}

}  // namespace

Grains make_initial_state(const Config& cfg) {
  const PeriodicXY box{cfg.domain.width, cfg.domain.width};
  if (cfg.particles.initial != "random") {
    // A LAMMPS data file (by its extension) or a particles.csv; the LAMMPS box's lateral size
    // must be the run's (the state is periodic in it).
    Grains g;
    if (is_lammps_data_path(cfg.particles.initial)) {
      LammpsBox lb;
      g = read_lammps_data(cfg.particles.initial, cfg.particles.density, &lb);
      const auto same = [](double a, double b) { return std::abs(a - b) <= 1e-12 * std::abs(b); };
      if (!same(lb.xhi - lb.xlo, box.lx) || !same(lb.yhi - lb.ylo, box.ly)) {
        throw SetupError(fmt::format(
            "{}: the LAMMPS box is {} x {} m laterally, but domain.width = {} m (the state is "
            "periodic in x and y: set domain.width to the box's side)",
            cfg.particles.initial, lb.xhi - lb.xlo, lb.yhi - lb.ylo, box.lx));
      }
    } else {
      g = read_particles_csv(cfg.particles.initial, cfg.particles.density);
    }
    validate_initial_state(g, cfg, cfg.particles.initial);
    for (std::size_t k = 0; k < g.size(); ++k) g.x[k] = box.wrap(g.x[k]);
    g.sync_angmom_from_w();
    return g;
  }
  const ParticleParams& p = cfg.particles;
  if (p.shape == GrainShape::Ellipsoid) {
    // Triaxial grains of particles.axis_ratios, each scaled by its size factor.
    const Ellipsoid shape = fill_ellipsoid(p);
    return random_state(cfg, box, shape, largest_fill_grain(p), [&](Rng& rng) {
      std::vector<Ellipsoid> shapes;
      for (const double f : draw_size_factors(p, p.count, rng)) {
        shapes.push_back(f == 1.0 ? shape : fill_ellipsoid(p, f));
      }
      return shapes;
    });
  }
  // The base layer is of reference grains (particles.equivalent_radius, particles.aspect_ratio);
  // the fill's grains follow particles.size_distribution and particles.mixture_* (docs/CONFIG.md).
  const Spheroid shape = Spheroid::from_equivalent_radius(p.equivalent_radius, p.aspect_ratio);
  return random_state(cfg, box, shape, largest_grain(p), [&](Rng& rng) {
    const std::vector<double> factors = draw_size_factors(p, p.count, rng);
    const std::vector<bool> second = draw_mixture(p, p.count, rng);
    std::vector<Spheroid> shapes;
    shapes.reserve(factors.size());
    for (std::size_t k = 0; k < factors.size(); ++k) {
      const double alpha = second[k] ? p.mixture_aspect_ratio : p.aspect_ratio;
      shapes.push_back(
          factors[k] == 1.0 && !second[k]
              ? shape
              : Spheroid::from_equivalent_radius(p.equivalent_radius * factors[k], alpha));
    }
    return shapes;
  });
}

void number_bottom_up(Grains& g, std::size_t first) {
  std::vector<std::size_t> order(g.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::sort(order.begin() + static_cast<std::ptrdiff_t>(first), order.end(),
            [&g](std::size_t a, std::size_t b) {
              const double za = g.x[a].z(), zb = g.x[b].z();
              return za < zb || (za == zb && a < b);
            });
  g.permute(order);
  for (std::size_t k = first; k < g.size(); ++k) g.id[k] = static_cast<std::int64_t>(k);
}

}  // namespace sedpack
