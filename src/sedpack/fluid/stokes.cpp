#include "sedpack/fluid/stokes.hpp"

#include <fmt/format.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "sedpack/fluid/drag_closure.hpp"
#include "sedpack/geometry/spheroid.hpp"
#include "sedpack/setup/size_distribution.hpp"

namespace sedpack {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

int wrap_index(std::int64_t i, int n) {
  const auto r = static_cast<int>(i % n);
  return r < 0 ? r + n : r;
}

}  // namespace

std::string resolve_stokes_grid(const Config& cfg, StokesGrid& grid) {
  // The largest grain a random fill can hold (the reference grain when monodisperse), and its
  // length (the longest semi-axis, twice).
  const Spheroid shape = largest_grain(cfg.particles);
  const double length = 2.0 * shape.bounding_radius();
  const double dv = 2.0 * shape.equivalent_radius();
  const double w = cfg.domain.width;
  double h = cfg.fluid.cell_size;
  std::int64_t n = 0;
  if (h == 0.0) {
    n = static_cast<std::int64_t>(std::floor(w / std::max(2.5 * dv, length) * (1.0 + 1e-12)));
    if (n < 3) {
      return fmt::format(
          "fluid.cell_size = 0 (auto, about 2.5 d_v = {} m and at least 2 b = {} m): domain.width "
          "= {} m holds only {} such cells; the grid needs at least 3 across (widen domain.width "
          "or set fluid.cell_size)",
          2.5 * dv, length, w, n);
    }
    h = w / static_cast<double>(n);
  } else {
    n = std::llround(w / h);
    if (n < 1 || std::fabs(static_cast<double>(n) * h - w) > 1e-9 * w) {
      return fmt::format(
          "fluid.cell_size = {} m does not divide domain.width = {} m into a whole number of cells "
          "(the grid is periodic in x and y)",
          h, w);
    }
    if (n < 3) {
      return fmt::format(
          "fluid.cell_size = {} m gives only {} cells across domain.width = {} m; at least 3 are "
          "needed",
          h, n, w);
    }
    if (h < length * (1.0 - 1e-12)) {
      return fmt::format(
          "fluid.cell_size = {} m is smaller than a grain (2 b = {} m): the volume-averaged "
          "equations need cells larger than the grains",
          h, length);
    }
  }
  const double height = cfg.fluid.column_height > 0.0 ? cfg.fluid.column_height : cfg.domain.height;
  auto nz = static_cast<std::int64_t>(std::ceil(height / h * (1.0 - 1e-12)));
  if (cfg.fluid.column_height > 0.0 && nz < 3) {
    return fmt::format("fluid.column_height = {} m is less than 3 cells of fluid.cell_size = {} m",
                       height, h);
  }
  nz = std::max<std::int64_t>(nz, 3);
  if (n * n * nz > 50'000'000) {
    return fmt::format("fluid.cell_size = {} m gives {} x {} x {} cells, more than 5e7", h, n, n,
                       nz);
  }
  grid.nx = grid.ny = static_cast<int>(n);
  grid.nz = static_cast<int>(nz);
  grid.h = h;
  return {};
}

StokesSettings make_stokes_settings(const Config& cfg) {
  StokesSettings s;
  const std::string err = resolve_stokes_grid(cfg, s.grid);
  if (!err.empty()) throw std::invalid_argument(err);
  s.lid = cfg.fluid.top == FluidTop::Lid;
  s.density = cfg.fluid.density;
  s.viscosity = cfg.fluid.viscosity;
  s.gravity = Vec3(0.0, 0.0, -cfg.fluid.gravity);
  s.drag_area = cfg.fluid.drag_area;
  s.di_felice = cfg.fluid.voidage == Voidage::DiFelice;
  s.coupling_interval = static_cast<int>(cfg.fluid.coupling_interval);
  s.tolerance = cfg.fluid.solver_tolerance;
  s.max_iterations = static_cast<int>(cfg.fluid.solver_max_iterations);
  s.smoothing = static_cast<int>(cfg.fluid.smoothing);
  return s;
}

