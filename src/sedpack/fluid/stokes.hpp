// fluid.model = "stokes": the volume-averaged Stokes equations ("model A" of Anderson & Jackson;
// Zhou et al., J. Fluid Mech. 661 (2010) 482) on a staggered (MAC) grid, two-way coupled to the
// grains (docs/FLUID.md).
//
//   rho_f d(eps u)/dt = -eps grad p + div(eps eta grad u) + f,   d eps/dt + div(eps u) = 0,
//
// with p the pressure less its hydrostatic part and f the grains' drag reaction per unit volume.
// The grid is periodic in x and y, has a no-slip floor at z = 0 and a lid (no slip) or an open
// top (p = 0, no shear stress) at z = nz h. Cells are cubes of side h.
//
// Coupling: the engine calls begin_step once per force evaluation. Each call adds the drag each
// grain deposited in the previous call, times dt, to that grain's impulse. Every `interval` calls
// (adaptive by default) the model updates the fluid over the elapsed time: it spreads each grain's
// impulse onto the grid with the trilinear weights that were used to interpolate the fluid
// velocity to that grain since the last update (so the reaction on the fluid is exactly minus the
// sum of the drags: momentum is conserved), maps eps from the grains' exact slab volumes, takes an
// explicit viscous and drag predictor, and projects, with the pressure equation solved by a
// preconditioned conjugate gradient (z-line preconditioner). It then caches, per grain, the
// interpolation stencils and the sample (u, total grad p, curl u / 2, eps) at the grain's
// position, which `sample` returns until the next update: between updates the fluid is frozen.
//
// Determinism: every grid sum runs serially in grain order or cell order; per-grain work writes
// only grain k's slots. Results do not depend on the number of threads.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "sedpack/config/params.hpp"
#include "sedpack/fluid/fluid_model.hpp"
#include "sedpack/forces/drag.hpp"
#include "sedpack/state/grains.hpp"

namespace sedpack {

/// The pressure solve failed (no convergence, or a non-finite fluid state). The run driver turns
/// it into a SimulationError that names the last good checkpoint.
struct FluidSolveError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// Grid dimensions resolved from the config.
struct StokesGrid {
  int nx = 0, ny = 0, nz = 0;
  double h = 0.0;  ///< cell side [m]
};

/// Resolves fluid.cell_size (0 = auto) and fluid.column_height (0 = domain.height) into a grid.
/// Returns an empty string and fills `grid`, or the reason the grid cannot work (naming the key).
std::string resolve_stokes_grid(const Config& cfg, StokesGrid& grid);

/// Everything StokesFluid needs, resolved from the config (see make_stokes_settings).
struct StokesSettings {
  StokesGrid grid;
  bool lid = true;          ///< fluid.top_boundary = "lid" (true) or "open"
  double density = 1000.0;  ///< rho_f [kg/m^3]
  double viscosity = 0.1;   ///< eta [Pa s]
  Vec3 gravity = Vec3(0.0, 0.0, -9.81);
  DragArea drag_area = DragArea::Projected;
  bool di_felice = false;     ///< fluid.voidage = "di_felice"
  int coupling_interval = 0;  ///< DEM steps per fluid update, 0 = adaptive
  double tolerance = 1e-8;    ///< relative residual of the pressure solve
  int max_iterations = 2000;  ///< of the pressure solve
  double min_eps = 0.2;       ///< floor on eps in the fluid equations (dense contacts)
  int smoothing = 0;          ///< lateral smoothing passes of the solid volume (fluid.smoothing)
  /// Imposed mean pressure gradient (horizontal), part of the total grad p the grains and the
  /// fluid feel; zero in runs (tests use it to drive a flow through a fixed bed).
  Vec3 imposed_grad_p = Vec3::Zero();
};

StokesSettings make_stokes_settings(const Config& cfg);

class StokesFluid {
 public:
  StokesFluid() = default;
  StokesFluid(const StokesSettings& s, const Grains& g);

