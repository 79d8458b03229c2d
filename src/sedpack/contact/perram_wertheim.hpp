// Ellipsoid-ellipsoid contact geometry by the Perram-Wertheim contact function
// (Perram & Wertheim, J. Comput. Phys. 58 (1985) 409; Donev, Torquato & Stillinger,
// J. Comput. Phys. 202 (2005) 737). See docs/PHYSICS.md section 3.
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
#include "sedpack/geometry/forced_inline.hpp"

namespace sedpack {

struct PWSettings {
  /// Stop when a Newton step is smaller than this (in lambda). Newton converges quadratically, so
  /// the accepted lambda is accurate to about the square of this.
  double step_tolerance = 1e-7;
  /// Iteration cap; the bracket halves at least every other iteration, so 100 is never reached.
  int max_iterations = 100;
  /// Stop as soon as an iterate proves the grains apart: S(lambda) <= F for every lambda, so
  /// S(lambda) >= 1 + kSeparationMargin at any iterate means F >= 1 (the margin covers the
  /// rounding of S and of the converged F, both ~1e-15 relative). The result is then only
  /// `touching = false`, F = that S (a lower bound of the contact function) and lambda = that
  /// iterate (the warm start for the next step); the other fields keep their defaults. A touching
  /// pair, or one that is never proven apart, runs exactly the same iteration as without it, so
  /// its result is the same bit for bit. The engine's pair loop sets it (docs/PERFORMANCE.md).
  bool exit_when_separated = false;
  static constexpr double kSeparationMargin = 1e-10;
};

struct PWContact {
  bool touching = false;         ///< F < 1
  double F = 0.0;                ///< contact function value S(lambda*)
  double lambda = 0.5;           ///< maximiser lambda* (warm start for the next step)
  double overlap = 0.0;          ///< linear overlap xi_n along the normal (> 0 when touching) [m]
  Vec3 normal = Vec3::UnitZ();   ///< unit normal, from A to B
  Vec3 point = Vec3::Zero();     ///< contact point: midpoint of the two surface points
  Vec3 pw_point = Vec3::Zero();  ///< the PW point x0 = c_A + (1 - lambda) Q_A G^-1 r
  int iterations = 0;            ///< Newton/bisection iterations used
  int bisections = 0;            ///< of which were bisection fallbacks
};

namespace detail {

/// x = G(l)^-1 v for G = s I + p uA uA^T + q uB uB^T (s > 0; p, q of either sign: positive for a
/// prolate grain, negative for an oblate one, with s + p > 0 and s + q > 0).
inline Vec3 solve_G(const OrientedSpheroid& A, const OrientedSpheroid& B, double l, const Vec3& v) {
  const double s = (1.0 - l) * A.a2 + l * B.a2;
  const double p = (1.0 - l) * A.k;
  const double q = l * B.k;
  const double c = A.u.dot(B.u);
  const double va = A.u.dot(v);
  const double vb = B.u.dot(v);
  // (s + p) alpha + q c beta = va ;  p c alpha + (s + q) beta = vb, with alpha = uA.x, beta = uB.x
  const double m11 = s + p, m12 = q * c, m21 = p * c, m22 = s + q;
  const double det = m11 * m22 - m12 * m21;  // > 0 (see System::set)
  const double alpha = (m22 * va - m12 * vb) / det;
  const double beta = (m11 * vb - m21 * va) / det;
  return (v - (p * alpha) * A.u - (q * beta) * B.u) / s;
}

/// Largest root t of  aa t^2 + 2 bb t + cc = 0 with bb >= 0, in a cancellation-free form.
/// A negative discriminant (the line misses, only when not touching) is clamped to zero.
SEDPACK_ALWAYS_INLINE inline double far_root(double aa, double bb, double cc) {
  const double disc = std::sqrt(std::max(bb * bb - aa * cc, 0.0));
  const double den = bb + disc;
  return den > 0.0 ? -cc / den : std::sqrt(std::max(-cc / aa, 0.0));
}

}  // namespace detail

/// Contact of A and B; B's centre must already be the minimum image relative to A.
/// lambda_guess in (0, 1) warm-starts the iteration; anything else starts cold.
///
/// Implementation: x(l) = G(l)^-1 r lies in r + span(u_A, u_B), so the whole Newton iteration runs
/// on scalars. With s, p, q as in detail::solve_G and alpha = u_A.x, beta = u_B.x (the 2x2 solve),
///   x = (r - p alpha u_A - q beta u_B) / s,   r.x = (r.r - p alpha (u_A.r) - q beta (u_B.r)) / s,
///   x.x = (r.x - p alpha^2 - q beta^2) / s,
/// and D x = (Q_B - Q_A) x = dA2 x + k_B beta u_B - k_A alpha u_A gives every derivative of S from
/// dot products that are constant over the iteration (r.r, u_A.r, u_B.r, u_A.u_B). One 2x2
/// factorisation (two divisions) per iteration serves both G^-1 r and G^-1 D x; the vector x is
/// formed once, at the converged lambda.
inline PWContact perram_wertheim(const OrientedSpheroid& A, const OrientedSpheroid& B,
                                 double lambda_guess = -1.0, const PWSettings& settings = {}) {
  PWContact out;
  const Vec3 r = B.c - A.c;
  const double r2 = r.squaredNorm();
  if (r2 <= 1e-24 * std::min(A.a2, B.a2)) {
    // Coincident centres: S vanishes identically. Defined result: normal +z, PW point at the
    // centre.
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

  const double c = A.u.dot(B.u);
  const double va = A.u.dot(r);
  const double vb = B.u.dot(r);
  const double kA = A.k, kB = B.k;
  const double dA2 = B.a2 - A.a2;  // Q_B - Q_A = dA2 I + kB uB uB^T - kA uA uA^T

  double lam;
  if (lambda_guess > 0.0 && lambda_guess < 1.0) {
    lam = lambda_guess;
  } else {
    // Cold start: exact for two spheres, lambda = rho_A / (rho_A + rho_B) with the radii along r.
    const double rhoA = std::sqrt(A.a2 * r2 + kA * va * va);
    const double rhoB = std::sqrt(B.a2 * r2 + kB * vb * vb);
    lam = rhoA / (rhoA + rhoB);
  }

  // The 2x2 system of detail::solve_G at lambda l: returns s, p, q, 1/s and (alpha, beta) for
  // right-hand side components (va, vb); the matrix is kept for the second solve.
  struct System {
    double s, p, q, is, m11, m12, m21, m22, idet;
    SEDPACK_ALWAYS_INLINE void set(const OrientedSpheroid& a_, const OrientedSpheroid& b_,
                                   double cab, double l) {
      s = (1.0 - l) * a_.a2 + l * b_.a2;
      p = (1.0 - l) * a_.k;
      q = l * b_.k;
      is = 1.0 / s;
      m11 = s + p;
      m12 = q * cab;
      m21 = p * cab;
      m22 = s + q;
      // det = (s + p)(s + q) - p q c^2 > 0: if p q <= 0 it is at least (s + p)(s + q) > 0, else
      // at least (s + p)(s + q) - p q = s (s + p + q) > 0 (s + p + q = (1 - l) b_A^2 + l b_B^2).
      idet = 1.0 / (m11 * m22 - m12 * m21);
    }
    [[nodiscard]] double alpha(double ra, double rb) const { return (m22 * ra - m12 * rb) * idet; }
    [[nodiscard]] double beta(double ra, double rb) const { return (m11 * rb - m21 * ra) * idet; }
  } g{};

  double lo = 0.0, hi = 1.0;
  for (int it = 0;; ++it) {
    g.set(A, B, c, lam);
    out.iterations = it + 1;
    const double al = g.alpha(va, vb), be = g.beta(va, vb);
    const double P = g.p * al, R = g.q * be;
    const double f = (r2 - P * va - R * vb) * g.is;  // r^T G^-1 r
    if (settings.exit_when_separated) {
      const double S = lam * (1.0 - lam) * f;
      if (S >= 1.0 + PWSettings::kSeparationMargin) {
        out.touching = false;
        out.F = S;
        out.lambda = lam;
        return out;
      }
    }
    const double xx = (f - P * al - R * be) * g.is;  // |x|^2
    const double kb2 = kB * be * be, ka2 = kA * al * al;
    const double fp = -(dA2 * xx + kb2 - ka2);  // d/dl (r^T G^-1 r) = -x^T D x
    // Components of D x along u_A and u_B, then y = G^-1 D x (dx/dl = -y) and D x . y.
    const double dA = dA2 * al + kB * be * c - kA * al;
    const double dB = dA2 * be + kB * be - kA * al * c;
    const double ay = g.alpha(dA, dB), by = g.beta(dA, dB);
    const double DxDx = dA2 * dA2 * xx + 2.0 * dA2 * (kb2 - ka2) + kB * kb2 + kA * ka2 -
                        2.0 * kA * kB * al * be * c;
    const double fpp = 2.0 * (DxDx - g.p * ay * dA - g.q * by * dB) * g.is;
    const double w = lam * (1.0 - lam);
    const double S1 = (1.0 - 2.0 * lam) * f + w * fp;
    const double S2 = -2.0 * f + 2.0 * (1.0 - 2.0 * lam) * fp + w * fpp;
    if (S1 > 0.0) {
      lo = lam;
    } else {
      hi = lam;
    }
    if (S2 < 0.0) {
      const double step = -S1 / S2;
      const double next = lam + step;
      if (std::fabs(step) < settings.step_tolerance) {
        // Converged. The test comes before the bracket test: a step below the rounding of
        // lambda leaves next == lo or hi, which must not count as leaving the bracket.
        lam = std::min(std::max(next, lo), hi);
        break;
      }
      if (next > lo && next < hi) {
        lam = next;
        if (it + 1 >= settings.max_iterations) break;
        continue;
      }
    }
    ++out.bisections;
    lam = 0.5 * (lo + hi);
    if (hi - lo < settings.step_tolerance || it + 1 >= settings.max_iterations) break;
  }

  // x = G(lambda*)^-1 r as a vector, and everything that follows from it.
  g.set(A, B, c, lam);
  const double al = g.alpha(va, vb), be = g.beta(va, vb);
  const Vec3 x = (r - (g.p * al) * A.u - (g.q * be) * B.u) * g.is;
  const double xx = x.squaredNorm();
  const double xn = std::sqrt(xx);
  out.lambda = lam;
  out.F = lam * (1.0 - lam) * r.dot(x);
  out.touching = out.F < 1.0;
  const double ixn = 1.0 / xn;
  out.normal = x * ixn;
  const Vec3 QAx = A.a2 * x + (kA * al) * A.u;
  out.pw_point = A.c + (1.0 - lam) * QAx;
  // Intersections of the line x0 + t n with the two surfaces (M_A (x0 - c_A) = (1 - lam) x and
  // M_B (x0 - c_B) = -lam x make the quadratics' coefficients cheap; u.n = (u.x) / |x|).
  const double anA = al * ixn, anB = be * ixn;
  const double tA = detail::far_root(A.ia2 + A.km * anA * anA, (1.0 - lam) * xn,
                                     (1.0 - lam) * (1.0 - lam) * (A.a2 * xx + kA * al * al) - 1.0);
  const double tB = detail::far_root(B.ia2 + B.km * anB * anB, lam * xn,
                                     lam * lam * (B.a2 * xx + kB * be * be) - 1.0);
  out.overlap = tA + tB;
  out.point = out.pw_point + 0.5 * (tA - tB) * out.normal;
  return out;
}

/// A lower bound on the gap between the surfaces of two spheroids whose contact function is F
/// (or any lower bound of it, such as the S of a PW iterate), with inscribed radii a_A and a_B
/// (the smallest semi-axes, Spheroid::inscribed_radius): (sqrt(F) - 1 - 1e-12)(a_A + a_B),
/// negative when F is not clearly above 1. Why: F > 1 means the grains scaled by sqrt(F) about
/// their centres do not overlap; a spheroid contains the ball of radius a about its centre and is
/// convex, so scaled by t it contains its parallel body at distance (t - 1) a; the 1e-12 covers
/// the rounding of F and of the root.
[[nodiscard]] inline double separation_gap_bound(double F, double a_A, double a_B) {
  if (!(F > 1.0)) return -1.0;
  return (std::sqrt(F) - 1.0 - 1e-12) * (a_A + a_B);
}

}  // namespace sedpack
