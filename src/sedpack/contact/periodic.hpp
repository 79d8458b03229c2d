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
    d.x() -= lx * nearest_integer(d.x() / lx);
    d.y() -= ly * nearest_integer(d.y() / ly);
    return d;
  }
  /// std::nearbyint(t) (round half to even, sign of zero kept), bit for bit, with the values a
  /// separation of two wrapped positions gives (|t| < 1.5) decided by two compares: without
  /// SSE4.1 (the default x86-64 build) nearbyint is a library call, ~10 ns on every pair.
  [[nodiscard]] static double nearest_integer(double t) {
    if (std::fabs(t) < 1.5) {
      return t > 0.5 ? 1.0 : (t < -0.5 ? -1.0 : std::copysign(0.0, t));
    }
    return std::nearbyint(t);  // far images and NaN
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
