#include "sedpack/analysis/packing.hpp"

#include <fmt/format.h>
#include <omp.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "sedpack/contact/capsule.hpp"
#include "sedpack/contact/floor.hpp"
#include "sedpack/contact/oriented.hpp"
#include "sedpack/contact/perram_wertheim.hpp"
#include "sedpack/engine/shape_policy.hpp"
#include "sedpack/io/atomic_file.hpp"
#include "sedpack/neighbor/cell_grid.hpp"

namespace sedpack {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// A grain is a sphere (no long axis) when a and b agree to 1e-9 relative: the long axis of a
/// sphere is an arbitrary body direction, so it takes no part in orientational averages.
bool is_sphere(const Spheroid& s) {
  return std::fabs(s.b - s.a) <= 1e-9 * std::fabs(s.b);
}

/// Half-height of grain i along z (its extent above and below its centre).
double half_height(const Grains& g, std::size_t i, const Vec3& u) {
  if (g.is_triaxial(i)) {
    return g.ellipsoid(i).support_distance(g.q[i].normalized().toRotationMatrix(), Vec3::UnitZ());
  }
  return g.shape[i].half_height(u);
}

/// Volume of grain i between the planes z_lo and z_hi.
double slab_volume(const Grains& g, std::size_t i, const Vec3& u, double z_lo, double z_hi) {
  if (g.is_triaxial(i)) {
    return g.ellipsoid(i).slab_volume(g.q[i].normalized().toRotationMatrix(), g.x[i].z(), z_lo,
                                      z_hi);
  }
  return g.shape[i].slab_volume(u, g.x[i].z(), z_lo, z_hi);
}

/// Largest profile that is accepted; beyond it the grains' z range is surely corrupt.
constexpr std::int64_t kMaxProfileBins = 10'000'000;

double median(std::vector<double> v) {
  const std::size_t m = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(m), v.end());
  const double hi = v[m];
  if (v.size() % 2 == 1) {
    return hi;
  }
  return 0.5 * (hi + *std::max_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(m)));
}

/// Accumulators of Z and orientation over a set of grains.
struct Tally {
  std::int64_t n = 0;         // grains
  std::int64_t contacts = 0;  // sum of their contact counts
  std::int64_t n_axis = 0;    // non-spherical grains among them
  double cos2 = 0.0;          // sum of cos^2 theta
  double p2 = 0.0;            // sum of P2(cos theta)
  Mat3 uu = Mat3::Zero();     // sum of u u^T
};

}  // namespace

double base_layer_top(const Grains& g, double floor_z) {
  bool any = false;
  double top = -std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < g.size(); ++i) {
    if (g.fixed[i] != 0) {
      any = true;
      top = std::max(top, g.x[i].z() + half_height(g, i, long_axis(g.q[i]).normalized()));
    }
  }
  return any ? top : floor_z;
}

