// The Perram-Wertheim contact function of two triaxial ellipsoids (docs/PHYSICS.md section 3 and
// "Triaxial ellipsoids"): the same function and the same bracketed Newton iteration on S'(l) as
// the spheroid solver (perram_wertheim.hpp), with G(l) = (1 - l) Q_A + l Q_B a general symmetric
// positive definite 3x3 matrix, factorised (Cholesky) once per iteration for both G^-1 r and
// G^-1 D x. For two spheroids it gives the spheroid solver's result to rounding (tested), at the
// cost of the 3x3 algebra.
#pragma once

#include <cmath>

#include "sedpack/contact/perram_wertheim.hpp"
#include "sedpack/geometry/ellipsoid.hpp"

namespace sedpack {

/// A grain as the 3x3 solver sees it: centre and the matrices Q (surface (p - c)^T Q^-1 (p - c) =
/// 1) and M = Q^-1.
struct OrientedEllipsoid {
  Vec3 c = Vec3::Zero();
  Mat3 Q = Mat3::Identity();
  Mat3 M = Mat3::Identity();

  OrientedEllipsoid() = default;
  /// `R`: the body axes (columns) in the lab frame.
  OrientedEllipsoid(const Ellipsoid& e, const Vec3& centre, const Mat3& R)
      : c(centre), Q(e.shape_matrix(R)), M(e.inverse_shape_matrix(R)) {}
};

namespace detail {

/// Cholesky factor of a symmetric positive definite 3x3 matrix and solves with it.
struct Cholesky3 {
  double l00, l10, l11, l20, l21, l22;  // lower triangle; the diagonal stored inverted below
  double i00, i11, i22;

  explicit Cholesky3(const Mat3& G) {
    l00 = std::sqrt(G(0, 0));
    i00 = 1.0 / l00;
    l10 = G(1, 0) * i00;
    l20 = G(2, 0) * i00;
    l11 = std::sqrt(G(1, 1) - l10 * l10);
    i11 = 1.0 / l11;
    l21 = (G(2, 1) - l20 * l10) * i11;
    l22 = std::sqrt(G(2, 2) - l20 * l20 - l21 * l21);
    i22 = 1.0 / l22;
  }
  [[nodiscard]] Vec3 solve(const Vec3& b) const {
    // L y = b, then L^T x = y.
    const double y0 = b.x() * i00;
    const double y1 = (b.y() - l10 * y0) * i11;
    const double y2 = (b.z() - l20 * y0 - l21 * y1) * i22;
    const double x2 = y2 * i22;
    const double x1 = (y1 - l21 * x2) * i11;
    const double x0 = (y0 - l10 * x1 - l20 * x2) * i00;
    return {x0, x1, x2};
  }
};

}  // namespace detail

/// Contact of A and B; B's centre must already be the minimum image relative to A. lambda_guess
/// in (0, 1) warm-starts the iteration; anything else starts cold. The result's fields mean what
/// they mean for perram_wertheim (two spheroids).
inline PWContact perram_wertheim_3x3(const OrientedEllipsoid& A, const OrientedEllipsoid& B,
                                     double lambda_guess = -1.0, const PWSettings& settings = {}) {
  PWContact out;
  const Vec3 r = B.c - A.c;
  const double r2 = r.squaredNorm();
  const double scale2 = std::min(A.Q.trace(), B.Q.trace()) / 3.0;
  if (r2 <= 1e-24 * scale2) {
    // Coincident centres: S vanishes identically. Defined result: normal +z, PW point at the
    // centre.
    out.touching = true;
    out.F = 0.0;
    out.lambda = 0.5;
    out.normal = Vec3::UnitZ();
    out.pw_point = A.c;
    const double tA = 1.0 / std::sqrt(out.normal.dot(A.M * out.normal));
    const double tB = 1.0 / std::sqrt(out.normal.dot(B.M * out.normal));
    out.overlap = tA + tB;
    out.point = A.c + 0.5 * (tA - tB) * out.normal;
    return out;
  }
  const Mat3 D = B.Q - A.Q;

  double lam;
  if (lambda_guess > 0.0 && lambda_guess < 1.0) {
    lam = lambda_guess;
  } else {
    // Cold start: exact for two spheres, lambda = rho_A / (rho_A + rho_B) with rho the support
    // distances along r.
    const double rhoA = std::sqrt(r.dot(A.Q * r));
    const double rhoB = std::sqrt(r.dot(B.Q * r));
    lam = rhoA / (rhoA + rhoB);
  }

  double lo = 0.0, hi = 1.0;
  for (int it = 0;; ++it) {
    const detail::Cholesky3 G((1.0 - lam) * A.Q + lam * B.Q);
    out.iterations = it + 1;
    const Vec3 x = G.solve(r);
    const double f = r.dot(x);  // r^T G^-1 r
    if (settings.exit_when_separated) {
      const double S = lam * (1.0 - lam) * f;
      if (S >= 1.0 + PWSettings::kSeparationMargin) {
        out.touching = false;
        out.F = S;
        out.lambda = lam;
        return out;
      }
    }
    const Vec3 Dx = D * x;
    const double fp = -x.dot(Dx);                  // d/dl (r^T G^-1 r)
    const double fpp = 2.0 * Dx.dot(G.solve(Dx));  // dx/dl = -G^-1 D x
    const double w = lam * (1.0 - lam);
    const double S1 = (1.0 - 2.0 * lam) * f + w * fp;
    const double S2 = -2.0 * f + 2.0 * (1.0 - 2.0 * lam) * fp + w * fpp;
    // The bracketed Newton step of perram_wertheim, written out the same way.
    if (S1 > 0.0) {
      lo = lam;
    } else {
      hi = lam;
    }
    if (S2 < 0.0) {
      const double step = -S1 / S2;
      const double next = lam + step;
      if (std::fabs(step) < settings.step_tolerance) {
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

  const detail::Cholesky3 G((1.0 - lam) * A.Q + lam * B.Q);
  const Vec3 x = G.solve(r);
  const double xn = x.norm();
  out.lambda = lam;
  out.F = lam * (1.0 - lam) * r.dot(x);
  out.touching = out.F < 1.0;
  out.normal = x / xn;
  const Vec3 QAx = A.Q * x, QBx = B.Q * x;
  out.pw_point = A.c + (1.0 - lam) * QAx;
  // Intersections of the line x0 + t n with the two surfaces: M_A (x0 - c_A) = (1 - lam) x and
  // M_B (x0 - c_B) = -lam x give the quadratics' coefficients.
  const double tA = detail::far_root(out.normal.dot(A.M * out.normal), (1.0 - lam) * xn,
                                     (1.0 - lam) * (1.0 - lam) * x.dot(QAx) - 1.0);
  const double tB =
      detail::far_root(out.normal.dot(B.M * out.normal), lam * xn, lam * lam * x.dot(QBx) - 1.0);
  out.overlap = tA + tB;
  out.point = out.pw_point + 0.5 * (tA - tB) * out.normal;
  return out;
}

}  // namespace sedpack
