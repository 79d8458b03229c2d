#include "sedpack/render/render.hpp"

#include <fmt/format.h>
#include <png.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "sedpack/io/atomic_file.hpp"
#include "sedpack/render/raster.hpp"

namespace sedpack {

namespace {

using render_detail::Canvas;
using render_detail::colour_map;
using render_detail::linear_to_srgb8;
using render_detail::Rgb;
using render_detail::srgb_to_linear;
using Srgb8 = std::array<std::uint8_t, 3>;

constexpr int kTilePixels = 16;  // screen-space bin edge [output pixels]

void validate(const Grains& g, const PeriodicXY& box, const RenderSettings& s) {
  if (s.width < 16 || s.height < 16 || s.width > 16384 || s.height > 16384) {
    throw std::invalid_argument(fmt::format(
        "render: image size {}x{} out of range (each side 16..16384 pixels)", s.width, s.height));
  }
  if (s.samples_per_axis < 1 || s.samples_per_axis > 4) {
    throw std::invalid_argument(
        fmt::format("render: samples_per_axis = {} out of range 1..4", s.samples_per_axis));
  }
  if (!(box.lx > 0.0) || !(box.ly > 0.0) || !std::isfinite(box.lx) || !std::isfinite(box.ly)) {
    throw std::invalid_argument(fmt::format(
        "render: periodic box {} x {} must have positive finite sides", box.lx, box.ly));
  }
  const std::size_t n = g.size();
  if (g.q.size() != n || g.shape.size() != n || g.fixed.size() != n) {
    throw std::invalid_argument("render: grain arrays x, q, shape, fixed have different lengths");
  }
  if (!g.c.empty() && g.c.size() != n) {
    throw std::invalid_argument("render: grain arrays x and c have different lengths");
  }
  for (std::size_t i = 0; i < n; ++i) {
    const Spheroid& sh = g.shape[i];
    const double c = g.semi_axis_y(i);
    if (!(sh.a > 0.0) || !(sh.b > 0.0) || !(c > 0.0) || !std::isfinite(sh.a) ||
        !std::isfinite(sh.b) || !std::isfinite(c)) {
      throw std::invalid_argument(fmt::format(
          "render: grain {} has semi-axes a = {}, b = {}, c = {} (must be > 0)", i, sh.a, sh.b, c));
    }
    if (!g.x[i].allFinite() || !g.q[i].coeffs().allFinite()) {
      throw std::invalid_argument(fmt::format("render: grain {} has a non-finite state", i));
    }
  }
  if (s.slab) {
    const auto [lo, hi] = *s.slab;
    if (!std::isfinite(lo) || !std::isfinite(hi) || !(lo < hi)) {
      throw std::invalid_argument(
          fmt::format("render: slab [{}, {}] must be finite with z_lo < z_hi", lo, hi));
    }
  }
}

bool drawn(const Grains& g, std::size_t i, const RenderSettings& s) {
  return s.show_fixed || g.fixed[i] == 0;
}

int legend_width(const RenderSettings& s) {
  return s.legend ? std::max(130, static_cast<int>(0.16 * s.width)) : 0;
}

int text_scale(const RenderSettings& s) {
  return std::max(1, static_cast<int>(std::lround(std::min(s.width, s.height) / 450.0)));
}

// One periodic image of one grain, with everything a ray test needs in screen coordinates.
// A ray is p = X right + Y up + t view; with e = (X - cx, Y - cy) and tau = t - cd the
// ellipsoid (p - c)^T M (p - c) = 1 becomes A tau^2 + 2 B tau + C = 0 with
//   A = v^T M v,  B = ex (v^T M r) + ey (v^T M s),  C = [ex ey] [[Mrr Mrs][Mrs Mss]] [ex ey]^T - 1.
struct Prim {
  double cx, cy, cd;  // centre in screen coordinates and depth
  double hx, hy;      // screen half-extents sqrt(r^T Q r), sqrt(s^T Q s)
  double near;        // smallest depth of any point: cd - sqrt(v^T Q v)
  double mvv, mvr, mvs, mrr, mrs, mss;
  Vec3 u;          // long axis (for the surface normal M d)
  double ia2, km;  // M = ia2 I + km u u^T for a spheroid
  bool triaxial;   // M is the general m below (a triaxial grain)
  Mat3 m;
  Rgb albedo;
  bool fixed;
};

struct Scene {
  RenderCamera cam;
  std::vector<Prim> prims;
  double colour_lo = 0.0, colour_hi = 1.0;  // range of the colour variable
  bool any_fixed = false;
  /// Every drawn mobile grain is oblate: |cos theta| = 1 (axis vertical) is a grain lying flat.
  bool all_oblate = false;
  double outline_px = 1.0;  // silhouette line width [pixels]
};

void camera_axes(RenderSettings::View view, Vec3& r, Vec3& s, Vec3& v) {
  switch (view) {
    case RenderSettings::View::Side:
      r = Vec3::UnitX();
      s = Vec3::UnitZ();
      v = Vec3::UnitY();
      return;
    case RenderSettings::View::Top:
      r = Vec3::UnitX();
      s = Vec3::UnitY();
      v = -Vec3::UnitZ();
      return;
    case RenderSettings::View::Oblique: {
      // Camera to the front-right of the cell (towards -y, +x) and above it, so the front
      // (y = 0) and right (x = lx) cut faces and the top of the bed are all in view.
      const double az = 32.0 * kPi / 180.0, el = 28.0 * kPi / 180.0;
      const Vec3 eye(std::cos(el) * std::sin(az), -std::cos(el) * std::cos(az), std::sin(el));
      v = -eye;
      r = v.cross(Vec3::UnitZ()).normalized();
      s = r.cross(v);
      return;
    }
  }
}

// Screen-space extent [xlo, xhi] x [ylo, yhi] of the cell and the grains' z range.
struct Extent {
  double xlo, xhi, ylo, yhi;
};

RenderCamera make_camera(const Grains& g, const PeriodicXY& box, const RenderSettings& s,
                         Extent* extent_out = nullptr) {
  RenderCamera cam;
  camera_axes(s.view, cam.right, cam.up, cam.view);
  // Vertical extent of the drawn grains: centre +- half-height sqrt(Q_33).
  double zmin = std::numeric_limits<double>::infinity(), zmax = -zmin;
  for (std::size_t i = 0; i < g.size(); ++i) {
    if (!drawn(g, i, s)) continue;
    const double h = g.is_triaxial(i) ? g.ellipsoid(i).half_height(g.q[i].toRotationMatrix())
                                      : g.shape[i].half_height(long_axis(g.q[i]));
    zmin = std::min(zmin, g.x[i].z() - h);
    zmax = std::max(zmax, g.x[i].z() + h);
  }
  if (!(zmin < zmax)) {  // nothing drawn: frame a flat cell
    zmin = 0.0;
    zmax = 0.25 * std::max(box.lx, box.ly);
  }
  cam.z_min = zmin;
  cam.z_max = zmax;
  double xlo = std::numeric_limits<double>::infinity(), xhi = -xlo, ylo = xlo, yhi = -xlo;
  for (int k = 0; k < 8; ++k) {
    const Vec3 p((k & 1) ? box.lx : 0.0, (k & 2) ? box.ly : 0.0, (k & 4) ? zmax : zmin);
    xlo = std::min(xlo, p.dot(cam.right));
    xhi = std::max(xhi, p.dot(cam.right));
    ylo = std::min(ylo, p.dot(cam.up));
    yhi = std::max(yhi, p.dot(cam.up));
  }
  if (extent_out) *extent_out = {xlo, xhi, ylo, yhi};
  const double area_w = s.width - legend_width(s);
  const double margin = 0.05 * std::min(area_w, static_cast<double>(s.height));
  const double sx = (area_w - 2.0 * margin) / std::max(xhi - xlo, 1e-300);
  const double sy = (s.height - 2.0 * margin) / std::max(yhi - ylo, 1e-300);
  cam.pixels_per_metre = std::min(sx, sy);
  cam.centre_x = 0.5 * (xlo + xhi);
  cam.centre_y = 0.5 * (ylo + yhi);
  cam.area_cx = 0.5 * area_w;
  cam.area_cy = 0.5 * s.height;
  return cam;
}

Rgb srgb8_to_linear(const Srgb8& c) {
  return {srgb_to_linear(c[0] / 255.0), srgb_to_linear(c[1] / 255.0), srgb_to_linear(c[2] / 255.0)};
}

Scene build_scene(const Grains& g, const PeriodicXY& box, const RenderSettings& s) {
  Scene sc;
  sc.cam = make_camera(g, box, s);
  const Vec3 r = sc.cam.right, up = sc.cam.up, v = sc.cam.view;

  // Colour range: |cos theta| is naturally in [0, 1]; height spans the mobile centres.
  if (s.colour == ColourBy::Height) {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (std::size_t i = 0; i < g.size(); ++i) {
      if (g.fixed[i] != 0) continue;
      lo = std::min(lo, g.x[i].z());
      hi = std::max(hi, g.x[i].z());
    }
    if (!(lo <= hi)) {
      lo = sc.cam.z_min;
      hi = sc.cam.z_max;
    }
    if (hi - lo < 1e-12 * std::max(1.0, std::abs(hi))) {
      lo -= 0.5 * (sc.cam.z_max - sc.cam.z_min);
      hi += 0.5 * (sc.cam.z_max - sc.cam.z_min);
    }
    sc.colour_lo = lo;
    sc.colour_hi = hi;
  }
  const Rgb grey = srgb8_to_linear({150, 150, 150});

  double radius_sum = 0.0;
  std::size_t n_drawn = 0;
  bool any_mobile = false, all_oblate = true;
  sc.prims.reserve(g.size() + g.size() / 4);
  for (std::size_t i = 0; i < g.size(); ++i) {
    if (!drawn(g, i, s)) continue;
    const Spheroid& sh = g.shape[i];
    const Vec3 u = long_axis(g.q[i]).normalized();
    const Vec3 c0 = box.wrap(g.x[i]);
    const double a2 = sh.a * sh.a, k = sh.b * sh.b - a2;
    const double ia2 = 1.0 / a2, km = 1.0 / (sh.b * sh.b) - ia2;
    // A triaxial grain: its full Q and M (docs/VISUALIZE.md: coloured by its body z axis u).
    const bool triaxial = g.is_triaxial(i);
    Mat3 Q = Mat3::Zero(), M = Mat3::Zero();
    if (triaxial) {
      const Mat3 R = g.q[i].toRotationMatrix();
      Q = g.ellipsoid(i).shape_matrix(R);
      M = g.ellipsoid(i).inverse_shape_matrix(R);
    }
    // half-extents along x and y
    const double hx = triaxial ? std::sqrt(Q(0, 0)) : std::sqrt(a2 + k * u.x() * u.x());
    const double hy = triaxial ? std::sqrt(Q(1, 1)) : std::sqrt(a2 + k * u.y() * u.y());
    const bool is_fixed = g.fixed[i] != 0;
    sc.any_fixed = sc.any_fixed || is_fixed;
    if (!is_fixed) {
      any_mobile = true;
      all_oblate = all_oblate && sh.is_oblate() && !triaxial;
    }
    Rgb albedo = grey;
    if (!is_fixed) {
      const double t = s.colour == ColourBy::Orientation
                           ? std::abs(u.z())
                           : (g.x[i].z() - sc.colour_lo) / (sc.colour_hi - sc.colour_lo);
      albedo = colour_map(t);
    }
    radius_sum += triaxial ? g.ellipsoid(i).equivalent_radius() : sh.equivalent_radius();
    ++n_drawn;
    const double ur = u.dot(r), us = u.dot(up), uv = u.dot(v);
    // Every periodic image whose x-y extent reaches into the cell [0,lx] x [0,ly].
    const int nx0 = static_cast<int>(std::ceil((-hx - c0.x()) / box.lx));
    const int nx1 = static_cast<int>(std::floor((box.lx + hx - c0.x()) / box.lx));
    const int ny0 = static_cast<int>(std::ceil((-hy - c0.y()) / box.ly));
    const int ny1 = static_cast<int>(std::floor((box.ly + hy - c0.y()) / box.ly));
    for (int nx = nx0; nx <= nx1; ++nx) {
      for (int ny = ny0; ny <= ny1; ++ny) {
        const Vec3 c = c0 + Vec3(nx * box.lx, ny * box.ly, 0.0);
        Prim p{};
        p.cx = c.dot(r);
        p.cy = c.dot(up);
        p.cd = c.dot(v);
        p.hx = std::sqrt(a2 + k * ur * ur);
        p.hy = std::sqrt(a2 + k * us * us);
        p.near = p.cd - std::sqrt(a2 + k * uv * uv);
        p.mvv = ia2 + km * uv * uv;
        p.mvr = km * uv * ur;
        p.mvs = km * uv * us;
        p.mrr = ia2 + km * ur * ur;
        p.mrs = km * ur * us;
        p.mss = ia2 + km * us * us;
        if (triaxial) {
          p.hx = std::sqrt(r.dot(Q * r));
          p.hy = std::sqrt(up.dot(Q * up));
          p.near = p.cd - std::sqrt(v.dot(Q * v));
          p.mvv = v.dot(M * v);
          p.mvr = v.dot(M * r);
          p.mvs = v.dot(M * up);
          p.mrr = r.dot(M * r);
          p.mrs = r.dot(M * up);
          p.mss = up.dot(M * up);
          p.m = M;
        }
        p.triaxial = triaxial;
        p.u = u;
        p.ia2 = ia2;
        p.km = km;
        p.albedo = albedo;
        p.fixed = is_fixed;
        sc.prims.push_back(p);
      }
    }
  }
  // Silhouette lines about a tenth of a grain radius wide, at most one pixel, so that small
  // grains in a big bed are not swamped by their outlines.
  const double r_px =
      n_drawn ? radius_sum / static_cast<double>(n_drawn) * sc.cam.pixels_per_metre : 10.0;
  sc.outline_px = std::clamp(0.1 * r_px, 0.3, 1.0);
  sc.all_oblate = any_mobile && all_oblate;
  return sc;
}

// Shading constants (linear light).
struct Lighting {
  Vec3 l;  // unit vector towards the key light
  Vec3 h;  // Blinn half vector between light and eye
  double ambient = 0.22, diffuse = 0.85, specular = 0.10, shininess = 40.0;
};

Lighting make_lighting(const RenderCamera& cam) {
  Lighting L;
  // Key light from the upper left, in front of the scene (towards the camera).
  L.l = (-0.40 * cam.right + 0.60 * cam.up - 0.70 * cam.view).normalized();
  L.h = (L.l - cam.view).normalized();
  return L;
}

// Smooth 0 -> 1 over [0, w].
double ramp(double d, double w) {
  const double x = std::clamp(d / w, 0.0, 1.0);
  return x * x * (3.0 - 2.0 * x);
}

// Ray-casts one output tile (all its samples) and writes linear colours of its pixels.
void render_tile(const Scene& sc, const PeriodicXY& box, const RenderSettings& s, const Lighting& L,
                 const Rgb& bg, const std::vector<int>& list, int ti, int tj,
                 std::vector<float>& out_linear, std::vector<std::uint8_t>& out_bg) {
  const RenderCamera& cam = sc.cam;
  const Vec3 r = cam.right, up = cam.up, v = cam.view;
  const int ss = s.samples_per_axis;
  const double inv_ppm = 1.0 / cam.pixels_per_metre;
  const int i_end = std::min(s.width, (ti + 1) * kTilePixels);
  const int j_end = std::min(s.height, (tj + 1) * kTilePixels);
  const double inf = std::numeric_limits<double>::infinity();
  for (int j = tj * kTilePixels; j < j_end; ++j) {
    for (int i = ti * kTilePixels; i < i_end; ++i) {
      Rgb acc{0.0, 0.0, 0.0};
      int n_bg = 0;
      for (int sj = 0; sj < ss; ++sj) {
        for (int si = 0; si < ss; ++si) {
          // Regular sub-pixel grid (for ss = 1 the pixel centre).
          const double px = i + (si + 0.5) / ss, py = j + (sj + 0.5) / ss;
          const double X = cam.centre_x + (px - cam.area_cx) * inv_ppm;
          const double Y = cam.centre_y - (py - cam.area_cy) * inv_ppm;
          // Clip the ray X r + Y s + t v to the cell's footprint 0 <= x <= lx, 0 <= y <= ly.
          double tin = -inf, tout = inf;
          Vec3 n_in = -v;
          bool miss = false;
          for (int ax = 0; ax < 2 && !miss; ++ax) {
            const double len = ax == 0 ? box.lx : box.ly;
            const double o = X * r[ax] + Y * up[ax];
            if (std::abs(v[ax]) < 1e-12) {
              miss = o < 0.0 || o > len;
              continue;
            }
            double t0 = (0.0 - o) / v[ax], t1 = (len - o) / v[ax];
            Vec3 n0 = Vec3::Zero();
            n0[ax] = -1.0;  // entering through the x=0 (y=0) wall
            if (t0 > t1) {
              std::swap(t0, t1);
              n0[ax] = 1.0;  // entering through the x=lx (y=ly) wall
            }
            if (t0 > tin) {
              tin = t0;
              n_in = n0;
            }
            tout = std::min(tout, t1);
            miss = tin > tout;
          }
          int hit = -1;
          double best = tout, best_tau = 0.0;
          bool cut = false;
          if (!miss) {
            for (const int k : list) {
              const Prim& p = sc.prims[k];
              if (p.near > best) break;  // list sorted by near: nothing closer remains
              const double ex = X - p.cx, ey = Y - p.cy;
              if (std::abs(ex) > p.hx || std::abs(ey) > p.hy) continue;
              const double B = ex * p.mvr + ey * p.mvs;
              const double C = ex * (ex * p.mrr + 2.0 * ey * p.mrs) + ey * ey * p.mss - 1.0;
              const double disc = B * B - p.mvv * C;
              if (disc < 0.0) continue;
              const double sq = std::sqrt(disc);
              const double t0 = p.cd + (-B - sq) / p.mvv, t1 = p.cd + (-B + sq) / p.mvv;
              const double th = std::max(t0, tin);
              if (th > std::min(t1, best)) continue;
              hit = k;
              best = th;
              best_tau = th - p.cd;
              cut = t0 < tin;
            }
          }
          if (hit < 0) {
            ++n_bg;
            for (int c = 0; c < 3; ++c) acc[c] += bg[c];
            continue;
          }
          const Prim& p = sc.prims[hit];
          const double ex = X - p.cx, ey = Y - p.cy;
          const Vec3 d = ex * r + ey * up + best_tau * v;  // hit point relative to the centre
          const Vec3 md = p.triaxial ? Vec3(p.m * d) : Vec3(p.ia2 * d + p.km * p.u.dot(d) * p.u);
          double shade, spec = 0.0, edge_px;
          if (cut) {
            // Flat cut face on a cell wall; distance to its rim from the 3-D field
            // g = 1 - d^T M d with |grad g| = 2 |M d|.
            const double gfield = 1.0 - d.dot(md);
            edge_px = gfield / std::max(2.0 * md.norm(), 1e-300) * cam.pixels_per_metre;
            shade = 0.85 * (L.ambient + L.diffuse * std::max(0.0, n_in.dot(L.l)));
          } else {
            const Vec3 n = md.normalized();
            shade = L.ambient + L.diffuse * std::max(0.0, n.dot(L.l));
            spec = L.specular * std::pow(std::max(0.0, n.dot(L.h)), L.shininess);
            // Distance to the projected outline f(ex, ey) = B^2 - A C = 0, to first order
            // f / |grad f| (screen metres).
            const double B = ex * p.mvr + ey * p.mvs;
            const double C = ex * (ex * p.mrr + 2.0 * ey * p.mrs) + ey * ey * p.mss - 1.0;
            const double f = B * B - p.mvv * C;
            const double fx = 2.0 * B * p.mvr - 2.0 * p.mvv * (ex * p.mrr + ey * p.mrs);
            const double fy = 2.0 * B * p.mvs - 2.0 * p.mvv * (ex * p.mrs + ey * p.mss);
            edge_px = f / std::max(std::hypot(fx, fy), 1e-300) * cam.pixels_per_metre;
          }
          // Darken towards the silhouette so touching grains of similar colour stay apart.
          const double line = 0.25 + 0.75 * ramp(edge_px, sc.outline_px);
          for (int c = 0; c < 3; ++c) acc[c] += line * (p.albedo[c] * shade + spec);
        }
      }
      const std::size_t k = static_cast<std::size_t>(j) * s.width + i;
      const double inv = 1.0 / (ss * ss);
      for (int c = 0; c < 3; ++c) out_linear[3 * k + c] = static_cast<float>(acc[c] * inv);
      out_bg[k] = n_bg == ss * ss ? 1 : 0;
    }
  }
}

void blend(const Canvas& cv, int i, int j, const Srgb8& c, double alpha) {
  if (i < 0 || j < 0 || i >= cv.width || j >= cv.height) return;
  std::uint8_t* p = cv.rgb + 3 * (static_cast<long>(j) * cv.width + i);
  for (int k = 0; k < 3; ++k) {
    p[k] = static_cast<std::uint8_t>(std::lround((1.0 - alpha) * p[k] + alpha * c[k]));
  }
}

// The analysis slab in the side view: a translucent band across the cell and two lines.
void draw_slab(const Canvas& cv, const Scene& sc, const PeriodicXY& box, const RenderSettings& s,
               const std::vector<std::uint8_t>& is_bg) {
  const auto [zlo, zhi] = *s.slab;
  const RenderCamera& cam = sc.cam;
  const auto plo = cam.to_pixel(Vec3(0.0, 0.0, zlo));
  const auto phi = cam.to_pixel(Vec3(box.lx, 0.0, zhi));
  const int i0 = static_cast<int>(std::floor(plo[0])), i1 = static_cast<int>(std::ceil(phi[0]));
  const int jt = static_cast<int>(std::lround(phi[1])), jb = static_cast<int>(std::lround(plo[1]));
  const Srgb8 band{255, 140, 60}, line{200, 40, 20};
  // Strong tint in the gaps, a light one over the grains so their colours stay readable.
  for (int j = std::max(jt, 0); j < std::min(jb, cv.height); ++j) {
    for (int i = std::max(i0, 0); i < std::min(i1, cv.width); ++i) {
      blend(cv, i, j, band, is_bg[static_cast<std::size_t>(j) * cv.width + i] ? 0.30 : 0.10);
    }
  }
  const int lw = std::max(1, text_scale(s));
  const int ext = 3 * lw;  // lines run a little past the cell walls
  for (int w = 0; w < lw; ++w) {
    for (int i = i0 - ext; i < i1 + ext; ++i) {
      cv.set(i, jt - lw / 2 + w, line);
      cv.set(i, jb - lw / 2 + w, line);
    }
  }
  // Label: beside the right wall at mid-band if there is room before the legend, else just
  // above the upper line on a white backing.
  const int ts = text_scale(s);
  const bool mm = std::max(std::abs(zlo), std::abs(zhi)) < 1.0;
  const std::string text = fmt::format("slab {:.3g}-{:.3g} {}", mm ? 1e3 * zlo : zlo,
                                       mm ? 1e3 * zhi : zhi, mm ? "mm" : "m");
  const int tw = render_detail::text_width(text, ts), th = render_detail::kGlyphH * ts;
  const int area_w = s.width - legend_width(s);
  int li = i1 + ext + 3 * ts, lj = (jt + jb) / 2 - th / 2;
  if (li + tw > area_w) {
    li = i0 + 2 * ts;
    lj = jt - lw - th - 3 * ts;
    cv.fill_rect(li - ts, lj - ts, li + tw + ts, lj + th + ts, {255, 255, 255});
  }
  render_detail::draw_text(cv, li, lj, text, ts, line);
}

/// Text on a white backing, lower case (the built-in font has no capitals).
void draw_label(const Canvas& cv, int i, int j, const std::string& text, int ts) {
  std::string lower = text;
  for (char& ch : lower) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  const int tw = render_detail::text_width(lower, ts), th = render_detail::kGlyphH * ts;
  cv.fill_rect(i - ts, j - ts, i + tw + ts, j + th + ts, {255, 255, 255});
  render_detail::draw_text(cv, i, j, lower, ts, {30, 30, 30});
}

/// Rows the caption takes at the bottom of the image (0 without one).
int caption_height(const RenderSettings& s) {
  return s.caption.empty() ? 0 : (render_detail::kGlyphH + 6) * text_scale(s);
}

void draw_caption(const Canvas& cv, const RenderSettings& s) {
  const int ts = text_scale(s);
  draw_label(cv, 4 * ts, s.height - caption_height(s) + 2 * ts, s.caption, ts);
}

/// A bar of a round length near a fifth of the drawing area's width, lower left, its length
/// above it. Lengths in the screen plane are exact in the orthographic side and top views.
void draw_scale_bar(const Canvas& cv, const Scene& sc, const RenderSettings& s) {
  const double ppm = sc.cam.pixels_per_metre;
  const int area_w = s.width - legend_width(s);
  const double target = 0.2 * area_w / ppm;
  if (!(target > 0.0) || !std::isfinite(target)) return;
  const double p10 = std::pow(10.0, std::floor(std::log10(target)));
  double len = p10;
  for (const double m : {2.0, 5.0}) {
    if (m * p10 <= target) len = m * p10;
  }
  const int px = static_cast<int>(std::lround(len * ppm));
  const int ts = text_scale(s), bar = std::max(2, ts);
  const int i0 = 6 * ts, j = s.height - caption_height(s) - 4 * ts - bar;
  const Srgb8 ink{30, 30, 30};
  cv.fill_rect(i0 - ts, j - 2 * bar, i0 + px + ts, j + 2 * bar, {255, 255, 255});
  cv.fill_rect(i0, j, i0 + px, j + bar, ink);
  cv.fill_rect(i0, j - bar, i0 + bar, j + 2 * bar, ink);  // end ticks
  cv.fill_rect(i0 + px - bar, j - bar, i0 + px, j + 2 * bar, ink);
  const std::string label =
      len < 1.0 ? fmt::format("{:g} mm", len * 1e3) : fmt::format("{:g} m", len);
  draw_label(cv, i0, j - 2 * bar - (render_detail::kGlyphH + 2) * ts, label, ts);
}

void draw_legend(const Canvas& cv, const Scene& sc, const RenderSettings& s) {
  const int lw = legend_width(s);
  // Text size: the image's, but small enough that the widest label ("1 upright", 9 glyphs
  // after the bar) fits inside the legend column.
  const int ts = std::max(1, std::min(text_scale(s), static_cast<int>((0.775 * lw - 4) / 58)));
  const Srgb8 ink{30, 30, 30};
  const int x0 = s.width - lw + std::max(10, lw / 10);
  const int bw = std::max(12, lw / 8);
  const int top = static_cast<int>(0.22 * s.height), bot = static_cast<int>(0.72 * s.height);
  const int gh = render_detail::kGlyphH * ts;
  const std::string title = s.colour == ColourBy::Orientation ? "|cos ~|" : "z [m]";
  render_detail::draw_text(cv, x0, top - gh - 4 * ts - gh / 2, title, ts, ink);
  for (int j = top; j <= bot; ++j) {
    const double t = 1.0 - static_cast<double>(j - top) / (bot - top);
    const Rgb c = colour_map(t);
    const Srgb8 c8{linear_to_srgb8(c[0]), linear_to_srgb8(c[1]), linear_to_srgb8(c[2])};
    cv.fill_rect(x0, j, x0 + bw, j + 1, c8);
  }
  // Frame and ticks.
  cv.fill_rect(x0 - 1, top - 1, x0 + bw + 1, top, ink);
  cv.fill_rect(x0 - 1, bot + 1, x0 + bw + 1, bot + 2, ink);
  cv.fill_rect(x0 - 1, top - 1, x0, bot + 2, ink);
  cv.fill_rect(x0 + bw, top - 1, x0 + bw + 1, bot + 2, ink);
  const auto label = [&](double t) -> std::string {
    if (s.colour == ColourBy::Orientation) {
      // The colour is |cos theta| of the symmetry axis: upright for a prolate grain, lying flat
      // for an oblate one (docs/RENDER.md).
      if (t == 0.0) return sc.all_oblate ? "0 on edge" : "0 flat";
      if (t == 1.0) return sc.all_oblate ? "1 flat" : "1 upright";
      return "0.5";
    }
    return fmt::format("{:.3g}", sc.colour_lo + t * (sc.colour_hi - sc.colour_lo));
  };
  for (const double t : {0.0, 0.5, 1.0}) {
    const int j = static_cast<int>(std::lround(bot - t * (bot - top)));
    cv.fill_rect(x0 + bw, j, x0 + bw + 3 * ts, j + std::max(1, ts / 2), ink);
    render_detail::draw_text(cv, x0 + bw + 5 * ts, j - gh / 2, label(t), ts, ink);
  }
  if (sc.any_fixed && s.show_fixed) {
    const int j = bot + 4 * gh;
    const Srgb8 grey{linear_to_srgb8(srgb_to_linear(150 / 255.0)),
                     linear_to_srgb8(srgb_to_linear(150 / 255.0)),
                     linear_to_srgb8(srgb_to_linear(150 / 255.0))};
    cv.fill_rect(x0 - 1, j - 1, x0 + bw + 1, j + gh + 1, ink);
    cv.fill_rect(x0, j, x0 + bw, j + gh, grey);
    render_detail::draw_text(cv, x0 + bw + 5 * ts, j, "fixed", ts, ink);
  }
}

}  // namespace

RenderCamera frame_camera(const Grains& g, const PeriodicXY& box, const RenderSettings& s) {
  validate(g, box, s);
  return make_camera(g, box, s);
}

RgbImage render_image(const Grains& g, const PeriodicXY& box, const RenderSettings& s) {
  validate(g, box, s);
  const Scene sc = build_scene(g, box, s);
  const Lighting L = make_lighting(sc.cam);
  const Rgb bg = srgb8_to_linear(s.background);

  // Bin the primitives by the tiles their screen bounding boxes touch (counting sort into one
  // flat list), then sort each tile's list front to back by nearest possible depth.
  const int ntx = (s.width + kTilePixels - 1) / kTilePixels;
  const int nty = (s.height + kTilePixels - 1) / kTilePixels;
  const int ntiles = ntx * nty;
  const auto tile_range = [&](const Prim& p, int& a0, int& a1, int& b0, int& b1) {
    const double ppm = sc.cam.pixels_per_metre;
    const double il = sc.cam.area_cx + (p.cx - p.hx - sc.cam.centre_x) * ppm;
    const double ir = sc.cam.area_cx + (p.cx + p.hx - sc.cam.centre_x) * ppm;
    const double jt = sc.cam.area_cy - (p.cy + p.hy - sc.cam.centre_y) * ppm;
    const double jb = sc.cam.area_cy - (p.cy - p.hy - sc.cam.centre_y) * ppm;
    a0 = std::max(0, static_cast<int>(std::floor(il / kTilePixels)));
    a1 = std::min(ntx - 1, static_cast<int>(std::floor(ir / kTilePixels)));
    b0 = std::max(0, static_cast<int>(std::floor(jt / kTilePixels)));
    b1 = std::min(nty - 1, static_cast<int>(std::floor(jb / kTilePixels)));
  };
  std::vector<int> start(ntiles + 1, 0);
  for (const Prim& p : sc.prims) {
    int a0, a1, b0, b1;
    tile_range(p, a0, a1, b0, b1);
    for (int b = b0; b <= b1; ++b)
      for (int a = a0; a <= a1; ++a) ++start[b * ntx + a + 1];
  }
  for (int t = 0; t < ntiles; ++t) start[t + 1] += start[t];
  std::vector<int> flat(start[ntiles]);
  {
    std::vector<int> fill(start.begin(), start.end() - 1);
    for (int k = 0; k < static_cast<int>(sc.prims.size()); ++k) {
      int a0, a1, b0, b1;
      tile_range(sc.prims[k], a0, a1, b0, b1);
      for (int b = b0; b <= b1; ++b)
        for (int a = a0; a <= a1; ++a) flat[fill[b * ntx + a]++] = k;
    }
  }

  const std::size_t npix = static_cast<std::size_t>(s.width) * s.height;
  std::vector<float> lin(3 * npix, 0.0f);
  std::vector<std::uint8_t> is_bg(npix, 0);
  // Each tile sorts its own segment of `flat` and writes only its own pixels: no shared
  // mutable state between threads.
#pragma omp parallel
  {
    std::vector<int> list;
#pragma omp for schedule(dynamic, 4)
    for (int t = 0; t < ntiles; ++t) {
      list.assign(flat.begin() + start[t], flat.begin() + start[t + 1]);
      std::sort(list.begin(), list.end(),
                [&](int x, int y) { return sc.prims[x].near < sc.prims[y].near; });
      render_tile(sc, box, s, L, bg, list, t % ntx, t / ntx, lin, is_bg);
    }
  }

  RgbImage img;
  img.width = s.width;
  img.height = s.height;
  img.rgb.resize(3 * npix);
  for (std::size_t k = 0; k < npix; ++k) {
    for (int c = 0; c < 3; ++c) {
      // Pure background pixels get the requested colour exactly (no round-trip rounding).
      img.rgb[3 * k + c] = is_bg[k] ? s.background[c] : linear_to_srgb8(lin[3 * k + c]);
    }
  }
  const Canvas cv{img.width, img.height, img.rgb.data()};
  if (s.slab && s.view == RenderSettings::View::Side) draw_slab(cv, sc, box, s, is_bg);
  if (s.legend) draw_legend(cv, sc, s);
  if (s.scale_bar && s.view != RenderSettings::View::Oblique) draw_scale_bar(cv, sc, s);
  if (!s.caption.empty()) draw_caption(cv, s);
  return img;
}

namespace {

void append_bytes(png_structp png, png_bytep data, png_size_t len) {
  auto* out = static_cast<std::vector<std::uint8_t>*>(png_get_io_ptr(png));
  out->insert(out->end(), data, data + len);
}
void flush_nothing(png_structp) {}

// libpng reports errors by longjmp; this function creates no C++ objects after setjmp, so
// nothing is skipped when it jumps back.
bool encode_png_raw(const RgbImage& img, std::vector<std::uint8_t>& out,
                    std::vector<png_bytep>& rows) {
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  if (!png) return false;
  png_infop info = png_create_info_struct(png);
  if (!info) {
    png_destroy_write_struct(&png, nullptr);
    return false;
  }
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    return false;
  }
  png_set_write_fn(png, &out, append_bytes, flush_nothing);
  png_set_IHDR(png, info, static_cast<png_uint_32>(img.width), static_cast<png_uint_32>(img.height),
               8, PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
               PNG_FILTER_TYPE_DEFAULT);
  png_set_sRGB(png, info, PNG_sRGB_INTENT_PERCEPTUAL);
  png_set_compression_level(png, 6);
  png_set_rows(png, info, rows.data());
  png_write_png(png, info, PNG_TRANSFORM_IDENTITY, nullptr);
  png_destroy_write_struct(&png, &info);
  return true;
}

}  // namespace