void StokesFluid::check_archived_sizes() const {
  const StokesGrid& G = s_.grid;
  const std::size_t nc = static_cast<std::size_t>(G.nx) * G.ny * G.nz;
  const std::size_t nzf = static_cast<std::size_t>(G.nx) * G.ny * (G.nz + 1);
  const std::size_t n = shape_.size();
  bool ok = curl_.size() == nc && drag_.size() == n && beta_.size() == n && acc_.size() == n &&
            acc_beta_.size() == n && sample_.size() == n && stencil_.size() == 4 * n;
  for (const auto* v : {&ux_, &uy_, &p_, &gpx_, &gpy_, &eps_}) ok = ok && v->size() == nc;
  for (const auto* v : {&uz_, &gpz_}) ok = ok && v->size() == nzf;
  if (ok) {
    const auto in = [](std::int32_t v, int hi) { return v >= 0 && v < hi; };
    for (std::size_t s = 0; s < stencil_.size(); ++s) {
      const Stencil& st = stencil_[s];
      // Slot 2 of each grain is the z-face stencil (nz + 1 layers), the others cell stencils
      // (nz layers); k0 + 1 is read too (see stencil()).
      const int layers = s % 4 == 2 ? G.nz + 1 : G.nz;
      ok = ok && in(st.i0, G.nx) && in(st.i1, G.nx) && in(st.j0, G.ny) && in(st.j1, G.ny) &&
           in(st.k0, layers - 1);
    }
  }
  if (!ok || interval_ < 1) {
    throw std::runtime_error("the fluid state does not match the grid or the grains (corrupt)");
  }
}

StokesFluid::StokesFluid(const StokesSettings& s, const Grains& g) : s_(s) {
  const StokesGrid& G = s_.grid;
  const std::size_t nc = static_cast<std::size_t>(G.nx) * G.ny * G.nz;
  const std::size_t nzf = static_cast<std::size_t>(G.nx) * G.ny * (G.nz + 1);
  vcell_ = G.h * G.h * G.h;
  for (auto* v :
       {&ux_, &uy_, &p_,   &gpx_, &gpy_, &eps_, &fx_, &fy_, &bx_, &by_,    &eps_new_, &solid_,
        &sx_, &sy_, &rhs_, &r_,   &z_,   &d_,   &q_,  &ex_, &ey_, &tri_c_, &tri_d_}) {
    v->assign(nc, 0.0);
  }
  for (auto* v : {&uz_, &gpz_, &fz_, &bz_, &sz_, &ez_}) v->assign(nzf, 0.0);
  std::fill(eps_.begin(), eps_.end(), 1.0);
  curl_.assign(nc, Vec3::Zero());
  const std::size_t n = g.size();
  shape_.resize(n);
  for (std::size_t k = 0; k < n; ++k) shape_[k] = DragShape::make(g.shape[k]);
  drag_.assign(n, Vec3::Zero());
  beta_.assign(n, 0.0);
  acc_.assign(n, Vec3::Zero());
  acc_beta_.assign(n, 0.0);
  sample_.assign(n, FluidSample{});
  stencil_.assign(4 * n, Stencil{0, 0, 0, 0, 0, 0.0, 0.0, 0.0});
  interval_ = s_.coupling_interval > 0 ? s_.coupling_interval : 1;
}

// ---------------------------------------------------------------------------------------------
// Stencils and interpolation
// ---------------------------------------------------------------------------------------------

StokesFluid::Stencil StokesFluid::stencil(const Vec3& x, double ox, double oy, double oz,
                                          int kmax) const {
  const StokesGrid& G = s_.grid;
  Stencil st{};
  const double sx = x.x() / G.h - ox;
  const double sy = x.y() / G.h - oy;
  const double fx0 = std::floor(sx), fy0 = std::floor(sy);
  st.fx = sx - fx0;
  st.fy = sy - fy0;
  st.i0 = wrap_index(static_cast<std::int64_t>(fx0), G.nx);
  st.i1 = st.i0 + 1 == G.nx ? 0 : st.i0 + 1;
  st.j0 = wrap_index(static_cast<std::int64_t>(fy0), G.ny);
  st.j1 = st.j0 + 1 == G.ny ? 0 : st.j0 + 1;
  const double sz = std::clamp(x.z() / G.h - oz, 0.0, static_cast<double>(kmax));
  st.k0 = std::min(static_cast<int>(std::floor(sz)), kmax - 1);
  st.fz = sz - st.k0;
  return st;
}

