// Mid-phase filters. The exact bounding capsule of a prolate spheroid is the segment
// c +- (b - a) u swept by a sphere of radius a: two grains can touch only if their capsules do.
// An oblate spheroid's capsule is its bounding sphere; its slab |u . (x - c)| <= b (b the short
// semi-axis) is the tight part of its bound (slab_apart).
#pragma once

#include <algorithm>
#include <cmath>

#include "sedpack/geometry/types.hpp"

namespace sedpack {

/// Squared distance between segments P(s) = p + s d1 and Q(t) = q + t d2, s, t in [-1, 1]
/// (segments given by centre and half-vector). Handles parallel and degenerate segments.
[[nodiscard]] inline double segment_distance_squared(const Vec3& p, const Vec3& d1, const Vec3& q,
                                                     const Vec3& d2) {
  const Vec3 w = p - q;
  const double a = d1.squaredNorm();
  const double e = d2.squaredNorm();
  const double b = d1.dot(d2);
  const double c = d1.dot(w);
  const double f = d2.dot(w);
  double s = 0.0, t = 0.0;
  constexpr double tiny = 1e-300;
  if (a <= tiny && e <= tiny) {
    return w.squaredNorm();
  }
  if (a <= tiny) {
    t = std::clamp(f / e, -1.0, 1.0);
  } else if (e <= tiny) {
    s = std::clamp(-c / a, -1.0, 1.0);
  } else {
    const double den = a * e - b * b;  // >= 0
    s = den > 1e-14 * a * e ? std::clamp((b * f - c * e) / den, -1.0, 1.0) : 0.0;
    t = (b * s + f) / e;
    if (t < -1.0) {
      t = -1.0;
      s = std::clamp((-b - c) / a, -1.0, 1.0);
    } else if (t > 1.0) {
      t = 1.0;
      s = std::clamp((b - c) / a, -1.0, 1.0);
    }
  }
  return (w + s * d1 - t * d2).squaredNorm();
}

/// True when the capsules (centre c, unit axis u, half-length h, radius rad) are within
/// `margin` of touching. Never rejects a pair of spheroids that touch.
[[nodiscard]] inline bool capsules_overlap(const Vec3& cA, const Vec3& uA, double hA, double radA,
                                           const Vec3& cB, const Vec3& uB, double hB, double radB,
                                           double margin = 0.0) {
  const double reach = radA + radB + margin;
  // Cheap early out (no divisions): every point of a segment lies within its half-length of the
  // centre, so the segments are at least |c_B - c_A| - h_A - h_B apart. Verlet-list pairs beyond
  // the bounding-sphere distance (in the skin) are rejected here.
  const double far = hA + hB + reach;
  const double d2 = (cB - cA).squaredNorm();
  if (d2 >= far * far) {
    return false;
  }
  return segment_distance_squared(cA, hA * uA, cB, hB * uB) < reach * reach;
}

/// True when grain B cannot come within `margin` of grain A because they are apart along A's
/// symmetry axis uA: A lies in the slab |uA . (x - cA)| <= bA, B (semi-axes aB equatorial, bB
/// along uB) in |uA . (x - cB)| <= sqrt(uA^T Q_B uA) = sqrt(aB^2 + (bB^2 - aB^2) (uA . uB)^2), its
/// support half-width; d = cB - cA. A sufficient condition for a gap > margin, never true for a
/// touching pair.
[[nodiscard]] inline bool slab_apart(const Vec3& d, const Vec3& uA, double bA, const Vec3& uB,
                                     double aB, double bB, double margin) {
  const double c = uA.dot(uB);
  const double hB = std::sqrt(aB * aB + (bB * bB - aB * aB) * c * c);
  return std::fabs(uA.dot(d)) > bA + hB + margin;
}

}  // namespace sedpack