std::vector<std::uint8_t> encode_png(const RgbImage& img) {
  if (img.width <= 0 || img.height <= 0 ||
      img.rgb.size() != 3 * static_cast<std::size_t>(img.width) * img.height) {
    throw std::invalid_argument(fmt::format("encode_png: image {}x{} with {} bytes is inconsistent",
                                            img.width, img.height, img.rgb.size()));
  }
  std::vector<std::uint8_t> out;
  out.reserve(img.rgb.size() / 4);
  std::vector<png_bytep> rows(img.height);
  for (int j = 0; j < img.height; ++j) {
    // libpng only reads the rows; its API is not const-correct.
    rows[j] = const_cast<png_bytep>(img.rgb.data() + 3 * static_cast<std::size_t>(j) * img.width);
  }
  if (!encode_png_raw(img, out, rows)) {
    throw std::runtime_error("encode_png: libpng failed to encode the image");
  }
  return out;
}

void write_png(const RgbImage& img, const std::filesystem::path& png) {
  namespace fs = std::filesystem;
  const fs::path dir = png.parent_path().empty() ? fs::path(".") : png.parent_path();
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) {
    throw std::runtime_error(fmt::format("cannot write image '{}': folder '{}' does not exist",
                                         png.string(), dir.string()));
  }
  const std::vector<std::uint8_t> bytes = encode_png(img);
  write_file_atomically(png, [&](std::ostream& os) {
    os.write(reinterpret_cast<const char*>(bytes.data()),
             static_cast<std::streamsize>(bytes.size()));
  });
}