AnalysisResult analyze_packing(const Grains& g, const ContactList& contacts, const PeriodicXY& box,
                               const AnalysisParams& p) {
  if (!(box.lx > 0.0) || !(box.ly > 0.0)) {
    throw std::invalid_argument(
        fmt::format("analysis: box sides must be > 0 (got lx = {}, ly = {})", box.lx, box.ly));
  }
  if (!(p.profile_bin > 0.0) || !std::isfinite(p.profile_bin)) {
    throw std::invalid_argument(
        fmt::format("analysis.profile_bin must be > 0 (got {})", p.profile_bin));
  }
  if (p.slab) {
    if (!((*p.slab)[0] < (*p.slab)[1]) || !std::isfinite((*p.slab)[0]) ||
        !std::isfinite((*p.slab)[1])) {
      throw std::invalid_argument(
          fmt::format("analysis.slab must be [z_lo, z_hi] with z_lo < z_hi "
                      "(got [{}, {}])",
                      (*p.slab)[0], (*p.slab)[1]));
    }
  } else if (!(p.slab_thickness > 0.0) || !std::isfinite(p.slab_thickness)) {
    throw std::invalid_argument(
        fmt::format("analysis.slab_thickness must be > 0 (got {})", p.slab_thickness));
  }

  const std::size_t n = g.size();
  const auto ni = static_cast<std::int64_t>(n);
  AnalysisResult r;

  // --- per-grain geometry and contact counts -------------------------------------------------
  std::vector<Vec3> u(n);
  std::vector<double> H(n);
  bool all_spheres = n > 0;
  std::int64_t n_mobile = 0;
  for (std::size_t i = 0; i < n; ++i) {
    u[i] = long_axis(g.q[i]).normalized();
    H[i] = half_height(g, i, u[i]);
    all_spheres = all_spheres && !g.is_triaxial(i) && is_sphere(g.shape[i]);
    n_mobile += g.fixed[i] == 0 ? 1 : 0;
  }
  r.n_particles = n_mobile;

  // Each force-bearing contact (overlap > 0) counts once for each grain it touches; the floor
  // (j = -1) is not a grain, so a floor contact counts once, for i.
  std::vector<std::int64_t> ncontacts(n, 0);
  for (const ContactRecord& c : contacts) {
    if (c.i < 0 || c.i >= ni || c.j < -1 || c.j >= ni || c.i == c.j) {
      throw std::invalid_argument(fmt::format(
          "analysis: contact ({}, {}) names a grain outside 0..{} (or a grain with itself)", c.i,
          c.j, ni - 1));
    }
    if (!(c.overlap > 0.0)) {
      continue;
    }
    ++ncontacts[static_cast<std::size_t>(c.i)];
    if (c.j >= 0) {
      ++ncontacts[static_cast<std::size_t>(c.j)];
    }
  }

  // --- solid-fraction profile ----------------------------------------------------------------
  // Bins lie on the grid z = k * profile_bin (k integer) from below the lowest grain bottom to
  // above the highest grain top, so the profile of a state does not depend on how it was cut.
  const double bin = p.profile_bin;
  const double area = box.lx * box.ly;
  double z0 = 0.0;
  std::int64_t nb = 0;
  if (n > 0) {
    double zmin = std::numeric_limits<double>::infinity();
    double zmax = -zmin;
    for (std::size_t i = 0; i < n; ++i) {
      zmin = std::min(zmin, g.x[i].z() - H[i]);
      zmax = std::max(zmax, g.x[i].z() + H[i]);
    }
    if (!std::isfinite(zmin) || !std::isfinite(zmax)) {
      throw std::invalid_argument("analysis: a grain has a non-finite height");
    }
    z0 = std::floor(zmin / bin) * bin;
    const double span = (zmax - z0) / bin;
    if (!(span < static_cast<double>(kMaxProfileBins))) {
      throw std::invalid_argument(
          fmt::format("analysis: grains span z in [{}, {}] m, which needs more than {} bins of "
                      "analysis.profile_bin = {} m",
                      zmin, zmax, kMaxProfileBins, bin));
    }
    nb = std::max<std::int64_t>(1, static_cast<std::int64_t>(std::ceil(span)));
  }
  const auto edge = [&](std::int64_t k) { return z0 + static_cast<double>(k) * bin; };
  const auto bin_of = [&](double z) {
    return std::clamp<std::int64_t>(static_cast<std::int64_t>(std::floor((z - z0) / bin)), 0,
                                    nb - 1);
  };
  std::vector<double> bin_volume(static_cast<std::size_t>(nb), 0.0);
  std::vector<Tally> bin_tally(static_cast<std::size_t>(nb));
  for (std::size_t i = 0; i < n; ++i) {
    const double cz = g.x[i].z();
    const std::int64_t k0 = bin_of(cz - H[i]), k1 = bin_of(cz + H[i]);
    for (std::int64_t k = k0; k <= k1; ++k) {
      bin_volume[static_cast<std::size_t>(k)] += slab_volume(g, i, u[i], edge(k), edge(k + 1));
    }
  }
  const auto add_to = [&](Tally& t, std::size_t i) {
    ++t.n;
    t.contacts += ncontacts[i];
    if (g.is_triaxial(i) || !is_sphere(g.shape[i])) {
      const double c = u[i].z();
      ++t.n_axis;
      t.cos2 += c * c;
      t.p2 += 1.5 * c * c - 0.5;
      t.uu += u[i] * u[i].transpose();
    }
  };
  for (std::size_t i = 0; i < n; ++i) {
    if (g.fixed[i] == 0) {
      add_to(bin_tally[static_cast<std::size_t>(bin_of(g.x[i].z()))], i);
    }
  }
  r.profile.resize(static_cast<std::size_t>(nb));
  for (std::int64_t k = 0; k < nb; ++k) {
    const auto ks = static_cast<std::size_t>(k);
    const Tally& t = bin_tally[ks];
    ProfileBin& b = r.profile[ks];
    b.z_lo = edge(k);
    b.z_hi = edge(k + 1);
    b.phi = bin_volume[ks] / (area * bin);
    b.n_centres = t.n;
    b.contact_number = t.n > 0 ? static_cast<double>(t.contacts) / static_cast<double>(t.n) : kNaN;
    b.chi = t.n_axis > 0 ? 1.0 - 3.0 * t.cos2 / static_cast<double>(t.n_axis) : kNaN;
  }

  // --- bed extent ----------------------------------------------------------------------------
  r.bed_bottom = base_layer_top(g);
  r.bed_top = kNaN;
  if (n_mobile > 0) {
    double ztop = -std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < n; ++i) {
      if (g.fixed[i] == 0) {
        ztop = std::max(ztop, g.x[i].z() + H[i]);
      }
    }
    const double len = ztop - r.bed_bottom;
    if (!(len > 0.0)) {
      r.bed_top = ztop;  // degenerate: every mobile grain lies within the base layer
    } else {
      // Bulk value: median of the profile over the bins that hold the middle half (25% to 75%)
      // of the solid volume above bed_bottom. Weighting by volume rather than height keeps a few
      // loose grains far above the bed from dragging the band into empty space; the median
      // ignores the layering next to the base and the loose top.
      const std::int64_t k_bottom = bin_of(r.bed_bottom);
      double above = 0.0;
      for (std::int64_t k = k_bottom; k < nb; ++k) above += bin_volume[static_cast<std::size_t>(k)];
      std::vector<double> mid;
      double cum = 0.0;
      for (std::int64_t k = k_bottom; k < nb; ++k) {
        const double v = bin_volume[static_cast<std::size_t>(k)];
        const double centre = cum + 0.5 * v;
        cum += v;
        if (centre >= 0.25 * above && centre <= 0.75 * above) {
          mid.push_back(r.profile[static_cast<std::size_t>(k)].phi);
        }
      }
      if (mid.empty()) {
        mid.push_back(r.profile[static_cast<std::size_t>(bin_of(r.bed_bottom + 0.5 * len))].phi);
      }
      const double half = 0.5 * median(std::move(mid));
      // Scan down from the top for the first bin at or above half the bulk value; the top is
      // where the line between that bin's centre and the next one up crosses the threshold.
      r.bed_top = ztop;
      for (std::int64_t k = nb - 1; k >= k_bottom; --k) {
        const double phk = r.profile[static_cast<std::size_t>(k)].phi;
        if (phk > 0.0 && phk >= half) {
          const double ck = edge(k) + 0.5 * bin;
          if (k + 1 < nb) {
            const double phn = r.profile[static_cast<std::size_t>(k + 1)].phi;
            r.bed_top = ck + bin * (phk - half) / (phk - phn);  // phn < half <= phk
          } else {
            r.bed_top = ck + 0.5 * bin;
          }
          break;
        }
      }
      r.bed_top = std::max(r.bed_top, r.bed_bottom);
    }
  }

  // --- slab ----------------------------------------------------------------------------------
  if (p.slab) {
    r.slab = *p.slab;
  } else {
    const double midz = 0.5 * (r.bed_bottom + r.bed_top);  // NaN when there is no bed
    r.slab = {midz - 0.5 * p.slab_thickness, midz + 0.5 * p.slab_thickness};
  }
  const double lo = r.slab[0], hi = r.slab[1];

  // Phi: exact volume of every grain (fixed ones too) between the slab planes.
  r.packing_fraction = kNaN;
  if (std::isfinite(lo) && std::isfinite(hi)) {
    double vol = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      vol += slab_volume(g, i, u[i], lo, hi);
    }
    r.packing_fraction = vol / (area * (hi - lo));
  }

  // Z and orientation over the mobile grains with centres in [lo, hi).
  Tally slab;
  std::int64_t n_solid = 0, solid_contacts = 0, max_count = 0;
  r.cos_theta.edges.resize(21);
  for (int k = 0; k <= 20; ++k) {
    r.cos_theta.edges[static_cast<std::size_t>(k)] = static_cast<double>(k) / 20.0;
  }
  r.cos_theta.counts.assign(20, 0);
  std::vector<std::int64_t> count_hist;
  for (std::size_t i = 0; i < n; ++i) {
    const double z = g.x[i].z();
    if (g.fixed[i] != 0 || !(z >= lo && z < hi)) {
      continue;
    }
    add_to(slab, i);
    const std::int64_t c = ncontacts[i];
    if (c >= p.rattler_contacts) {
      ++n_solid;
      solid_contacts += c;
    }
    max_count = std::max(max_count, c);
    if (static_cast<std::size_t>(c) >= count_hist.size()) {
      count_hist.resize(static_cast<std::size_t>(c) + 1, 0);
    }
    ++count_hist[static_cast<std::size_t>(c)];
    if (g.is_triaxial(i) || !is_sphere(g.shape[i])) {
      const double ac = std::fabs(u[i].z());
      const int kb = std::min(19, static_cast<int>(ac * 20.0));
      ++r.cos_theta.counts[static_cast<std::size_t>(kb)];
    }
  }
  r.n_in_slab = slab.n;
  r.contact_number =
      slab.n > 0 ? static_cast<double>(slab.contacts) / static_cast<double>(slab.n) : kNaN;
  r.contact_number_no_rattlers =
      n_solid > 0 ? static_cast<double>(solid_contacts) / static_cast<double>(n_solid) : kNaN;
  count_hist.resize(static_cast<std::size_t>(max_count) + 1, 0);
  r.contact_count.counts = count_hist;
  r.contact_count.edges.resize(count_hist.size() + 1);
  for (std::size_t k = 0; k < r.contact_count.edges.size(); ++k) {
    r.contact_count.edges[k] = static_cast<double>(k);
  }

  // Triaxial grains: the order of each body axis over the triaxial mobile grains in the slab.
  if (g.has_triaxial()) {
    std::array<Tally, 3> axes;
    for (std::size_t i = 0; i < n; ++i) {
      const double z = g.x[i].z();
      if (g.fixed[i] != 0 || !(z >= lo && z < hi) || !g.is_triaxial(i)) continue;
      const Mat3 R = g.q[i].normalized().toRotationMatrix();
      for (int c = 0; c < 3; ++c) {
        const Vec3 e = R.col(c);
        Tally& t = axes[static_cast<std::size_t>(c)];
        ++t.n_axis;
        t.cos2 += e.z() * e.z();
        t.p2 += 1.5 * e.z() * e.z() - 0.5;
        t.uu += e * e.transpose();
      }
    }
    r.body_axes.resize(3);
    for (std::size_t c = 0; c < 3; ++c) {
      const Tally& t = axes[c];
      AxisOrder& o = r.body_axes[c];
      if (t.n_axis == 0) {
        o.chi = o.s2 = o.qzz = kNaN;
        o.director = Vec3::Constant(kNaN);
        continue;
      }
      const double na = static_cast<double>(t.n_axis);
      o.chi = 1.0 - 3.0 * t.cos2 / na;
      o.qzz = t.p2 / na;
      const Eigen::SelfAdjointEigenSolver<Mat3> es(1.5 * t.uu / na - 0.5 * Mat3::Identity());
      o.s2 = es.eigenvalues()(2);
      Vec3 d = es.eigenvectors().col(2).normalized();
      const double key = d.z() != 0.0 ? d.z() : (d.x() != 0.0 ? d.x() : d.y());
      if (key < 0.0) d = -d;
      o.director = d;
    }
  }

  if (!all_spheres) {
    if (slab.n_axis > 0) {
      const double na = static_cast<double>(slab.n_axis);
      r.chi = 1.0 - 3.0 * slab.cos2 / na;
      r.qzz = slab.p2 / na;
      const Mat3 Q = 1.5 * slab.uu / na - 0.5 * Mat3::Identity();
      const Eigen::SelfAdjointEigenSolver<Mat3> es(Q);
      r.s2 = es.eigenvalues()(2);  // ascending order
      Vec3 d = es.eigenvectors().col(2).normalized();
      // The director is an axis: fix its sign so that d_z >= 0 (then d_x, then d_y, on ties).
      const double key = d.z() != 0.0 ? d.z() : (d.x() != 0.0 ? d.x() : d.y());
      if (key < 0.0) {
        d = -d;
      }
      r.director = d;
    } else {
      r.chi = r.qzz = r.s2 = kNaN;
      r.director = Vec3::Constant(kNaN);
    }
  }
  return r;
}