  // ---- FluidModelPolicy ----
  void begin_step(const Grains& g, double dt);
  [[nodiscard]] FluidSample sample(std::size_t k, const Vec3& /*x*/) const { return sample_[k]; }
  void deposit(std::size_t k, const Vec3& drag, double beta) {
    drag_[k] = drag;
    beta_[k] = beta;
  }

  template <class Ar>
  void archive(Ar& ar) {
    ar(ux_);
    ar(uy_);
    ar(uz_);
    ar(p_);
    ar(gpx_);
    ar(gpy_);
    ar(gpz_);
    ar(curl_);
    ar(eps_);
    ar(drag_);
    ar(acc_);
    ar(acc_beta_);
    ar(beta_);
    ar(sample_);
    ar(stencil_);
    ar(calls_);
    ar(interval_);
    ar(elapsed_);
    ar(updates_);
    ar(iterations_);
    ar(initialised_);
    ar(pending_);
    ar(drag_rate_);
    check_archived_sizes();
  }

  // ---- inspection (tests, diagnostics, docs) ----
  [[nodiscard]] const StokesSettings& settings() const { return s_; }
  [[nodiscard]] const StokesGrid& grid() const { return s_.grid; }
  [[nodiscard]] std::int64_t updates() const { return updates_; }
  [[nodiscard]] int interval() const { return interval_; }
  [[nodiscard]] std::int64_t last_iterations() const { return iterations_; }
  [[nodiscard]] double seconds() const { return seconds_; }  ///< wall time in begin_step
  /// Fluid volume fraction of cell (i, j, k).
  [[nodiscard]] double eps(int i, int j, int k) const { return eps_[cell(i, j, k)]; }
  [[nodiscard]] double pressure(int i, int j, int k) const { return p_[cell(i, j, k)]; }
  /// Face velocities: ux at (i h, (j+1/2) h, (k+1/2) h), uy likewise, uz at ((i+1/2) h, ...,
  /// k h) with k in [0, nz].
  [[nodiscard]] double ux(int i, int j, int k) const { return ux_[cell(i, j, k)]; }
  [[nodiscard]] double uy(int i, int j, int k) const { return uy_[cell(i, j, k)]; }
  [[nodiscard]] double uz(int i, int j, int k) const { return uz_[zface(i, j, k)]; }
  /// Dynamic pressure gradient at the z faces (total minus rho_f g).
  [[nodiscard]] double grad_pz(int i, int j, int k) const { return gpz_[zface(i, j, k)]; }
  /// Solid volume of every cell from grains (exact slab volumes, bilinear lateral weights;
  /// without the optional smoothing).
  void solid_volume(const Grains& g, std::vector<double>& out) const;
  /// eps of the last update, per cell (with the smoothing and the floor min_eps).
  [[nodiscard]] const std::vector<double>& eps_field() const { return eps_; }
  /// The fluid state interpolated at a point (the same weights as for a grain there).
  [[nodiscard]] FluidSample interpolate(const Vec3& x) const;
  /// The reaction impulse [N s] the grains have handed to the fluid since the last update (minus
  /// the sum of their drag impulses); the next update spreads it onto the grid.
  [[nodiscard]] Vec3 pending_impulse() const;
  /// The reaction impulse spread onto the grid by the last update, summed over all faces [N s]
  /// (the floor and lid faces included: the walls take that part).
  [[nodiscard]] Vec3 last_grid_impulse() const { return last_impulse_; }
  /// Adds a drag impulse on grain k (and beta times its duration) directly (tests).
  void add_impulse(std::size_t k, const Vec3& drag_impulse, double beta_dt);
  /// Net volume flux through the horizontal face plane z = k h: sum of eps u_z h^2 [m^3/s].
  [[nodiscard]] double fluid_flux(int k) const;
  /// Runs one fluid update now with time step dt_f (tests): as if the grains had held their
  /// current drags (the deposited ones, and the fixed grains' own) for dt_f.
  void update_now(const Grains& g, double dt_f);
  /// The pressure equation of the last update, A p = b (tests: the reference solve).
  void pressure_operator(const std::vector<double>& x, std::vector<double>& y) const {
    apply_A(x, y);
  }
  [[nodiscard]] const std::vector<double>& pressure_rhs() const { return rhs_; }
  [[nodiscard]] const std::vector<double>& pressure_field() const { return p_; }