namespace {

/// Trilinear interpolation of a field laid out as i + nx (j + ny k).
template <class T, class S>
T interp(const std::vector<T>& f, const S& st, int nx, int ny) {
  const auto at = [&](int i, int j, int k) {
    return f[static_cast<std::size_t>(i) +
             static_cast<std::size_t>(nx) * (j + static_cast<std::size_t>(ny) * k)];
  };
  const double gx = 1.0 - st.fx, gy = 1.0 - st.fy, gz = 1.0 - st.fz;
  const int k0 = st.k0, k1 = st.k0 + 1;
  const T lo = gy * (gx * at(st.i0, st.j0, k0) + st.fx * at(st.i1, st.j0, k0)) +
               st.fy * (gx * at(st.i0, st.j1, k0) + st.fx * at(st.i1, st.j1, k0));
  const T hi = gy * (gx * at(st.i0, st.j0, k1) + st.fx * at(st.i1, st.j0, k1)) +
               st.fy * (gx * at(st.i0, st.j1, k1) + st.fx * at(st.i1, st.j1, k1));
  return gz * lo + st.fz * hi;
}

/// The transpose of interp: adds value * weight to each of the 8 nodes.
template <class S>
void spread(std::vector<double>& f, const S& st, int nx, int ny, double value) {
  const auto add = [&](int i, int j, int k, double w) {
    f[static_cast<std::size_t>(i) +
      static_cast<std::size_t>(nx) * (j + static_cast<std::size_t>(ny) * k)] += w * value;
  };
  const double gx = 1.0 - st.fx, gy = 1.0 - st.fy, gz = 1.0 - st.fz;
  const int k0 = st.k0, k1 = st.k0 + 1;
  add(st.i0, st.j0, k0, gx * gy * gz);
  add(st.i1, st.j0, k0, st.fx * gy * gz);
  add(st.i0, st.j1, k0, gx * st.fy * gz);
  add(st.i1, st.j1, k0, st.fx * st.fy * gz);
  add(st.i0, st.j0, k1, gx * gy * st.fz);
  add(st.i1, st.j0, k1, st.fx * gy * st.fz);
  add(st.i0, st.j1, k1, gx * st.fy * st.fz);
  add(st.i1, st.j1, k1, st.fx * st.fy * st.fz);
}

}  // namespace

FluidSample StokesFluid::sample_at(const Stencil* st, double eps) const {
  const int nx = s_.grid.nx, ny = s_.grid.ny;
  FluidSample fs;
  fs.u = Vec3(interp(ux_, st[0], nx, ny), interp(uy_, st[1], nx, ny), interp(uz_, st[2], nx, ny));
  fs.grad_p =
      s_.density * s_.gravity + s_.imposed_grad_p +
      Vec3(interp(gpx_, st[0], nx, ny), interp(gpy_, st[1], nx, ny), interp(gpz_, st[2], nx, ny));
  fs.half_curl = 0.5 * interp(curl_, st[3], nx, ny);
  fs.eps = eps;
  return fs;
}

FluidSample StokesFluid::interpolate(const Vec3& x) const {
  const int nz = s_.grid.nz;
  const Stencil st[4] = {stencil(x, 0.0, 0.5, 0.5, nz - 1), stencil(x, 0.5, 0.0, 0.5, nz - 1),
                         stencil(x, 0.5, 0.5, 0.0, nz), stencil(x, 0.5, 0.5, 0.5, nz - 1)};
  return sample_at(st, s_.di_felice ? interp(eps_, st[3], s_.grid.nx, s_.grid.ny) : 1.0);
}

void StokesFluid::update_samples(const Grains& g) {
  const auto n = static_cast<std::int64_t>(g.size());
  const int nz = s_.grid.nz;
#pragma omp parallel for schedule(static) if (n >= 256)
  for (std::int64_t k = 0; k < n; ++k) {
    Stencil* st = &stencil_[4 * static_cast<std::size_t>(k)];
    const Vec3& x = g.x[k];
    st[0] = stencil(x, 0.0, 0.5, 0.5, nz - 1);
    st[1] = stencil(x, 0.5, 0.0, 0.5, nz - 1);
    st[2] = stencil(x, 0.5, 0.5, 0.0, nz);
    st[3] = stencil(x, 0.5, 0.5, 0.5, nz - 1);
    const double e = s_.di_felice ? interp(eps_, st[3], s_.grid.nx, s_.grid.ny) : 1.0;
    sample_[k] = sample_at(st, e);
    if (g.fixed[k]) {
      // A fixed grain (the base layer) is not in the engine's drag loop; its drag on the fluid,
      // at rest, is computed here with the same law.
      const Vec3 rel = sample_[k].u;
      const double b = DragClosure{s_.density, s_.viscosity, s_.drag_area}.beta(
          rel, g.shape[k], long_axis(g.q[k]), shape_[k], e);
      drag_[k] = b * rel;
      beta_[k] = b;
    }
  }
}

void StokesFluid::spread_pending() {
  const int nx = s_.grid.nx, ny = s_.grid.ny;
  for (std::size_t k = 0; k < acc_.size(); ++k) {
    const Stencil* st = &stencil_[4 * k];
    const Vec3 j = -acc_[k];  // the reaction impulse on the fluid
    spread(fx_, st[0], nx, ny, j.x());
    spread(fy_, st[1], nx, ny, j.y());
    spread(fz_, st[2], nx, ny, j.z());
    const double b = acc_beta_[k];
    spread(bx_, st[0], nx, ny, b);
    spread(by_, st[1], nx, ny, b);
    spread(bz_, st[2], nx, ny, b);
    acc_[k].setZero();
    acc_beta_[k] = 0.0;
  }
}

Vec3 StokesFluid::pending_impulse() const {
  Vec3 s = Vec3::Zero();
  for (const Vec3& a : acc_) s -= a;
  return s;
}