namespace {

/// find_contacts for the grains' shape policy (engine/shape_policy.hpp): the spheroids' narrow
/// phase with the capsule filter, or the triaxial one (3x3 solver, bounding spheres only).
template <ShapePolicy Shape>
ContactList find_contacts_as(const Grains& g, const PeriodicXY& box, double normal_stiffness,
                             double floor_z) {
  constexpr bool kSpheroids = std::same_as<typename Shape::Geometry, Spheroid>;
  const std::size_t n = g.size();
  ContactList out;
  if (n == 0) {
    return out;
  }
  std::vector<typename Shape::Oriented> os(n);
  std::vector<double> bound(n);
  double rb = 0.0, zmin = std::numeric_limits<double>::infinity(), zmax = -zmin;
  for (std::size_t i = 0; i < n; ++i) {
    const auto& geometry = Shape::geometry(g, i);
    Shape::place(os[i], Shape::body(geometry), box.wrap(g.x[i]), g.q[i].normalized(),
                 long_axis(g.q[i]).normalized());
    bound[i] = geometry.bounding_radius();
    rb = std::max(rb, bound[i]);
    zmin = std::min(zmin, os[i].c.z());
    zmax = std::max(zmax, os[i].c.z());
  }
  if (!std::isfinite(zmin) || !std::isfinite(zmax) || !(rb > 0.0)) {
    throw std::invalid_argument("find_contacts: a grain has a non-finite position or bad shape");
  }

  // Cell grid (neighbor/cell_grid.hpp): two grains touch only if their centres are closer than
  // b_i + b_j <= 2 rb, so cells at least 2 rb wide need only the neighbouring cells. The counts
  // are capped (bigger cells stay correct, only slower) so sparse or tall states stay O(N) in
  // memory.
  std::vector<Vec3> centres(n);
  for (std::size_t i = 0; i < n; ++i) centres[i] = os[i].c;
  const CellGrid grid(box, 2.0 * rb, zmin, zmax, 4.0 * static_cast<double>(n) + 64.0);
  const CellIndex index(grid, centres);

  const int nthreads = omp_get_max_threads();
  std::vector<ContactList> found(static_cast<std::size_t>(nthreads));
#pragma omp parallel num_threads(nthreads)
  {
    ContactList& mine = found[static_cast<std::size_t>(omp_get_thread_num())];
#pragma omp for schedule(dynamic, 256)
    for (std::int64_t ii = 0; ii < static_cast<std::int64_t>(n); ++ii) {
      const auto i = static_cast<std::size_t>(ii);
      const auto& A = os[i];
      const bool fixed_i = g.fixed[i] != 0;
      if (!fixed_i) {
        const FloorContact fc = Shape::floor(A, floor_z);
        if (fc.touching) {
          ContactRecord rec;
          rec.i = ii;
          rec.j = -1;
          rec.point = box.wrap(fc.point);
          rec.normal = -Vec3::UnitZ();
          rec.overlap = fc.overlap;
          rec.fn = normal_stiffness * fc.overlap;
          rec.ft = kNaN;
          mine.push_back(rec);
        }
      }
      std::array<std::int32_t, 27> cells;
      const int nn = grid.neighbour_cells(A.c, cells);
      for (int m = 0; m < nn; ++m) {
        for (std::int32_t s = index.start[cells[m]]; s < index.start[cells[m] + 1]; ++s) {
          const auto j = static_cast<std::size_t>(index.items[s]);
          if (j <= i || (fixed_i && g.fixed[j] != 0)) continue;
          auto B = os[j];
          B.c = A.c + box.minimum_image(os[j].c - A.c);
          const double reach = bound[i] + bound[j];
          if ((B.c - A.c).squaredNorm() >= reach * reach) continue;
          if constexpr (kSpheroids) {
            const Spheroid& sa = g.shape[i];
            const Spheroid& sb = g.shape[j];
            if (!capsules_overlap(A.c, A.u, sa.capsule_half_length(), sa.capsule_radius(), B.c, B.u,
                                  sb.capsule_half_length(), sb.capsule_radius())) {
              continue;
            }
          }
          const PWContact pc = Shape::contact(A, B, -1.0, PWSettings{});
          if (!pc.touching || !(pc.overlap > 0.0)) continue;
          ContactRecord rec;
          rec.i = ii;
          rec.j = static_cast<std::int64_t>(j);
          rec.point = box.wrap(pc.point);
          rec.normal = pc.normal;
          rec.overlap = pc.overlap;
          rec.fn = normal_stiffness * pc.overlap;
          rec.ft = kNaN;
          mine.push_back(rec);
        }
      }
    }
  }
  std::size_t total = 0;
  for (const auto& f : found) total += f.size();
  out.reserve(total);
  for (const auto& f : found) out.insert(out.end(), f.begin(), f.end());
  std::sort(out.begin(), out.end(), [](const ContactRecord& x, const ContactRecord& y) {
    return x.i != y.i ? x.i < y.i : x.j < y.j;
  });
  return out;
}

}  // namespace

