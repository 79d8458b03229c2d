// Cell grids that cannot overflow: the counts of cells along each axis are computed in double
// and capped (a cell larger than the search reach stays correct, only slower), and a coordinate
// is turned into a cell index by clamping into [0, n - 1] before the conversion, so a grain far
// outside the grid (or a non-finite one) lands in an edge cell instead of out of bounds.
// Used by the one cell grid, neighbor/cell_grid.hpp.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace sedpack {

/// The number of cells of side >= `reach` along an extent: floor(extent / reach), at least 1,
/// at most `cap` (>= 1).
inline std::int64_t cell_count(double extent, double reach, double cap) {
  const double c = std::floor(extent / reach);
  if (!(c >= 1.0)) return 1;
  return static_cast<std::int64_t>(std::min(c, std::max(1.0, std::floor(cap))));
}

/// The cell of coordinate ratio t = (x - origin) / cell_size on an axis of n cells: floor(t)
/// clamped into [0, n - 1]; 0 for NaN.
inline std::int64_t clamped_cell(double t, std::int64_t n) {
  if (!(t > 0.0)) return 0;
  if (t >= static_cast<double>(n - 1)) return n - 1;
  return static_cast<std::int64_t>(t);
}

}  // namespace sedpack