double StokesFluid::fluid_flux(int k) const {
  const StokesGrid& G = s_.grid;
  double s = 0.0;
  for (int j = 0; j < G.ny; ++j) {
    for (int i = 0; i < G.nx; ++i) s += ez_[zface(i, j, k)] * uz_[zface(i, j, k)];
  }
  return s * G.h * G.h;
}

// ---------------------------------------------------------------------------------------------
// Volume fraction
// ---------------------------------------------------------------------------------------------

void StokesFluid::solid_volume(const Grains& g, std::vector<double>& out) const {
  const StokesGrid& G = s_.grid;
  out.assign(static_cast<std::size_t>(G.nx) * G.ny * G.nz, 0.0);
  for (std::size_t k = 0; k < g.size(); ++k) {
    const Vec3& c = g.x[k];
    const Vec3 u = long_axis(g.q[k]);
    const Spheroid& sh = g.shape[k];
    const double hh = sh.half_height(u);
    const Stencil st = stencil(c, 0.5, 0.5, 0.5, G.nz - 1);
    const int klo = std::clamp(static_cast<int>(std::floor((c.z() - hh) / G.h)), 0, G.nz - 1);
    const int khi = std::clamp(static_cast<int>(std::floor((c.z() + hh) / G.h)), 0, G.nz - 1);
    const double w00 = (1.0 - st.fx) * (1.0 - st.fy), w10 = st.fx * (1.0 - st.fy);
    const double w01 = (1.0 - st.fx) * st.fy, w11 = st.fx * st.fy;
    for (int kz = klo; kz <= khi; ++kz) {
      // The bottom and top layers extend to -inf and +inf: a grain pressed into the floor or
      // above the grid keeps its whole volume on the grid.
      const double zlo = kz == 0 ? -kInf : kz * G.h;
      const double zhi = kz == G.nz - 1 ? kInf : (kz + 1) * G.h;
      const double vol = sh.slab_volume(u, c.z(), zlo, zhi);
      out[cell(st.i0, st.j0, kz)] += w00 * vol;
      out[cell(st.i1, st.j0, kz)] += w10 * vol;
      out[cell(st.i0, st.j1, kz)] += w01 * vol;
      out[cell(st.i1, st.j1, kz)] += w11 * vol;
    }
  }
}

void StokesFluid::smooth_laterally(std::vector<double>& v) {
  // One pass: v += (1/8) sum over the 4 lateral neighbours of (v_m - v). Periodic in x and y, so
  // every layer keeps its total exactly (up to rounding): the slab volumes per layer stay exact.
  const StokesGrid& G = s_.grid;
  std::vector<double>& t = rhs_;  // scratch, overwritten later by the projection
  for (int k = 0; k < G.nz; ++k) {
    for (int j = 0; j < G.ny; ++j) {
      const int jm = j == 0 ? G.ny - 1 : j - 1, jp = j + 1 == G.ny ? 0 : j + 1;
      for (int i = 0; i < G.nx; ++i) {
        const int im = i == 0 ? G.nx - 1 : i - 1, ip = i + 1 == G.nx ? 0 : i + 1;
        const double c = v[cell(i, j, k)];
        t[cell(i, j, k)] = c + 0.125 * ((v[cell(im, j, k)] - c) + (v[cell(ip, j, k)] - c) +
                                        (v[cell(i, jm, k)] - c) + (v[cell(i, jp, k)] - c));
      }
    }
  }
  std::copy(t.begin(), t.end(), v.begin());
}

void StokesFluid::compute_eps(const Grains& g) {
  solid_volume(g, solid_);
  for (int pass = 0; pass < s_.smoothing; ++pass) smooth_laterally(solid_);
  for (std::size_t c = 0; c < solid_.size(); ++c) {
    eps_new_[c] = std::max(1.0 - solid_[c] / vcell_, s_.min_eps);
  }
  const StokesGrid& G = s_.grid;
  for (int k = 0; k < G.nz; ++k) {
    for (int j = 0; j < G.ny; ++j) {
      for (int i = 0; i < G.nx; ++i) {
        const int c = cell(i, j, k);
        ex_[c] = 0.5 * (eps_new_[c] + eps_new_[cell(i == 0 ? G.nx - 1 : i - 1, j, k)]);
        ey_[c] = 0.5 * (eps_new_[c] + eps_new_[cell(i, j == 0 ? G.ny - 1 : j - 1, k)]);
        ez_[zface(i, j, k)] =
            k == 0 ? eps_new_[c] : 0.5 * (eps_new_[c] + eps_new_[cell(i, j, k - 1)]);
      }
    }
  }
  for (int j = 0; j < G.ny; ++j) {
    for (int i = 0; i < G.nx; ++i) ez_[zface(i, j, G.nz)] = eps_new_[cell(i, j, G.nz - 1)];
  }
}

