// A box periodic in x and y (side lengths lx, ly), open in z.
#pragma once

#include <cmath>

#include "sedpack/geometry/forced_inline.hpp"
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
    // Inside already (every grain on almost every step): p unchanged, which is what the general
    // formula gives too (floor of a quotient in [0, 1) is 0, and p - 0 = p), without its two
    // divisions and floor calls. (The two differ only for p = -0, which the formula turns into
    // +0, and for p the largest double below l, whose quotient may round up to 1.)
    if (p.x() >= 0.0 && p.x() < lx && p.y() >= 0.0 && p.y() < ly) return p;
    p.x() -= lx * std::floor(p.x() / lx);
    p.y() -= ly * std::floor(p.y() / ly);
    if (p.x() >= lx) p.x() -= lx;  // guards rounding of values just below 0
    if (p.y() >= ly) p.y() -= ly;
    return p;
  }
};

/// std::nearbyint(x) in the default rounding mode (nearest, ties to even; the sign of x kept)
/// for |x| < 2^51, without a libm call (on x86-64 without SSE4.1 std::nearbyint is one): adding
/// and subtracting 1.5 * 2^52 leaves x rounded to an integer, copysign restores the sign of a zero.
[[nodiscard]] inline double nearbyint_small(double x) {
  constexpr double kShift = 0x1.8p52;
  return std::copysign((x + kShift) - kShift, x);
}

/// The pair loop's minimum image: PeriodicXY::minimum_image with the reciprocal periods cached,
/// so no division and no libm call per separation. The image index is nearbyint(d / l) in the
/// reference and nearbyint(d * (1 / l)) here; the two quotients differ by at most an ulp or two,
/// so the index, and with it the whole result, is the same bit for bit except when d / l is within
/// that of a half-integer, i.e. for separations of (almost exactly) l/2 whose two images are
/// equally far. The engine only uses boxes at least two cut-off distances wide (the config
/// demands width >= 4 b), where such separations are rejected with either image.
struct MinimumImage {
  double lx = 1.0, ly = 1.0, ilx = 1.0, ily = 1.0;
  MinimumImage() = default;
  explicit MinimumImage(const PeriodicXY& box)
      : lx(box.lx), ly(box.ly), ilx(1.0 / box.lx), ily(1.0 / box.ly) {}
  // Built from scalars, and inlined: returning a by-value argument after two scalar stores made
  // GCC copy it with a 16-byte load that cannot be forwarded from those stores (a stall of about
  // 20 cycles per call in the pair loop).
  [[nodiscard]] SEDPACK_ALWAYS_INLINE Vec3 operator()(const Vec3& d) const {
    return {d.x() - lx * nearbyint_small(d.x() * ilx), d.y() - ly * nearbyint_small(d.y() * ily),
            d.z()};
  }
};

}  // namespace sedpack
