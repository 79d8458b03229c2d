// A box periodic in x and y (side lengths lx, ly), open in z.
#pragma once

#include <cmath>

#include "sedpack/geometry/types.hpp"

namespace sedpack {

struct PeriodicXY {
  double lx = 1.0;  ///< period in x [m]
  double ly = 1.0;  ///< period in y [m]

  /// Minimum-image form of a separation vector (components in [-l/2, l/2]).
  [[nodiscard]] Vec3 minimum_image(Vec3 d) const {
    d.x() -= lx * std::nearbyint(d.x() / lx);
    d.y() -= ly * std::nearbyint(d.y() / ly);
    return d;
  }
  /// Position wrapped into [0, lx) x [0, ly).
  [[nodiscard]] Vec3 wrap(Vec3 p) const {
    p.x() -= lx * std::floor(p.x() / lx);
    p.y() -= ly * std::floor(p.y() / ly);
    if (p.x() >= lx) p.x() -= lx;  // guards rounding of values just below 0
    if (p.y() >= ly) p.y() -= ly;
    return p;
  }
};

}  // namespace sedpack