// ---------------------------------------------------------------------------------------------
// The fluid update
// ---------------------------------------------------------------------------------------------

void StokesFluid::begin_step(const Grains& g, double dt) {
  const double t0 = omp_get_wtime();
  if (!initialised_) {
    compute_eps(g);
    eps_ = eps_new_;
    initialised_ = 1;
    calls_ = 0;
    elapsed_ = 0.0;
    update_samples(g);
  } else if (pending_) {
    // The drags deposited by the previous force evaluation act over one step dt.
    for (std::size_t k = 0; k < acc_.size(); ++k) {
      acc_[k] += dt * drag_[k];
      acc_beta_[k] += dt * beta_[k];
    }
    ++calls_;
    elapsed_ += dt;
  }
  if (calls_ >= interval_) {
    spread_pending();
    advance(g, elapsed_);
    choose_interval(g, dt);
    calls_ = 0;
    elapsed_ = 0.0;
    update_samples(g);
  }
  pending_ = 1;
  seconds_ += omp_get_wtime() - t0;
}

void StokesFluid::update_now(const Grains& g, double dt_f) {
  if (!initialised_) {
    compute_eps(g);
    eps_ = eps_new_;
    initialised_ = 1;
    update_samples(g);
  } else {
    // the drags of the current samples act over dt_f (the fixed grains' own, and any deposits)
    for (std::size_t k = 0; k < acc_.size(); ++k) {
      acc_[k] += dt_f * drag_[k];
      acc_beta_[k] += dt_f * beta_[k];
    }
  }
  spread_pending();
  advance(g, dt_f);
  update_samples(g);
}

void StokesFluid::add_impulse(std::size_t k, const Vec3& drag_impulse, double beta_dt) {
  acc_[k] += drag_impulse;
  acc_beta_[k] += beta_dt;
}

