// Ellipsoid-ellipsoid contact geometry by the Perram-Wertheim contact function
// (Perram & Wertheim, J. Comput. Phys. 58 (1985) 409; Donev, Torquato & Stillinger,
// J. Comput. Phys. 202 (2005) 737). See SPEC section 2.
//
//   r = c_B - c_A,  G(l) = (1-l) Q_A + l Q_B,  S(l) = l (1-l) r^T G(l)^-1 r,
//   F = max_{l in [0,1]} S(l) < 1  exactly when the grains overlap.
//
// S is concave with S'(0) > 0 > S'(1): a Newton iteration on S' kept inside a shrinking bracket
// (bisection whenever Newton would leave it) always converges. For spheroids G is a multiple of
// the identity plus two rank-one terms, so G^-1 v is a 2x2 solve.
#pragma once

#include <cmath>

#include "sedpack/contact/oriented.hpp"

namespace sedpack {

struct PWSettings {
  /// Stop when a Newton step is smaller than this (in lambda). Newton converges quadratically, so
  /// the accepted lambda is accurate to about the square of this.
  double step_tolerance = 1e-7;
  /// Iteration cap; the bracket halves at least every other iteration, so 100 is never reached.
  int max_iterations = 100;
};

struct PWContact {
  bool touching = false;  ///< F < 1
  double F = 0.0;         ///< contact function value S(lambda*)
  double lambda = 0.5;    ///< maximiser lambda* (warm start for the next step)
  double overlap = 0.0;   ///< linear overlap xi_n along the normal (> 0 when touching) [m]
  Vec3 normal = Vec3::UnitZ();   ///< unit normal, from A to B
  Vec3 point = Vec3::Zero();     ///< contact point: midpoint of the two surface points
  Vec3 pw_point = Vec3::Zero();  ///< the PW point x0 = c_A + (1 - lambda) Q_A G^-1 r
  int iterations = 0;            ///< Newton/bisection iterations used
  int bisections = 0;            ///< of which were bisection fallbacks
};

namespace detail {

/// x = G(l)^-1 v for G = s I + p uA uA^T + q uB uB^T (s > 0, p, q >= 0).
inline Vec3 solve_G(const OrientedSpheroid& A, const OrientedSpheroid& B, double l, const Vec3& v) {
  const double s = (1.0 - l) * A.a2 + l * B.a2;
  const double p = (1.0 - l) * A.k;
  const double q = l * B.k;
  const double c = A.u.dot(B.u);
  const double va = A.u.dot(v);
  const double vb = B.u.dot(v);
  // (s + p) alpha + q c beta = va ;  p c alpha + (s + q) beta = vb, with alpha = uA.x, beta = uB.x
  const double m11 = s + p, m12 = q * c, m21 = p * c, m22 = s + q;
  const double det = m11 * m22 - m12 * m21;  // >= s^2 + s (p + q) > 0
  const double alpha = (m22 * va - m12 * vb) / det;
  const double beta = (m11 * vb - m21 * va) / det;
  return (v - (p * alpha) * A.u - (q * beta) * B.u) / s;
}

/// Largest root t of  aa t^2 + 2 bb t + cc = 0 with bb >= 0, in a cancellation-free form.
/// A negative discriminant (the line misses, only when not touching) is clamped to zero.
inline double far_root(double aa, double bb, double cc) {
  const double disc = std::sqrt(std::fmax(bb * bb - aa * cc, 0.0));
  const double den = bb + disc;
  return den > 0.0 ? -cc / den : std::sqrt(std::fmax(-cc / aa, 0.0));
}

}  // namespace detail

/// Contact of A and B; B's centre must already be the minimum image relative to A.
/// lambda_guess in (0, 1) warm-starts the iteration; anything else starts cold.
inline PWContact perram_wertheim(const OrientedSpheroid& A, const OrientedSpheroid& B,
                                 double lambda_guess = -1.0, const PWSettings& settings = {}) {
  PWContact out;
  const Vec3 r = B.c - A.c;
  const double r2 = r.squaredNorm();
  if (r2 <= 1e-24 * std::fmin(A.a2, B.a2)) {
    // Coincident centres: S vanishes identically. Defined result: normal +z, PW point at the centre.
    out.touching = true;
    out.F = 0.0;
    out.lambda = 0.5;
    out.normal = Vec3::UnitZ();
    out.pw_point = A.c;
    const double tA = 1.0 / std::sqrt(A.qM(out.normal));
    const double tB = 1.0 / std::sqrt(B.qM(out.normal));
    out.overlap = tA + tB;
    out.point = A.c + 0.5 * (tA - tB) * out.normal;
    return out;
  }

  double lam;
  if (lambda_guess > 0.0 && lambda_guess < 1.0) {
    lam = lambda_guess;
  } else {
    // Cold start: exact for two spheres, lambda = rho_A / (rho_A + rho_B) with the radii along r.
    const double rhoA = std::sqrt(A.qQ(r) / r2);
    const double rhoB = std::sqrt(B.qQ(r) / r2);
    lam = rhoA / (rhoA + rhoB);
  }

  const double dA2 = B.a2 - A.a2;  // Q_B - Q_A = dA2 I + kB uB uB^T - kA uA uA^T
  double lo = 0.0, hi = 1.0;
  Vec3 x;
  for (int it = 0;; ++it) {
    x = detail::solve_G(A, B, lam, r);
    out.iterations = it + 1;
    const double f = r.dot(x);
    const Vec3 Dx = dA2 * x + (B.k * B.u.dot(x)) * B.u - (A.k * A.u.dot(x)) * A.u;
    const double fp = -x.dot(Dx);  // d/dl (r^T G^-1 r)
    const double w = lam * (1.0 - lam);
    const double S1 = (1.0 - 2.0 * lam) * f + w * fp;
    if (S1 > 0.0) {
      lo = lam;
    } else {
      hi = lam;
    }
    const Vec3 y = detail::solve_G(A, B, lam, Dx);  // dx/dl = -y
    const double fpp = 2.0 * Dx.dot(y);
    const double S2 = -2.0 * f + 2.0 * (1.0 - 2.0 * lam) * fp + w * fpp;
    const double step = S2 < 0.0 ? -S1 / S2 : 0.0;
    const double next = lam + step;
    if (S2 < 0.0 && next > lo && next < hi) {
      if (std::fabs(step) < settings.step_tolerance || it + 1 >= settings.max_iterations) {
        // Accept the Newton update; move x along dx/dl to first order (error O(step^2)).
        x -= step * y;
        lam = next;
        break;
      }
      lam = next;
    } else if (S1 == 0.0) {
      break;  // exactly at the maximum
    } else {
      ++out.bisections;
      lam = 0.5 * (lo + hi);
      if (hi - lo < settings.step_tolerance || it + 1 >= settings.max_iterations) {
        x = detail::solve_G(A, B, lam, r);
        break;
      }
    }
  }

  out.lambda = lam;
  out.F = lam * (1.0 - lam) * r.dot(x);
  out.touching = out.F < 1.0;
  const double xn = x.norm();
  out.normal = x / xn;
  const Vec3 QAx = A.Q(x);
  out.pw_point = A.c + (1.0 - lam) * QAx;
  // Intersections of the line x0 + t n with the two surfaces (M_A (x0 - c_A) = (1 - lam) x and
  // M_B (x0 - c_B) = -lam x make the quadratics' coefficients cheap).
  const double tA = detail::far_root(A.qM(out.normal), (1.0 - lam) * xn,
                                     (1.0 - lam) * (1.0 - lam) * x.dot(QAx) - 1.0);
  const double tB = detail::far_root(B.qM(out.normal), lam * xn, lam * lam * B.qQ(x) - 1.0);
  out.overlap = tA + tB;
  out.point = out.pw_point + 0.5 * (tA - tB) * out.normal;
  return out;
}

}  // namespace sedpack
