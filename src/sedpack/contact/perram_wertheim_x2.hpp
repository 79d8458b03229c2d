// Two warm-started Perram-Wertheim solves at once, one per lane of a 2-wide double vector.
//
// Why: a warm-started solve in a settled bed is one Newton iteration and the final evaluation,
// a single chain of dependent divisions and square roots (~250 cycles) that the processor cannot
// overlap with the next pair's; two pairs in the two lanes of one vector share that latency.
//
// Contract: for each lane, either `done` is set and the PWContact equals, bit for bit, what
// perram_wertheim(A, B, lambda_guess, {.exit_when_separated = true}) returns for it (in the
// fields touching, F, lambda, overlap, normal, point, pw_point; iterations = 1, bisections = 0),
// or `done` is clear and the caller runs the scalar solver for that pair. A lane finishes here
// when its warm start is in (0, 1) and its first iterate either proves the pair apart or takes a
// Newton step below the tolerance (99 % of touching pairs in a settled bed); everything else (cold
// starts, pairs that need a second iteration or a bisection, coincident centres) falls back.
// Every lane operation is the scalar solver's IEEE operation in the same order (the build has
// -ffp-contract=off), which is what makes the results identical; tests/unit/test_fast_paths.cpp
// checks it on random pairs. The 3-vector dot products here sum (x0 y0 + x1 y1) + x2 y2, which
// is the order of Eigen 3.4's vectorised reductions in the scalar solver; a build with
// EIGEN_DONT_VECTORIZE sums in another order, and that test would then fail.
// The lanes use the engine pair loop's settings (Engine::kPairLoopPW, checked there by a
// static_assert): the default step tolerance and the early exit.
#pragma once

#include <cmath>

#include "sedpack/contact/perram_wertheim.hpp"
#include "sedpack/geometry/forced_inline.hpp"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace sedpack {

namespace detail {

using D2 = double __attribute__((vector_size(16)));
using M2 = long long __attribute__((vector_size(16)));  // lane masks: all ones or zero

SEDPACK_ALWAYS_INLINE inline D2 sqrt2(D2 x) {
#if defined(__SSE2__)
  return _mm_sqrt_pd(x);
#else
  return D2{std::sqrt(x[0]), std::sqrt(x[1])};
#endif
}
/// std::max(x, y) lane by lane: (x < y) ? y : x.
SEDPACK_ALWAYS_INLINE inline D2 max2(D2 x, D2 y) {
  return (x < y) ? y : x;
}
/// std::min(x, y) lane by lane: (y < x) ? y : x.
SEDPACK_ALWAYS_INLINE inline D2 min2(D2 x, D2 y) {
  return (y < x) ? y : x;
}
SEDPACK_ALWAYS_INLINE inline D2 splat(double v) {
  return D2{v, v};
}

/// A 3-vector of lane pairs.
struct V2 {
  D2 x, y, z;
  [[nodiscard]] D2 dot(const V2& o) const { return x * o.x + y * o.y + z * o.z; }
};
SEDPACK_ALWAYS_INLINE inline V2 load2(const Vec3& a, const Vec3& b) {
  return {D2{a.x(), b.x()}, D2{a.y(), b.y()}, D2{a.z(), b.z()}};
}

}  // namespace detail

struct PWPair {
  PWContact c[2];
  bool done[2] = {false, false};
};