void StokesFluid::advance(const Grains& g, double dt_f) {
  const StokesGrid& G = s_.grid;
  const int nx = G.nx, ny = G.ny, nz = G.nz;
  const double h = G.h, rho = s_.density, eta = s_.viscosity;
  const double vis = eta / (h * h);
  compute_eps(g);                               // eps_new_ and the face fractions ex_, ey_, ez_
  const double inv_fv = 1.0 / (dt_f * vcell_);  // impulse per face -> force density
  {
    Vec3 j = Vec3::Zero();
    for (const double v : fx_) j.x() += v;
    for (const double v : fy_) j.y() += v;
    for (const double v : fz_) j.z() += v;
    last_impulse_ = j;
  }
  // ---- predictor: u* = u + dt/(rho eps) (div(eps eta grad u) + f - eps grad p_imposed) ----
  // Laplacian-type sum over the six neighbours of node (i, j, k) of field f with face eps e,
  // with the floor/top ghost rules of the tangential components.
  const auto tangential = [&](const std::vector<double>& f, const std::vector<double>& e,
                              std::vector<double>& out, const std::vector<double>& force,
                              double imposed) {
    for (int k = 0; k < nz; ++k) {
      for (int j = 0; j < ny; ++j) {
        const int jm = j == 0 ? ny - 1 : j - 1, jp = j + 1 == ny ? 0 : j + 1;
        for (int i = 0; i < nx; ++i) {
          const int im = i == 0 ? nx - 1 : i - 1, ip = i + 1 == nx ? 0 : i + 1;
          const int c = cell(i, j, k);
          const double un = f[c], en = e[c];
          double lap = 0.0;
          for (const int m : {cell(im, j, k), cell(ip, j, k), cell(i, jm, k), cell(i, jp, k)}) {
            lap += 0.5 * (en + e[m]) * (f[m] - un);
          }
          if (k > 0) {
            const int m = cell(i, j, k - 1);
            lap += 0.5 * (en + e[m]) * (f[m] - un);
          } else {
            lap += en * (-2.0 * un);  // no-slip floor: ghost value -u
          }
          if (k + 1 < nz) {
            const int m = cell(i, j, k + 1);
            lap += 0.5 * (en + e[m]) * (f[m] - un);
          } else if (s_.lid) {
            lap += en * (-2.0 * un);  // no-slip lid
          }                           // open top: no shear stress, ghost value +u
          out[c] = un + dt_f / (rho * en) * (vis * lap + force[c] * inv_fv - en * imposed);
        }
      }
    }
  };
  tangential(ux_, ex_, sx_, fx_, s_.imposed_grad_p.x());
  tangential(uy_, ey_, sy_, fy_, s_.imposed_grad_p.y());
  for (int k = 0; k <= nz; ++k) {
    for (int j = 0; j < ny; ++j) {
      const int jm = j == 0 ? ny - 1 : j - 1, jp = j + 1 == ny ? 0 : j + 1;
      for (int i = 0; i < nx; ++i) {
        const int c = zface(i, j, k);
        if (k == 0 || (k == nz && s_.lid)) {
          sz_[c] = 0.0;
          continue;
        }
        const int im = i == 0 ? nx - 1 : i - 1, ip = i + 1 == nx ? 0 : i + 1;
        const double un = uz_[c], en = ez_[c];
        double lap = 0.0;
        for (const int m : {zface(im, j, k), zface(ip, j, k), zface(i, jm, k), zface(i, jp, k),
                            zface(i, j, k - 1)}) {
          lap += 0.5 * (en + ez_[m]) * (uz_[m] - un);
        }
        if (k < nz) {
          const int m = zface(i, j, k + 1);
          lap += 0.5 * (en + ez_[m]) * (uz_[m] - un);
        }
        sz_[c] = un + dt_f / (rho * en) * (vis * lap + fz_[c] * inv_fv);
      }
    }
  }
  // ---- projection: A p = -h^2 (rho / dt) (div(eps u*) + (eps_new - eps_old) / dt) ----
  for (int k = 0; k < nz; ++k) {
    for (int j = 0; j < ny; ++j) {
      const int jp = j + 1 == ny ? 0 : j + 1;
      for (int i = 0; i < nx; ++i) {
        const int ip = i + 1 == nx ? 0 : i + 1;
        const int c = cell(i, j, k);
        const double div = (ex_[cell(ip, j, k)] * sx_[cell(ip, j, k)] - ex_[c] * sx_[c] +
                            ey_[cell(i, jp, k)] * sy_[cell(i, jp, k)] - ey_[c] * sy_[c] +
                            ez_[zface(i, j, k + 1)] * sz_[zface(i, j, k + 1)] -
                            ez_[zface(i, j, k)] * sz_[zface(i, j, k)]) /
                           h;
        rhs_[c] = -h * h * rho / dt_f * (div + (eps_new_[c] - eps_[c]) / dt_f);
      }
    }
  }
  solve_pressure(dt_f);
  // ---- correction u = u* - dt / rho grad p; grad p stored for the grains ----
  const double cf = dt_f / rho;
  for (int k = 0; k < nz; ++k) {
    for (int j = 0; j < ny; ++j) {
      const int jm = j == 0 ? ny - 1 : j - 1;
      for (int i = 0; i < nx; ++i) {
        const int im = i == 0 ? nx - 1 : i - 1;
        const int c = cell(i, j, k);
        gpx_[c] = (p_[c] - p_[cell(im, j, k)]) / h;
        gpy_[c] = (p_[c] - p_[cell(i, jm, k)]) / h;
        ux_[c] = sx_[c] - cf * gpx_[c];
        uy_[c] = sy_[c] - cf * gpy_[c];
      }
    }
  }
  for (int k = 1; k <= nz; ++k) {
    for (int j = 0; j < ny; ++j) {
      for (int i = 0; i < nx; ++i) {
        const int c = zface(i, j, k);
        if (k < nz) {
          gpz_[c] = (p_[cell(i, j, k)] - p_[cell(i, j, k - 1)]) / h;
          uz_[c] = sz_[c] - cf * gpz_[c];
        } else if (!s_.lid) {
          gpz_[c] = (0.0 - p_[cell(i, j, nz - 1)]) / (0.5 * h);
          uz_[c] = sz_[c] - cf * gpz_[c];
        } else {
          gpz_[c] = gpz_[zface(i, j, nz - 1)];
          uz_[c] = 0.0;
        }
      }
    }
  }
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      gpz_[zface(i, j, 0)] = gpz_[zface(i, j, 1)];
      uz_[zface(i, j, 0)] = 0.0;
    }
  }
  // ---- vorticity at the cell centres ----
  const auto ucx = [&](int i, int j, int k) {
    return 0.5 * (ux_[cell(i, j, k)] + ux_[cell(i + 1 == nx ? 0 : i + 1, j, k)]);
  };
  const auto ucy = [&](int i, int j, int k) {
    return 0.5 * (uy_[cell(i, j, k)] + uy_[cell(i, j + 1 == ny ? 0 : j + 1, k)]);
  };
  const auto ucz = [&](int i, int j, int k) {
    return 0.5 * (uz_[zface(i, j, k)] + uz_[zface(i, j, k + 1)]);
  };
  for (int k = 0; k < nz; ++k) {
    const int km = std::max(k - 1, 0), kp = std::min(k + 1, nz - 1);
    const double dz = (kp - km) * h;
    for (int j = 0; j < ny; ++j) {
      const int jm = j == 0 ? ny - 1 : j - 1, jp = j + 1 == ny ? 0 : j + 1;
      for (int i = 0; i < nx; ++i) {
        const int im = i == 0 ? nx - 1 : i - 1, ip = i + 1 == nx ? 0 : i + 1;
        const double duz_dy = (ucz(i, jp, k) - ucz(i, jm, k)) / (2.0 * h);
        const double duz_dx = (ucz(ip, j, k) - ucz(im, j, k)) / (2.0 * h);
        const double duy_dx = (ucy(ip, j, k) - ucy(im, j, k)) / (2.0 * h);
        const double dux_dy = (ucx(i, jp, k) - ucx(i, jm, k)) / (2.0 * h);
        const double duy_dz = (ucy(i, j, kp) - ucy(i, j, km)) / dz;
        const double dux_dz = (ucx(i, j, kp) - ucx(i, j, km)) / dz;
        curl_[cell(i, j, k)] = Vec3(duz_dy - duy_dz, dux_dz - duz_dx, duy_dx - dux_dy);
      }
    }
  }
  // ---- drag stiffness of this interval (for the next interval), then reset ----
  double rate = 0.0;
  for (std::size_t c = 0; c < bx_.size(); ++c) {
    rate = std::max(rate, std::max(bx_[c] / ex_[c], by_[c] / ey_[c]));
  }
  for (std::size_t c = 0; c < bz_.size(); ++c) rate = std::max(rate, bz_[c] / ez_[c]);
  drag_rate_ = rate * inv_fv / rho;  // [1/s]: max over faces of beta density / (rho eps)
  for (auto* v : {&fx_, &fy_, &fz_, &bx_, &by_, &bz_}) std::fill(v->begin(), v->end(), 0.0);
  eps_.swap(eps_new_);
  ++updates_;
  for (const double v : ux_) {
    if (!std::isfinite(v)) {
      throw FluidSolveError(
          fmt::format("the fluid velocity became non-finite at fluid update {}", updates_));
    }
  }
}