  /// Interpolation stencil of a point for one staggered grid (trilinear, periodic x and y,
  /// clamped in z).
  struct Stencil {
    std::int32_t i0, i1, j0, j1, k0;
    double fx, fy, fz;
  };

  /// After a load: every archived array has the size of this grid and these grains, and every
  /// stencil index lies on the grid; throws std::runtime_error otherwise (a checkpoint whose
  /// checksum matches always passes; the check guards the reader against crafted files).
  void check_archived_sizes() const;

 private:
  [[nodiscard]] int cell(int i, int j, int k) const {
    return i + s_.grid.nx * (j + s_.grid.ny * k);
  }
  [[nodiscard]] int zface(int i, int j, int k) const {
    return i + s_.grid.nx * (j + s_.grid.ny * k);
  }
  [[nodiscard]] Stencil stencil(const Vec3& x, double ox, double oy, double oz, int kmax) const;
  [[nodiscard]] FluidSample sample_at(const Stencil* st, double eps) const;
  void spread_pending();
  void advance(const Grains& g, double dt_f);
  void update_samples(const Grains& g);
  void compute_eps(const Grains& g);
  void smooth_laterally(std::vector<double>& v);
  void solve_pressure(double dt_f);
  void apply_A(const std::vector<double>& x, std::vector<double>& y) const;
  void precondition(const std::vector<double>& r, std::vector<double>& z);
  void factor_preconditioner();
  void choose_interval(const Grains& g, double dt);

  StokesSettings s_;
  double vcell_ = 0.0;
  // per-grain constants
  std::vector<DragShape> shape_;
  // grid state (archived)
  std::vector<double> ux_, uy_, uz_, p_;
  std::vector<double> gpx_, gpy_, gpz_;  ///< dynamic grad p at the faces
  std::vector<Vec3> curl_;               ///< curl u at the cell centres
  std::vector<double> eps_;              ///< eps of the last update, per cell
  // scratch of an update: the reaction impulse [N s] and beta * time [kg] per face
  std::vector<double> fx_, fy_, fz_;
  std::vector<double> bx_, by_, bz_;
  // per-grain coupling state (archived)
  std::vector<Vec3> drag_;  ///< the drag deposited by the last force evaluation
  std::vector<double> beta_;
  std::vector<Vec3> acc_;         ///< drag impulse since the last update [N s]
  std::vector<double> acc_beta_;  ///< beta * time since the last update [kg]
  std::vector<FluidSample> sample_;
  std::vector<Stencil> stencil_;  ///< 4 per grain: ux, uy, uz, cell centres
  std::int64_t calls_ = 0;        ///< begin_step calls since the last update
  int interval_ = 1;
  double elapsed_ = 0.0;  ///< simulated time since the last update
  std::int64_t updates_ = 0;
  std::int64_t iterations_ = 0;
  std::uint8_t initialised_ = 0;
  std::uint8_t pending_ = 0;  ///< drag_ holds deposits not yet spread
  // scratch (not archived)
  std::vector<double> eps_new_, solid_, sx_, sy_, sz_, rhs_, r_, z_, d_, q_;
  std::vector<double> ex_, ey_, ez_;  ///< eps at the faces
  std::vector<double> tri_c_, tri_d_;
  double pin_ = 0.0;        ///< diagonal added to cell 0 (closed box: fixes the constant in p)
  double drag_rate_ = 0.0;  ///< [1/s] drag stiffness of the last interval
  double seconds_ = 0.0;
  Vec3 last_impulse_ = Vec3::Zero();
};

static_assert(FluidModelPolicy<StokesFluid>);

}  // namespace sedpack
