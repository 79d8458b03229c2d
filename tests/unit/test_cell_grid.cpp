// The one spatial hash (neighbor/cell_grid.hpp) against brute force: every pair of points closer
// than the reach (minimum image in x and y) is found through the neighbour cells, for boxes of
// 1, 2, 3 and more cells across, with the z cap in force, and for points outside the z range;
// the neighbour cells are distinct; CellIndex lists every point once, ascending within a cell.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <random>
#include <set>
#include <vector>

#include "sedpack/neighbor/cell_grid.hpp"
#include "support/random_draws.hpp"

using namespace sedpack;
using sedpack::testing::uniform;

namespace {

struct Case {
  double lx, ly, reach, zlo, zhi, max_cells;
};

}  // namespace

TEST(CellGrid, EveryPairCloserThanTheReachIsInNeighbourCells) {
  std::mt19937_64 rng(31);
  const std::array<Case, 6> cases = {{
      {0.01, 0.01, 0.012, 0.0, 0.05, 1e6},   // one cell across
      {0.02, 0.03, 0.009, 0.0, 0.05, 1e6},   // two and three cells across
      {0.05, 0.05, 0.005, 0.0, 0.05, 1e6},   // plain grid
      {0.05, 0.05, 0.005, 0.0, 0.5, 200.0},  // z capped: taller cells
      {0.05, 0.04, 0.005, 0.0, 0.02, 1e6},   // points above and below the z range (clamped)
      {0.03, 0.03, 0.004, -0.01, 0.03, 50.0},
  }};
  for (const Case& c : cases) {
    const PeriodicXY box{c.lx, c.ly};
    const CellGrid grid(box, c.reach, c.zlo, c.zhi, c.max_cells);
    std::vector<Vec3> pts;
    for (int k = 0; k < 600; ++k) {
      const double span = c.zhi - c.zlo;
      pts.emplace_back(uniform(rng, -c.lx, 2 * c.lx), uniform(rng, -c.ly, 2 * c.ly),
                       uniform(rng, c.zlo - 0.3 * span, c.zhi + 0.3 * span));
    }
    // Clusters, so that many pairs are within the reach.
    for (int k = 0; k < 300; ++k) {
      const Vec3 base = pts[static_cast<std::size_t>(k)];
      pts.push_back(base +
                    c.reach * Vec3(uniform(rng, -1, 1), uniform(rng, -1, 1), uniform(rng, -1, 1)));
    }
    const CellIndex index(grid, pts);
    // CellIndex: every point once, ascending within each cell, in its own cell.
    std::vector<int> seen(pts.size(), 0);
    for (std::size_t cell = 0; cell < grid.size(); ++cell) {
      for (std::int32_t s = index.start[cell]; s < index.start[cell + 1]; ++s) {
        const std::int32_t k = index.items[s];
        ++seen[static_cast<std::size_t>(k)];
        EXPECT_EQ(grid.cell_of(pts[static_cast<std::size_t>(k)]), static_cast<std::int32_t>(cell));
        if (s > index.start[cell]) EXPECT_LT(index.items[s - 1], k);
      }
    }
    for (const int v : seen) ASSERT_EQ(v, 1);
    std::size_t close = 0;
    for (std::size_t a = 0; a < pts.size(); ++a) {
      std::array<std::int32_t, 27> cells;
      const int n = grid.neighbour_cells(pts[a], cells);
      const std::set<std::int32_t> distinct(cells.begin(), cells.begin() + n);
      ASSERT_EQ(distinct.size(), static_cast<std::size_t>(n)) << "a neighbour cell repeats";
      for (std::size_t b = 0; b < pts.size(); ++b) {
        if (box.minimum_image(pts[b] - pts[a]).norm() >= c.reach) continue;
        ++close;
        EXPECT_TRUE(distinct.count(grid.cell_of(pts[b])) == 1)
            << "points " << a << " and " << b << " closer than the reach, not in neighbour cells";
      }
    }
    EXPECT_GT(close, pts.size());  // each point with itself, and the clusters
  }
}
