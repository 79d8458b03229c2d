// The one spatial hash of sedpack: a grid of cells over the periodic box (x and y periodic, z
// open) that maps a position to its cell and lists the distinct cells around it. The pair list's
// rebuild (neighbor/pair_list.cpp), the contact finder of the analysis (analysis/packing.cpp)
// and the random sequential placement of the setup (setup/initial_state.cpp) all use it; the
// first two store the grains of each cell in a CellIndex (compressed rows, built at once), the
// placement in per-cell lists it appends to.
//
// Cells are at least `reach` on every side, so two points closer than `reach` are in the same or
// in neighbouring cells. The counts of cells are capped (neighbor/cell_index.hpp: a cell larger
// than the reach stays correct, only slower), and a position is clamped into the grid, so a
// point outside the z range (or a non-finite one) lands in an edge cell instead of out of
// bounds; the clamping is monotonic, so points closer than `reach` still land in the same or
// neighbouring cells.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "sedpack/contact/periodic.hpp"
#include "sedpack/neighbor/cell_index.hpp"

namespace sedpack {

class CellGrid {
 public:
  CellGrid() = default;
  /// Cells of side >= reach over the box's x and y and the heights [zmin, zmax], at most about
  /// `max_cells` cells in all (at least one along each axis).
  CellGrid(const PeriodicXY& box, double reach, double zmin, double zmax, double max_cells)
      : box_(box), zmin_(zmin) {
    nx_ = static_cast<int>(cell_count(box.lx, reach, std::sqrt(max_cells)));
    ny_ = static_cast<int>(cell_count(box.ly, reach, std::sqrt(max_cells)));
    const double span = zmax - zmin;
    const double z_cap = max_cells / (static_cast<double>(nx_) * ny_);
    const double nz_plain = std::floor(span / reach) + 1.0;
    const bool z_capped = !(nz_plain <= z_cap);
    nz_ = static_cast<int>(z_capped ? std::max(2.0, std::floor(z_cap)) : nz_plain);
    // Height of a cell: reach, or span / (nz - 1) > reach when the cap applies.
    cz_ = z_capped ? span / (nz_ - 1) : reach;
    cx_ = box.lx / nx_;
    cy_ = box.ly / ny_;
    nox_ = unique_offsets(nx_, ox_);
    noy_ = unique_offsets(ny_, oy_);
  }

  [[nodiscard]] std::size_t size() const {
    return static_cast<std::size_t>(nx_) * static_cast<std::size_t>(ny_) *
           static_cast<std::size_t>(nz_);
  }
  [[nodiscard]] int nx() const { return nx_; }
  [[nodiscard]] int ny() const { return ny_; }
  [[nodiscard]] int nz() const { return nz_; }

  /// The cell coordinates of position p (x and y wrapped into the box, z clamped).
  void coords(const Vec3& p, int& ix, int& iy, int& iz) const {
    const Vec3 w = box_.wrap(p);
    ix = static_cast<int>(clamped_cell(w.x() / cx_, nx_));
    iy = static_cast<int>(clamped_cell(w.y() / cy_, ny_));
    iz = static_cast<int>(clamped_cell((p.z() - zmin_) / cz_, nz_));
  }
  [[nodiscard]] std::int32_t id(int ix, int iy, int iz) const { return (iz * ny_ + iy) * nx_ + ix; }
  [[nodiscard]] std::int32_t cell_of(const Vec3& p) const {
    int ix, iy, iz;
    coords(p, ix, iy, iz);
    return id(ix, iy, iz);
  }

  /// The distinct cells within one cell of p's (at most 27: with fewer than 3 cells along x or
  /// y the periodic offsets -1, 0, 1 would repeat a cell), into `out`; returns their number.
  int neighbour_cells(const Vec3& p, std::array<std::int32_t, 27>& out) const {
    int ix, iy, iz;
    coords(p, ix, iy, iz);
    int n = 0;
    for (int dz = -1; dz <= 1; ++dz) {
      const int jz = iz + dz;
      if (jz < 0 || jz >= nz_) continue;
      for (int sy = 0; sy < noy_; ++sy) {
        const int jy = (iy + oy_[sy] + ny_) % ny_;
        for (int sx = 0; sx < nox_; ++sx) out[n++] = id((ix + ox_[sx] + nx_) % nx_, jy, jz);
      }
    }
    return n;
  }

 private:
  /// The distinct offsets among -1, 0, 1 on a periodic axis of n cells.
  static int unique_offsets(int n, int out[3]) {
    if (n == 1) {
      out[0] = 0;
      return 1;
    }
    if (n == 2) {
      out[0] = 0;
      out[1] = 1;
      return 2;
    }
    out[0] = -1;
    out[1] = 0;
    out[2] = 1;
    return 3;
  }

  PeriodicXY box_{1.0, 1.0};
  double zmin_ = 0.0, cx_ = 1.0, cy_ = 1.0, cz_ = 1.0;
  int nx_ = 1, ny_ = 1, nz_ = 1;
  int ox_[3] = {0, 0, 0}, oy_[3] = {0, 0, 0};
  int nox_ = 1, noy_ = 1;
};

/// The points of each cell of a CellGrid in compressed rows: the points of cell c are
/// items[start[c]] .. items[start[c + 1] - 1], in ascending index.
struct CellIndex {
  std::vector<std::int32_t> start, items;

  CellIndex(const CellGrid& grid, const std::vector<Vec3>& points) {
    const auto n = static_cast<std::int32_t>(points.size());
    std::vector<std::int32_t> cell(points.size());
    start.assign(grid.size() + 1, 0);
    items.resize(points.size());
    for (std::int32_t k = 0; k < n; ++k) {
      cell[k] = grid.cell_of(points[k]);
      ++start[cell[k] + 1];
    }
    for (std::size_t c = 0; c < grid.size(); ++c) start[c + 1] += start[c];
    std::vector<std::int32_t> fill(start.begin(), start.end() - 1);
    for (std::int32_t k = 0; k < n; ++k) items[fill[cell[k]]++] = k;  // ascending within a cell
  }
};

}  // namespace sedpack
