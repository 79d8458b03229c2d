// The brute-force penetration depth of two convex bodies (the reference of the contact solvers'
// tests): the minimum over unit directions d of the support function of their Minkowski
// difference, h(d) = h_A(d) + h_B(d) - d.r with h_X(d) = sqrt(d^T Q_X d) for an ellipsoid.
// min h > 0 is the penetration depth and its minimiser the contact normal; min h < 0 means the
// bodies are separated (by -min h).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <utility>

#include "sedpack/geometry/types.hpp"

namespace sedpack::testing {

/// Two unit vectors completing u to a right-handed orthonormal frame.
inline void tangent_frame(const Vec3& u, Vec3& e1, Vec3& e2) {
  const Vec3 t = std::fabs(u.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  e1 = u.cross(t).normalized();
  e2 = u.cross(e1);
}

struct DepthRef {
  double depth;  ///< min_d h(d): penetration depth (> 0) or minus the separation (< 0)
  Vec3 normal;   ///< the minimising unit direction (A to B)
};

/// Brute-force min over unit d of h(d) = hA(d) + hB(d) - d.r (hA, hB the support distances of
/// the two bodies about their centres, r from A's centre to B's): Fibonacci sphere sampling
/// (about 3 degrees apart) and a compass search from the best few samples, down to 1e-10 rad.
template <class SupportA, class SupportB>
DepthRef brute_force_depth(const SupportA& hA, const SupportB& hB, const Vec3& r) {
  const auto h = [&](const Vec3& d) { return hA(d) + hB(d) - d.dot(r); };
  constexpr int kSamples = 4000;
  constexpr int kKeep = 6;
  std::array<std::pair<double, Vec3>, kKeep> best;
  best.fill({1e300, Vec3::UnitZ()});
  const double golden = kPi * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < kSamples; ++i) {
    const double z = 1.0 - (2.0 * i + 1.0) / kSamples;
    const double rho = std::sqrt(1.0 - z * z);
    const Vec3 d(rho * std::cos(golden * i), rho * std::sin(golden * i), z);
    const double v = h(d);
    if (v < best.back().first) {
      best.back() = {v, d};
      std::sort(best.begin(), best.end(),
                [](const auto& p, const auto& q) { return p.first < q.first; });
    }
  }
  DepthRef out{1e300, Vec3::UnitZ()};
  for (const auto& [v0, d0] : best) {
    Vec3 d = d0;
    double v = v0;
    for (double step = 0.1; step > 1e-10;) {
      Vec3 e1, e2;
      tangent_frame(d, e1, e2);
      bool moved = false;
      for (int k = 0; k < 8; ++k) {
        const double ang = k * kPi / 4.0;
        const Vec3 trial = (d + step * (std::cos(ang) * e1 + std::sin(ang) * e2)).normalized();
        const double vt = h(trial);
        if (vt < v) {
          v = vt;
          d = trial;
          moved = true;
          break;
        }
      }
      if (!moved) {
        step *= 0.5;
      }
    }
    if (v < out.depth) out = {v, d};
  }
  return out;
}

/// The angle between two vectors, accurate also near 0 and pi.
inline double angle_between(const Vec3& p, const Vec3& q) {
  return std::atan2(p.cross(q).norm(), p.dot(q));
}

}  // namespace sedpack::testing