void StokesFluid::choose_interval(const Grains& g, double dt) {
  if (s_.coupling_interval > 0) {
    interval_ = s_.coupling_interval;
    return;
  }
  // Adaptive: grains move at most 5 % of a cell between updates, and the explicit viscous and
  // drag-reaction terms of the fluid update stay well inside their stability limit.
  double vmax = 0.0;
  for (std::size_t k = 0; k < g.size(); ++k) vmax = std::max(vmax, g.v[k].norm());
  for (const double v : uz_) vmax = std::max(vmax, std::fabs(v));
  const double h = s_.grid.h;
  const double visc_rate = 6.0 * (1.0 + 1.0 / s_.min_eps) * s_.viscosity / (s_.density * h * h);
  double dtf = 0.8 / (visc_rate + drag_rate_);
  if (vmax > 0.0) dtf = std::min(dtf, 0.05 * h / vmax);
  const double n = std::floor(dtf / dt);
  interval_ = static_cast<int>(std::clamp(n, 1.0, 1e5));
}

// ---------------------------------------------------------------------------------------------
// Pressure solve: conjugate gradient, z-line (tridiagonal) preconditioner
// ---------------------------------------------------------------------------------------------

void StokesFluid::apply_A(const std::vector<double>& x, std::vector<double>& y) const {
  const StokesGrid& G = s_.grid;
  const int nx = G.nx, ny = G.ny, nz = G.nz;
  for (int k = 0; k < nz; ++k) {
    for (int j = 0; j < ny; ++j) {
      const int jm = j == 0 ? ny - 1 : j - 1, jp = j + 1 == ny ? 0 : j + 1;
      for (int i = 0; i < nx; ++i) {
        const int im = i == 0 ? nx - 1 : i - 1, ip = i + 1 == nx ? 0 : i + 1;
        const int c = cell(i, j, k);
        const double pc = x[c];
        double s =
            ex_[c] * (pc - x[cell(im, j, k)]) + ex_[cell(ip, j, k)] * (pc - x[cell(ip, j, k)]) +
            ey_[c] * (pc - x[cell(i, jm, k)]) + ey_[cell(i, jp, k)] * (pc - x[cell(i, jp, k)]);
        if (k > 0) s += ez_[zface(i, j, k)] * (pc - x[cell(i, j, k - 1)]);
        if (k + 1 < nz) {
          s += ez_[zface(i, j, k + 1)] * (pc - x[cell(i, j, k + 1)]);
        } else if (!s_.lid) {
          s += 2.0 * ez_[zface(i, j, nz)] * pc;  // p = 0 half a cell above
        }
        y[c] = s;
      }
    }
  }
  if (s_.lid) y[0] += pin_ * x[0];  // fixes the free constant: p = 0 in cell 0
}