void render_packing(const Grains& g, const PeriodicXY& box, const RenderSettings& s,
                    const std::filesystem::path& png) {
  write_png(render_image(g, box, s), png);
}

std::vector<std::filesystem::path> render_run_pictures(
    const Grains& g, const PeriodicXY& box, const std::optional<std::array<double, 2>>& slab,
    const std::filesystem::path& dir, int width, int height, const std::string& caption) {
  validate(g, box, RenderSettings{});
  std::vector<std::filesystem::path> written;
  const auto one = [&](const char* name, RenderSettings::View view, ColourBy colour) {
    RenderSettings s;
    s.width = width;
    s.height = height > 0 ? height : width;
    s.view = view;
    s.colour = colour;
    s.slab = slab;
    s.scale_bar = true;
    s.caption = caption;
    if (height <= 0) {
      // Fit the image to the scene's shape (a tall bed gets a tall picture), within 1:2..2:1.
      Extent e{};
      (void)make_camera(g, box, s, &e);
      const double area_w = s.width - legend_width(s);
      const double want = area_w * (e.yhi - e.ylo) / std::max(e.xhi - e.xlo, 1e-300);
      s.height = static_cast<int>(
          std::clamp(std::lround(want), std::lround(0.5 * width), std::lround(2.0 * width)));
    }
    const std::filesystem::path p = dir / name;
    render_packing(g, box, s, p);
    written.push_back(p);
  };
  one("packing_side.png", RenderSettings::View::Side, ColourBy::Orientation);
  one("packing_side_height.png", RenderSettings::View::Side, ColourBy::Height);
  one("packing_oblique.png", RenderSettings::View::Oblique, ColourBy::Orientation);
  one("packing_top.png", RenderSettings::View::Top, ColourBy::Orientation);
  return written;
}

}  // namespace sedpack
