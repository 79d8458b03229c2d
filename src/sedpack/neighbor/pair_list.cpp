#include "sedpack/neighbor/pair_list.hpp"

#include <omp.h>

#include <algorithm>
#include <array>
#include <cmath>

#include "sedpack/contact/capsule.hpp"
#include "sedpack/neighbor/cell_grid.hpp"

namespace sedpack {

namespace {

using PairVec = std::vector<std::pair<std::int32_t, std::int32_t>>;

/// The list's criterion for a pair whose minimum-image separation is d (b relative to a):
/// bounding spheres closer than skin, then bounding capsules closer than skin, then, when one of
/// the two is oblate, the slabs of the oblate ones closer than skin.
bool in_list(const PairShapes& sh, const std::vector<Vec3>& u, std::int32_t a, std::int32_t b,
             const Vec3& d, double skin) {
  const double cut = sh.radius[a] + sh.radius[b] + skin;
  if (!(d.squaredNorm() < cut * cut &&
        capsules_overlap(Vec3::Zero(), u[a], sh.half_length[a], sh.cap_radius[a], d, u[b],
                         sh.half_length[b], sh.cap_radius[b], skin))) {
    return false;
  }
  if (sh.axial[a] < sh.equatorial[a] &&
      slab_apart(d, u[a], sh.axial[a], u[b], sh.equatorial[b], sh.axial[b], skin)) {
    return false;
  }
  return !(sh.axial[b] < sh.equatorial[b] &&
           slab_apart(-d, u[b], sh.axial[b], u[a], sh.equatorial[a], sh.axial[a], skin));
}

std::vector<Vec3> long_axes(const Grains& g) {
  std::vector<Vec3> u(g.size());
  for (std::size_t k = 0; k < g.size(); ++k) u[k] = long_axis(g.q[k]);
  return u;
}

}  // namespace

PairShapes::PairShapes(const Grains& g) {
  for (std::size_t k = 0; k < g.size(); ++k) {
    const Spheroid& s = g.shape[k];
    if (g.is_triaxial(k)) {
      // A triaxial grain is bounded by its bounding sphere: no capsule, no slab, and turning
      // moves no point of the bound.
      const Ellipsoid e = g.ellipsoid(k);
      radius.push_back(e.bounding_radius());
      half_length.push_back(0.0);
      cap_radius.push_back(e.bounding_radius());
      inner_radius.push_back(e.inscribed_radius());
      turn_lever.push_back(0.0);
      equatorial.push_back(e.bounding_radius());
      axial.push_back(e.bounding_radius());
      continue;
    }
    radius.push_back(s.bounding_radius());
    half_length.push_back(s.capsule_half_length());
    cap_radius.push_back(s.capsule_radius());
    inner_radius.push_back(s.inscribed_radius());
    turn_lever.push_back(sedpack::turn_lever(s));
    equatorial.push_back(s.a);
    axial.push_back(s.b);
  }
}

PairVec cell_list_pairs(const Grains& g, const PeriodicXY& box, const PairShapes& shapes,
                        double skin) {
  const std::vector<double>& radius = shapes.radius;
  const auto n = static_cast<std::int32_t>(g.size());
  PairVec out;
  if (n < 2) {
    return out;
  }
  double rmax = 0.0, zmin = g.x[0].z(), zmax = g.x[0].z();
  for (std::int32_t k = 0; k < n; ++k) {
    rmax = std::max(rmax, radius[k]);
    zmin = std::min(zmin, g.x[k].z());
    zmax = std::max(zmax, g.x[k].z());
  }
  const double reach = 2.0 * rmax + skin;
  // Cells of side >= reach; at most about 4n + 64 of them in all (neighbor/cell_grid.hpp), so a
  // sparse or very tall state (a grain far above the bed) costs O(n) memory, never an overflow.
  // Below the caps the grid is the plain one of side reach. The list is the same for any grid:
  // candidates are tested exactly, and each grain's partners are sorted.
  const CellGrid grid(box, reach, zmin, zmax, 4.0 * static_cast<double>(n) + 64.0);
  const CellIndex index(grid, g.x);
  const std::vector<Vec3> u = long_axes(g);

  const int nthreads = n >= 256 ? omp_get_max_threads() : 1;
  std::vector<PairVec> local(nthreads);
#pragma omp parallel num_threads(nthreads) if (n >= 256)
  {
    const int t = omp_get_thread_num(), nt = omp_get_num_threads();
    // Contiguous ranges of i in thread order: concatenation below is sorted by (i, j) whatever nt.
    const std::int32_t lo = static_cast<std::int32_t>(static_cast<std::int64_t>(n) * t / nt);
    const std::int32_t hi = static_cast<std::int32_t>(static_cast<std::int64_t>(n) * (t + 1) / nt);
    PairVec& mine = local[t];
    std::vector<std::int32_t> js;
    for (std::int32_t a = lo; a < hi; ++a) {
      js.clear();
      std::array<std::int32_t, 27> cells;
      const int nc = grid.neighbour_cells(g.x[a], cells);
      for (int m = 0; m < nc; ++m) {
        for (std::int32_t s = index.start[cells[m]]; s < index.start[cells[m] + 1]; ++s) {
          const std::int32_t b = index.items[s];
          if (b <= a || (g.fixed[a] && g.fixed[b])) continue;
          if (in_list(shapes, u, a, b, box.minimum_image(g.x[b] - g.x[a]), skin)) {
            js.push_back(b);
          }
        }
      }
      std::sort(js.begin(), js.end());
      for (const std::int32_t b : js) mine.emplace_back(a, b);
    }
  }
  std::size_t total = 0;
  for (const auto& l : local) total += l.size();
  out.reserve(total);
  for (const auto& l : local) out.insert(out.end(), l.begin(), l.end());
  return out;
}

PairVec brute_force_pairs(const Grains& g, const PeriodicXY& box, const PairShapes& shapes,
                          double skin) {
  PairVec out;
  const auto n = static_cast<std::int32_t>(g.size());
  const std::vector<Vec3> u = long_axes(g);
  for (std::int32_t a = 0; a < n; ++a) {
    for (std::int32_t b = a + 1; b < n; ++b) {
      if (g.fixed[a] && g.fixed[b]) continue;
      if (in_list(shapes, u, a, b, box.minimum_image(g.x[b] - g.x[a]), skin)) {
        out.emplace_back(a, b);
      }
    }
  }
  return out;
}

bool PairList::stale(const Grains& g, const PeriodicXY& box, const PairShapes& shapes,
                     double skin) const {
  if (x_ref.size() != g.size() || u_ref.size() != g.size()) return true;
  const auto n = static_cast<std::int64_t>(g.size());
  int moved = 0;
#pragma omp parallel for reduction(| : moved) schedule(static) if (n >= 256)
  for (std::int64_t k = 0; k < n; ++k) {
    if (grain_motion(box.minimum_image(g.x[k] - x_ref[k]), long_axis(g.q[k]), u_ref[k],
                     shapes.turn_lever[k], shapes.radius[k], skin)
            .stale) {
      moved = 1;
    }
  }
  return moved != 0;
}

void PairList::rebuild(const Grains& g, const PeriodicXY& box, const PairShapes& shapes,
                       double skin) {
  const auto pairs = cell_list_pairs(g, box, shapes, skin);
  std::vector<std::int32_t> ni(pairs.size()), nj(pairs.size());
  std::vector<double> nl(pairs.size(), -1.0);
  std::vector<Vec3> ns(pairs.size(), Vec3::Zero());
  // Merge: both lists are sorted by (i, j).
  std::size_t o = 0;
  for (std::size_t p = 0; p < pairs.size(); ++p) {
    ni[p] = pairs[p].first;
    nj[p] = pairs[p].second;
    while (o < i.size() && (i[o] < ni[p] || (i[o] == ni[p] && j[o] < nj[p]))) ++o;
    if (o < i.size() && i[o] == ni[p] && j[o] == nj[p]) {
      nl[p] = lambda[o];
      ns[p] = spring[o];
    }
  }
  i = std::move(ni);
  j = std::move(nj);
  lambda = std::move(nl);
  spring = std::move(ns);
  gap.assign(i.size(), -1.0);
  build_incidence(g.size());
  x_ref = g.x;
  u_ref = long_axes(g);
  ++builds;
}

void PairList::build_incidence(std::size_t n_grains) {
  offset.assign(n_grains + 1, 0);
  for (std::size_t p = 0; p < i.size(); ++p) {
    ++offset[i[p] + 1];
    ++offset[j[p] + 1];
  }
  for (std::size_t k = 0; k < n_grains; ++k) offset[k + 1] += offset[k];
  incident.assign(offset[n_grains], 0);
  std::vector<std::int32_t> fill(offset.begin(), offset.end() - 1);
  for (std::size_t p = 0; p < i.size(); ++p) {
    incident[fill[i[p]]++] = static_cast<std::int32_t>(p);
    incident[fill[j[p]]++] = static_cast<std::int32_t>(p);
  }
}

}  // namespace sedpack