void StokesFluid::precondition(const std::vector<double>& r, std::vector<double>& z) {
  // Exact solve of the z-couplings of every column (Thomas algorithm with the factors of
  // factor_preconditioner); an SPD block-diagonal preconditioner.
  const StokesGrid& G = s_.grid;
  const int nx = G.nx, ny = G.ny, nz = G.nz;
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      double prev = 0.0;
      for (int k = 0; k < nz; ++k) {
        const int c = cell(i, j, k);
        const double off = k > 0 ? -ez_[zface(i, j, k)] : 0.0;
        prev = (r[c] - off * prev) * tri_d_[c];
        z[c] = prev;
      }
      for (int k = nz - 2; k >= 0; --k) {
        const int c = cell(i, j, k);
        z[c] -= tri_c_[c] * z[cell(i, j, k + 1)];
      }
    }
  }
}

void StokesFluid::factor_preconditioner() {
  const StokesGrid& G = s_.grid;
  const int nx = G.nx, ny = G.ny, nz = G.nz;
  for (int j = 0; j < ny; ++j) {
    const int jp = j + 1 == ny ? 0 : j + 1;
    for (int i = 0; i < nx; ++i) {
      const int ip = i + 1 == nx ? 0 : i + 1;
      double cprev = 0.0;
      for (int k = 0; k < nz; ++k) {
        const int c = cell(i, j, k);
        double diag = ex_[c] + ex_[cell(ip, j, k)] + ey_[c] + ey_[cell(i, jp, k)];
        const double lo = k > 0 ? ez_[zface(i, j, k)] : 0.0;
        double up = 0.0;
        if (k + 1 < nz) {
          up = ez_[zface(i, j, k + 1)];
          diag += up;
        } else if (!s_.lid) {
          diag += 2.0 * ez_[zface(i, j, nz)];
        }
        diag += lo;
        if (s_.lid && c == 0) diag += pin_;
        // Thomas: d'_k = 1 / (diag_k - off_k c'_{k-1}), c'_k = up_k d'_k (off = -lo, up = -up).
        const double inv = 1.0 / (diag - lo * cprev);
        tri_d_[c] = inv;
        tri_c_[c] = -up * inv;
        cprev = tri_c_[c];
      }
    }
  }
}

void StokesFluid::solve_pressure(double dt_f) {
  const std::size_t n = p_.size();
  if (s_.lid) {
    // Closed box: the Neumann problem needs a right-hand side of zero sum (the solid volume is
    // conserved, so it is, up to rounding); remove the rounding.
    double sum = 0.0;
    for (const double v : rhs_) sum += v;
    const double mean = sum / static_cast<double>(n);
    for (double& v : rhs_) v -= mean;
    pin_ = ex_[0] + ey_[0] + ez_[zface(0, 0, 1)];
  }
  factor_preconditioner();
  double bb = 0.0;
  for (const double v : rhs_) bb += v * v;
  iterations_ = 0;
  if (bb == 0.0) {
    std::fill(p_.begin(), p_.end(), 0.0);
    return;
  }
  // Warm start from the previous pressure (it changes slowly between updates).
  (void)dt_f;
  apply_A(p_, q_);
  double rr = 0.0;
  for (std::size_t c = 0; c < n; ++c) {
    r_[c] = rhs_[c] - q_[c];
    rr += r_[c] * r_[c];
  }
  const double stop = s_.tolerance * s_.tolerance * bb;
  precondition(r_, z_);
  double rz = 0.0;
  for (std::size_t c = 0; c < n; ++c) {
    d_[c] = z_[c];
    rz += r_[c] * z_[c];
  }
  while (rr > stop) {
    if (iterations_ >= s_.max_iterations) {
      throw FluidSolveError(fmt::format(
          "the fluid pressure solve did not converge: relative residual {:.3g} after {} "
          "iterations (fluid.solver_tolerance = {:.3g}, fluid.solver_max_iterations = {}; grid "
          "{} x {} x {}, fluid update {})",
          std::sqrt(rr / bb), iterations_, s_.tolerance, s_.max_iterations, s_.grid.nx, s_.grid.ny,
          s_.grid.nz, updates_ + 1));
    }
    apply_A(d_, q_);
    double dq = 0.0;
    for (std::size_t c = 0; c < n; ++c) dq += d_[c] * q_[c];
    const double alpha = rz / dq;
    rr = 0.0;
    for (std::size_t c = 0; c < n; ++c) {
      p_[c] += alpha * d_[c];
      r_[c] -= alpha * q_[c];
      rr += r_[c] * r_[c];
    }
    ++iterations_;
    if (!std::isfinite(rr)) {
      throw FluidSolveError(
          fmt::format("the fluid pressure solve diverged (fluid update {})", updates_ + 1));
    }
    precondition(r_, z_);
    double rz_new = 0.0;
    for (std::size_t c = 0; c < n; ++c) rz_new += r_[c] * z_[c];
    const double beta = rz_new / rz;
    rz = rz_new;
    for (std::size_t c = 0; c < n; ++c) d_[c] = z_[c] + beta * d_[c];
  }
}

}  // namespace sedpack