/// See the file comment. B centres must already be the minimum images relative to the A's.
SEDPACK_ALWAYS_INLINE inline PWPair perram_wertheim_x2(const OrientedSpheroid& A0,
                                                       const OrientedSpheroid& B0, double guess0,
                                                       const OrientedSpheroid& A1,
                                                       const OrientedSpheroid& B1, double guess1) {
  using detail::D2;
  using detail::M2;
  using detail::splat;
  using detail::V2;
  PWPair out;
  const V2 ca = detail::load2(A0.c, A1.c);
  const V2 cb = detail::load2(B0.c, B1.c);
  const V2 r{cb.x - ca.x, cb.y - ca.y, cb.z - ca.z};
  const V2 uA = detail::load2(A0.u, A1.u);
  const V2 uB = detail::load2(B0.u, B1.u);
  const D2 aA2{A0.a2, A1.a2}, aB2{B0.a2, B1.a2};
  const D2 kA{A0.k, A1.k}, kB{B0.k, B1.k};
  const D2 lam0{guess0, guess1};
  const D2 one = splat(1.0), zero = splat(0.0);

  const D2 r2 = r.dot(r);
  // Lanes the scalar solver would treat otherwise: coincident centres, cold starts.
  const M2 coincident = r2 <= splat(1e-24) * detail::min2(aB2, aA2);
  const M2 warm = (lam0 > zero) & (lam0 < one);
  M2 ok = warm & ~coincident;
  if (!(ok[0] | ok[1])) return out;

  const D2 c = uA.dot(uB);
  const D2 va = uA.dot(r);
  const D2 vb = uB.dot(r);
  const D2 dA2 = aB2 - aA2;

  // The first iteration (PW's loop body at it = 0).
  D2 lam = lam0;
  D2 s = (one - lam) * aA2 + lam * aB2;
  D2 p = (one - lam) * kA;
  D2 q = lam * kB;
  D2 is = one / s;
  D2 m11 = s + p, m12 = q * c, m21 = p * c, m22 = s + q;
  D2 idet = one / (m11 * m22 - m12 * m21);
  D2 al = (m22 * va - m12 * vb) * idet;
  D2 be = (m11 * vb - m21 * va) * idet;
  const D2 P = p * al, R = q * be;
  const D2 f = (r2 - P * va - R * vb) * is;
  const D2 S = lam * (one - lam) * f;
  const M2 apart = ok & (S >= splat(1.0 + PWSettings::kSeparationMargin));
  const D2 xx1 = (f - P * al - R * be) * is;
  const D2 kb2 = kB * be * be, ka2 = kA * al * al;
  const D2 fp = -(dA2 * xx1 + kb2 - ka2);
  const D2 dA = dA2 * al + kB * be * c - kA * al;
  const D2 dB = dA2 * be + kB * be - kA * al * c;
  const D2 ay = (m22 * dA - m12 * dB) * idet, by = (m11 * dB - m21 * dA) * idet;
  const D2 DxDx = dA2 * dA2 * xx1 + splat(2.0) * dA2 * (kb2 - ka2) + kB * kb2 + kA * ka2 -
                  splat(2.0) * kA * kB * al * be * c;
  const D2 fpp = splat(2.0) * (DxDx - p * ay * dA - q * by * dB) * is;
  const D2 w = lam * (one - lam);
  const D2 S1 = (one - splat(2.0) * lam) * f + w * fp;
  const D2 S2 = splat(-2.0) * f + splat(2.0) * (one - splat(2.0) * lam) * fp + w * fpp;
  const M2 up = S1 > zero;
  const D2 lo = up ? lam : zero;
  const D2 hi = up ? one : lam;
  const D2 step = -S1 / S2;
  const D2 next = lam + step;
  const D2 astep = (step < zero) ? -step : step;  // fabs (a sign flip: exact)
  const M2 converged = ok & ~apart & (S2 < zero) & (astep < splat(PWSettings{}.step_tolerance));
  for (int l = 0; l < 2; ++l) {
    if (apart[l]) {
      out.done[l] = true;
      out.c[l].touching = false;
      out.c[l].F = S[l];
      out.c[l].lambda = lam[l];
      out.c[l].iterations = 1;
    }
  }
  if (!(converged[0] | converged[1])) return out;

  // The final evaluation at the converged lambda.
  lam = detail::min2(detail::max2(next, lo), hi);
  s = (one - lam) * aA2 + lam * aB2;
  p = (one - lam) * kA;
  q = lam * kB;
  is = one / s;
  m11 = s + p;
  m12 = q * c;
  m21 = p * c;
  m22 = s + q;
  idet = one / (m11 * m22 - m12 * m21);
  al = (m22 * va - m12 * vb) * idet;
  be = (m11 * vb - m21 * va) * idet;
  const D2 pa = p * al, qb = q * be;
  const V2 x{(r.x - pa * uA.x - qb * uB.x) * is, (r.y - pa * uA.y - qb * uB.y) * is,
             (r.z - pa * uA.z - qb * uB.z) * is};
  const D2 xx = x.dot(x);
  const D2 xn = detail::sqrt2(xx);
  const D2 F = lam * (one - lam) * r.dot(x);
  const D2 ixn = one / xn;
  const V2 n{x.x * ixn, x.y * ixn, x.z * ixn};
  const D2 kal = kA * al;
  const V2 QAx{aA2 * x.x + kal * uA.x, aA2 * x.y + kal * uA.y, aA2 * x.z + kal * uA.z};
  const D2 oml = one - lam;
  const V2 x0{ca.x + oml * QAx.x, ca.y + oml * QAx.y, ca.z + oml * QAx.z};
  const D2 anA = al * ixn, anB = be * ixn;
  const D2 iaA{A0.ia2, A1.ia2}, kmA{A0.km, A1.km}, iaB{B0.ia2, B1.ia2}, kmB{B0.km, B1.km};
  // detail::far_root for both surfaces, lane by lane.
  const auto far_root2 = [&](D2 aa, D2 bb, D2 cc) {
    const D2 disc = detail::sqrt2(detail::max2(bb * bb - aa * cc, zero));
    const D2 den = bb + disc;
    const M2 pos = den > zero;
    D2 t = -cc / den;
    if (!(pos[0] & pos[1])) {
      const D2 alt = detail::sqrt2(detail::max2(-cc / aa, zero));
      t = pos ? t : alt;
    }
    return t;
  };
  const D2 tA =
      far_root2(iaA + kmA * anA * anA, oml * xn, oml * oml * (aA2 * xx + kA * al * al) - one);
  const D2 tB =
      far_root2(iaB + kmB * anB * anB, lam * xn, lam * lam * (aB2 * xx + kB * be * be) - one);
  const D2 overlap = tA + tB;
  const D2 half = splat(0.5) * (tA - tB);
  for (int l = 0; l < 2; ++l) {
    if (!converged[l]) continue;
    PWContact& o = out.c[l];
    out.done[l] = true;
    o.iterations = 1;
    o.lambda = lam[l];
    o.F = F[l];
    o.touching = F[l] < 1.0;
    o.normal = Vec3(n.x[l], n.y[l], n.z[l]);
    o.pw_point = Vec3(x0.x[l], x0.y[l], x0.z[l]);
    o.overlap = overlap[l];
    o.point =
        Vec3(x0.x[l] + half[l] * n.x[l], x0.y[l] + half[l] * n.y[l], x0.z[l] + half[l] * n.z[l]);
  }
  return out;
}

}  // namespace sedpack