ContactList find_contacts(const Grains& g, const PeriodicXY& box, double normal_stiffness,
                          double floor_z) {
  if (!(box.lx > 0.0) || !(box.ly > 0.0)) {
    throw std::invalid_argument(
        fmt::format("find_contacts: box sides must be > 0 (got lx = {}, ly = {})", box.lx, box.ly));
  }
  return g.has_triaxial() ? find_contacts_as<EllipsoidShape>(g, box, normal_stiffness, floor_z)
                          : find_contacts_as<SpheroidShape>(g, box, normal_stiffness, floor_z);
}

std::string empty_slab_warning(const AnalysisResult& r) {
  if (r.n_in_slab > 0) return {};
  return fmt::format(
      "the slab [{}, {}] m holds no grain centre (the bed spans [{}, {}] m): its "
      "Phi = {} is not a measurement; check analysis.slab (metres)",
      r.slab[0], r.slab[1], r.bed_bottom, r.bed_top, r.packing_fraction);
}

nlohmann::json analysis_to_json(const AnalysisResult& r) {
  using nlohmann::json;
  const auto num = [](double v) { return std::isfinite(v) ? json(v) : json(nullptr); };
  const auto opt = [&](const std::optional<double>& v) { return v ? num(*v) : json(nullptr); };
  const auto hist = [&](const Histogram& h) {
    json e = json::array(), c = json::array();
    for (double x : h.edges) e.push_back(num(x));
    for (std::int64_t k : h.counts) c.push_back(k);
    return json{{"edges", e}, {"counts", c}};
  };
  json j;
  j["packing_fraction"] = num(r.packing_fraction);
  j["contact_number"] = num(r.contact_number);
  j["contact_number_no_rattlers"] = num(r.contact_number_no_rattlers);
  j["chi"] = opt(r.chi);
  j["s2"] = opt(r.s2);
  j["qzz"] = opt(r.qzz);
  j["bed_bottom"] = num(r.bed_bottom);
  j["bed_top"] = num(r.bed_top);
  j["slab"] = json::array({num(r.slab[0]), num(r.slab[1])});
  j["n_particles"] = r.n_particles;
  j["n_in_slab"] = r.n_in_slab;
  if (r.director && r.director->allFinite()) {
    j["director"] = json::array({r.director->x(), r.director->y(), r.director->z()});
  } else {
    j["director"] = nullptr;
  }
  j["histograms"] = {{"cos_theta", hist(r.cos_theta)}, {"contact_count", hist(r.contact_count)}};
  if (!r.body_axes.empty()) {
    json axes = json::array();
    const char* names[] = {"x", "y", "z"};
    for (std::size_t c = 0; c < r.body_axes.size(); ++c) {
      const AxisOrder& o = r.body_axes[c];
      json d = nullptr;
      if (o.director.allFinite()) d = json::array({o.director.x(), o.director.y(), o.director.z()});
      axes.push_back({{"axis", names[c]},
                      {"chi", num(o.chi)},
                      {"s2", num(o.s2)},
                      {"qzz", num(o.qzz)},
                      {"director", d}});
    }
    j["body_axes"] = axes;
  }
  return j;
}

void write_profile_csv(const AnalysisResult& r, const std::filesystem::path& path) {
  write_file_atomically(path, [&](std::ostream& os) {
    os << "z_lo,z_hi,phi,n_centres,contact_number,chi\n";
    for (const ProfileBin& b : r.profile) {
      // fmt's "{}" is the shortest text that reads back to the same double; NaN is "nan".
      os << fmt::format("{},{},{},{},{},{}\n", b.z_lo, b.z_hi, b.phi, b.n_centres, b.contact_number,
                        b.chi);
    }
  });
}

}  // namespace sedpack
