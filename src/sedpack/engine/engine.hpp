// The time stepper: one neighbour loop over the pair list that owns the iteration, a contact law
// and a fluid model as compile-time policies, and a fixed-order per-grain force gather.
//
// Step (velocity Verlet / kick-drift-kick, docs/PHYSICS.md section 8):
//   kick dt/2 -> drift dt (translation; the exact free rotation of a symmetric top for
//   spheroids, the NO_SQUISH splitting otherwise) -> rebuild the pair list if stale -> forces ->
//   kick dt/2.
// Velocity-dependent forces (dashpots, drag) see the half-step velocities. Linear drag terms
// (translational beta and rotational gamma) are integrated exactly over each kick with the
// relaxation factor (1 - exp(-x))/x, so drag never limits the time step.
//
// Determinism: every per-pair and per-grain computation depends only on its own inputs; each
// grain sums its pair forces in increasing pair order. Results are bitwise identical for any
// number of OpenMP threads.
#pragma once

#include <omp.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "sedpack/config/params.hpp"
#include "sedpack/contact/floor.hpp"
#include "sedpack/contact/periodic.hpp"
#include "sedpack/contact/perram_wertheim.hpp"
#include "sedpack/engine/archive.hpp"
#include "sedpack/engine/shape_policy.hpp"
#include "sedpack/fluid/drag_closure.hpp"
#include "sedpack/fluid/fluid_model.hpp"
#include "sedpack/forces/contact_law.hpp"
#include "sedpack/forces/drag.hpp"
#include "sedpack/geometry/forced_inline.hpp"
#include "sedpack/neighbor/pair_list.hpp"
#include "sedpack/state/contact_record.hpp"
#include "sedpack/state/grains.hpp"

namespace sedpack {

/// Raised when the state becomes non-finite or an overlap runs away.
struct SimulationError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// Sleeping (docs/PHYSICS.md, "Sleeping"): a mobile grain that has been at rest for `steps`
/// consecutive steps (speed and tip speed below `speed`, net force and torque below
/// `force_ratio` of its buoyant weight, resp. weight times r_v) is no longer integrated: its
/// velocities are zeroed, its position and orientation frozen, and every contact between two
/// grains that are asleep or fixed keeps the force of its last evaluation (no PW solve, no law).
/// Its net force is still summed every step; at or above `wake_ratio` (force or torque) it wakes.
/// With wake_ratio at most the static criterion's ratios, a grain asleep is static by that
/// criterion, so the stop rule and the analysis see no difference in kind.
struct SleepSettings {
  bool enabled = false;
  double speed = 1e-6;        ///< [m/s]
  double force_ratio = 5e-3;  ///< [-] to fall asleep
  double wake_ratio = 1e-2;   ///< [-] to wake
  std::int64_t steps = 1;     ///< [steps] at rest this long before sleeping
};

/// Long steps for free grains (docs/PHYSICS.md, "Long steps for free grains"): every `substeps`
/// steps the engine picks the mobile grains that cannot touch anything over the next `substeps`
/// steps (no contact, every listed neighbour and the floor farther than the grains can close in
/// that time, and the grain cannot make the pair list stale), leaves them out of every loop of
/// those steps, and then advances them over the whole interval at once with the exact solution
/// of gravity, buoyancy and linear drag (drag coefficient of the interval's first step).
/// Quiescent fluid only.
struct MultirateSettings {
  bool enabled = false;
  std::int64_t substeps = 50;  ///< [steps] the long step
};

/// Settings the stepper needs, derived once from the Config (see make_engine_settings).
struct EngineSettings {
  PeriodicXY box;
  double dt = 1e-6;                      ///< [s]
  Vec3 gravity = Vec3(0.0, 0.0, -9.81);  ///< [m/s^2] (the config sets only its z part)
  double fluid_density = 0.0;            ///< [kg/m^3], 0 = dry
  double viscosity = 0.0;                ///< [Pa s]
  DragArea drag_area = DragArea::Projected;
  double skin = 4e-4;              ///< [m] Verlet skin
  double floor_z = 0.0;            ///< [m] the floor plane (always a contact surface)
  double max_overlap_ratio = 0.5;  ///< stop when an overlap exceeds this fraction of a
  /// [m] a grain whose |z| reaches this has left the domain: the run stops (SimulationError)
  /// before the pair list is rebuilt over an absurd extent.
  double z_limit = std::numeric_limits<double>::infinity();
  SleepSettings sleep;
  MultirateSettings multirate;
};

/// Contact time of the linear spring-dashpot and the time step "auto" (docs/PHYSICS.md
/// section 9): the smallest effective mass includes the rotational lever arm b - a of each grain.
struct TimeStepInfo {
  double contact_time = 0.0;  ///< t_c [s]
  double dt = 0.0;            ///< t_c / steps_per_collision [s]
};
TimeStepInfo auto_time_step(const Grains& g, const ContactParams& c, int steps_per_collision);

/// Per-step diagnostics, computed after each step (reductions in a fixed order).
struct StepDiagnostics {
  double kinetic_energy = 0.0;     ///< translational + rotational, mobile grains [J]
  double max_speed = 0.0;          ///< [m/s]
  std::int64_t contacts = 0;       ///< grain-grain + grain-floor contacts
  std::int64_t settled = 0;        ///< mobile grains meeting the static criterion
  std::int64_t asleep = 0;         ///< mobile grains asleep (SleepSettings)
  std::int64_t in_contact = 0;     ///< mobile grains with at least one contact
  std::int64_t long_steps = 0;     ///< grains on the last long step (MultirateSettings)
  double max_overlap_ratio = 0.0;  ///< max overlap / a
  double mean_z = 0.0;             ///< [m] mean centre height z of the mobile grains
};

/// Static-packing thresholds (docs/PHYSICS.md section 11).
struct SettleCriterion {
  double force_ratio = 5e-2;
  double torque_ratio = 5e-2;
  double speed = 1e-3;
};

/// Phases of a step, for the optional per-phase timers (Engine's third template argument).
enum class Phase : int { Neighbour = 0, Shapes, PairLoop, Gather, Integrate, Count };

/// The default: no timers. Every timer call compiles to nothing (`if constexpr`), so the
/// production engine (Engine<Law, Fluid> with the default Timers) carries no timing code at all.
struct NoPhaseTimers {
  static constexpr bool enabled = false;
};

/// Wall-clock seconds per phase, summed over steps (benchmarks instantiate
/// Engine<Law, Fluid, PhaseTimers>: a different type, so no ODR clash with the library's engine).
/// Pair loop = bounding-sphere test and PW plus the contact law; Gather = per-grain sum,
/// floor, buoyancy and drag; Integrate = kicks, drift (with the grains' shapes and the staleness
/// test) and the net-force store. Shapes is counted only outside step() (refresh_forces).
struct PhaseTimers {
  static constexpr bool enabled = true;
  double seconds[static_cast<int>(Phase::Count)] = {};
};

/// The stepper. Its policies, each chosen once per run: Law, the contact force law
/// (forces/contact_law.hpp); Fluid, the fluid model (fluid/fluid_model.hpp); Timers, the
/// optional per-phase timers; Shape, the grain shape's narrow phase and floor contact
/// (engine/shape_policy.hpp).
template <ContactLaw Law, FluidModelPolicy Fluid, class Timers = NoPhaseTimers,
          ShapePolicy Shape = SpheroidShape>
class Engine {
  using Oriented = typename Shape::Oriented;

 public:
  Engine(Grains grains, const EngineSettings& s, const Law& law, Fluid fluid)
      : g_(std::move(grains)),
        s_(s),
        law_(law),
        fluid_(std::move(fluid)),
        drag_closure_{s.fluid_density, s.viscosity, s.drag_area} {
    if constexpr (std::same_as<typename Shape::Geometry, Spheroid>) {
      require_spheroids(g_, "an engine of spheroids (SpheroidShape)");
    } else {
      static_assert(kFusedStep,
                    "grains other than spheroids: the quiescent fluid only (the "
                    "Stokes model's solid volumes are the spheroids')");
    }
    const std::size_t n = g_.size();
    inv_mass_.resize(n);
    drag_.resize(n);
    gamma_.resize(n);
    weight_ref_.resize(n);
    shape_os_.resize(n);
    volume_.resize(n);
    for (std::size_t k = 0; k < n; ++k) {
      const auto& sh = Shape::geometry(g_, k);
      shape_os_[k] = Shape::body(sh);
      volume_[k] = sh.volume();
      inv_mass_[k] = g_.fixed[k] ? 0.0 : 1.0 / g_.mass[k];
      drag_[k] = DragShape::make(sh);
      const double rv = sh.equivalent_radius();
      gamma_[k] = dry() ? 0.0 : 8.0 * kPi * s_.viscosity * rv * rv * rv;
      const double wb = std::fabs(g_.mass[k] - s_.fluid_density * sh.volume()) * s_.gravity.norm();
      weight_ref_[k] = wb > 0.0 ? wb : g_.mass[k] * 9.81;
      if (g_.fixed[k]) {
        g_.v[k].setZero();
        g_.w[k].setZero();
        g_.angmom[k].setZero();
      }
    }
    pair_shapes_ = PairShapes(g_);
    symmetric_top_.resize(n);
    inv_iperp_.resize(n);
    spin_coef_.resize(n);
    for (std::size_t k = 0; k < n; ++k) {
      const Vec3& I = g_.inertia[k];
      symmetric_top_[k] = I[0] == I[1] ? 1 : 0;
      inv_iperp_[k] = 1.0 / I[0];
      spin_coef_[k] = 1.0 / I[2] - 1.0 / I[0];  // exactly 0 for a sphere
    }
    image_ = MinimumImage(s_.box);
    parallel_ = n >= kMinGrainsForThreads;
    os_.resize(n);
    f_ext_.assign(n, Vec3::Zero());
    t_ext_.assign(n, Vec3::Zero());
    beta_.assign(n, 0.0);
    u_fluid_.assign(n, Vec3::Zero());
    floor_spring_.assign(n, Vec3::Zero());
    floor_law_.resize(n);
    floor_reach_.resize(n);
    for (std::size_t k = 0; k < n; ++k)
      floor_reach_[k] = Shape::floor_reach(Shape::geometry(g_, k));
    for (std::size_t k = 0; k < n; ++k) floor_law_[k] = law_.pair_constants(g_.mass[k]);
    floor_active_.assign(n, 0);
    motion_.assign(n, 0.0);
    sleeping_ = s_.sleep.enabled;
    multirate_ = s_.multirate.enabled && s_.multirate.substeps > 1;
    if (multirate_ && !kFusedStep) {
      throw std::invalid_argument("long steps for free grains need the quiescent fluid");
    }
    free_.assign(n, 0);
    rv_.resize(n);
    for (std::size_t k = 0; k < n; ++k) rv_[k] = Shape::geometry(g_, k).equivalent_radius();
    asleep_.assign(n, 0);
    rest_steps_.assign(n, 0);
    refresh_still();
    update_angular_velocity();
  }

  // ---- state access ----
  [[nodiscard]] const Grains& grains() const { return g_; }
  [[nodiscard]] Grains& grains() { return g_; }
  [[nodiscard]] const EngineSettings& settings() const { return s_; }
  [[nodiscard]] double time() const { return time_; }
  [[nodiscard]] std::int64_t steps() const { return steps_; }
  [[nodiscard]] const PairList& pairs() const { return pairs_; }
  [[nodiscard]] PairList& pairs() { return pairs_; }
  [[nodiscard]] std::vector<Vec3>& floor_springs() { return floor_spring_; }
  [[nodiscard]] const std::vector<Vec3>& floor_springs() const { return floor_spring_; }
  [[nodiscard]] Fluid& fluid() { return fluid_; }
  [[nodiscard]] const Fluid& fluid() const { return fluid_; }
  [[nodiscard]] const Timers& phase_timers() const { return timers_; }
  /// 1 for a grain on the long step in progress (MultirateSettings), per grain.
  [[nodiscard]] const std::vector<std::uint8_t>& on_long_step() const { return free_; }
  /// 1 for a mobile grain asleep (SleepSettings), per grain.
  [[nodiscard]] const std::vector<std::uint8_t>& asleep() const { return asleep_; }
  void reset_phase_timers() { timers_ = Timers{}; }
  void set_clock(double t, std::int64_t steps) {
    time_ = t;
    steps_ = steps;
  }
  /// After the state was replaced (checkpoint load): recompute derived data and forces.
  void invalidate() {
    kick_vf_h_ = -1.0;
    update_angular_velocity();
    forces_valid_ = false;
  }

  /// Writes or reads (same member for both) the complete dynamic state: grains, contact
  /// history, pair list and the forces of the last evaluation, so that a resumed run continues
  /// bit for bit.
  template <class Ar>
  void archive(Ar& ar) {
    archive_grains(ar, g_);
    ar(time_);
    ar(steps_);
    ar(pairs_.i);
    ar(pairs_.j);
    ar(pairs_.lambda);
    ar(pairs_.spring);
    ar(pairs_.x_ref);
    ar(pairs_.u_ref);
    ar(pairs_.gap);
    ar(pairs_.builds);
    ar(floor_spring_);
    ar(f_ext_);
    ar(t_ext_);
    ar(u_fluid_);
    ar(beta_);
    ar(pair_active_);
    ar(pair_fn_);
    ar(pair_ft_);
    ar(pair_overlap_);
    ar(floor_active_);
    ar(floor_fn_);
    ar(floor_ft_);
    ar(asleep_);
    ar(rest_steps_);
    ar(still_);
    // The per-pair slots, so that pairs frozen by sleeping stay frozen across a resume.
    ar(pair_force_);
    ar(pair_torque_a_);
    ar(pair_torque_b_);
    std::uint8_t dirty = slots_dirty_ ? 1 : 0;
    ar(dirty);
    // the long step in progress (a run interrupted in one continues it)
    ar(free_);
    ar(macro_left_);
    ar(macro_done_);
    ar(macro_ub_);
    ar(macro_free_);
    std::uint8_t abort = macro_abort_ ? 1 : 0, sync_stale = sync_stale_ ? 1 : 0;
    ar(abort);
    ar(sync_stale);
    macro_abort_ = abort != 0;
    sync_stale_ = sync_stale != 0;
    if constexpr (requires { fluid_.archive(ar); }) fluid_.archive(ar);  // a model with state
    std::uint8_t valid = forces_valid_ ? 1 : 0;
    ar(valid);
    forces_valid_ = valid != 0;
    kick_vf_h_ = -1.0;
    check_archived_state();
    pairs_.build_incidence(g_.size());
    update_pair_constants();
    refresh_motion();
    // Slots saved before any force evaluation (or not matching the list) are rewritten.
    slots_dirty_ =
        dirty != 0 || pair_force_.size() != pairs_.size() || pair_active_.size() != pairs_.size();
    pair_force_.resize(pairs_.size());
    pair_torque_a_.resize(pairs_.size());
    pair_torque_b_.resize(pairs_.size());
    for (std::size_t k = 0; k < g_.size(); ++k) {
      set_shape(static_cast<std::int64_t>(k), Shape::tracked_axis(g_.q[k]));
    }
  }

  /// Advances one time step.
  void step() {
    if (!multirate_) {
      step_once();
      return;
    }
    if (!forces_valid_) {
      prepare_pairs();
      compute_forces();
    }
    if (macro_left_ == 0) begin_long_step();
    step_once();
    ++macro_done_;
    if (--macro_left_ == 0 || macro_abort_) synchronize();
  }

  /// Ends the long step in progress (MultirateSettings): every grain on it is advanced to the
  /// current time. Every state read from outside (diagnostics, outputs) must follow a call;
  /// a no-op when no long step is in progress.
  void synchronize() {
    if (macro_done_ > 0) {
      const auto n = static_cast<std::int64_t>(g_.size());
      const double h = static_cast<double>(macro_done_) * s_.dt;
      const bool have_ref = pairs_.x_ref.size() == g_.size() && pairs_.u_ref.size() == g_.size();
      int bad = 0, stale = have_ref ? 0 : 1;
#pragma omp parallel for schedule(static) reduction(| : bad, stale) if (parallel_)
      for (std::int64_t k = 0; k < n; ++k) {
        if (!free_[k]) continue;
        if (!advance_free_grain(k, h)) bad = 1;
        free_[k] = 0;
        // Its motion since the build, as the drift would find it: the next long step's choice
        // and the certificates need it, and it may have made the list stale.
        if (have_ref) {
          const GrainMotion gm = motion_of(k, Shape::tracked_axis(g_.q[k]), s_.skin);
          motion_[k] = gm.body;
          if (gm.stale) stale = 1;
        }
      }
      check_finite(bad);
      if (stale) sync_stale_ = true;
    }
    macro_left_ = 0;
    macro_done_ = 0;
    macro_abort_ = false;
  }

 private:
  void step_once() {
    const double dt = s_.dt;
    if (!forces_valid_) {
      prepare_pairs();
      compute_forces();
    }
    if constexpr (kFusedStep) {
      // The whole step in one parallel region while the list stays fresh (step_region).
      prepare_pairs(false);  // sizes only
      step_region<true, true, true>(0.5 * dt, dt);
      return;
    }
    double t0 = clock();
    // The first kick, the drift and the pair-list staleness test in one pass over the grains
    // (one parallel region instead of three; per grain the same operations in the same order).
    const bool stale = kick_drift(0.5 * dt, dt);
    t0 = lap(Phase::Integrate, t0);
    time_ += dt;
    ++steps_;
    prepare_pairs(stale);
    t0 = lap(Phase::Neighbour, t0);
    // The shapes were set by kick_drift; the second kick and store_net_forces run in the same
    // parallel region as the forces.
    forces_then_kick(0.5 * dt);
  }

  /// Picks the grains of the next long step (MultirateSettings): per grain, from the current
  /// state only (the same for any thread count). Needs valid forces (beta_, f_ext_, contacts).
  void begin_long_step() {
    const auto n = static_cast<std::int64_t>(g_.size());
    const double H = static_cast<double>(s_.multirate.substeps) * s_.dt;
    // A bound on the speed of every grain's surface points over the long step, |v| + b |w|:
    // twice the fastest now plus what gravity adds in H. A grain that exceeds it ends the long
    // step after the step in which it does (drift_one).
    double smax = 0.0;
    for (std::int64_t k = 0; k < n; ++k) {
      if (!g_.fixed[k]) smax = std::max(smax, surface_speed(k));
    }
    const double ub = 2.0 * (smax + s_.gravity.norm() * H);
    macro_ub_ = ub;
    const double reach = ub * H;
    // A list made stale by the grains of the last long step is rebuilt in the next drift; no
    // grain goes on a long step before that (the choice relies on a fresh list).
    const bool have_ref =
        pairs_.x_ref.size() == g_.size() && pairs_.u_ref.size() == g_.size() && !sync_stale_;
    sync_stale_ = false;
    std::int64_t count = 0;
#pragma omp parallel for schedule(static) reduction(+ : count) if (parallel_)
    for (std::int64_t k = 0; k < n; ++k) {
      free_[k] = have_ref && is_free(k, reach, H) ? 1 : 0;
      count += free_[k];
    }
    macro_free_ = count;
    macro_left_ = have_ref ? s_.multirate.substeps : 1;
    macro_done_ = 0;
    macro_abort_ = false;
  }
  /// Grain k cannot touch anything over the long step H in which no grain moves more than
  /// `reach`: no contact now; the floor and every listed neighbour's bounding sphere farther
  /// than that; and its motion since the list's build stays below skin / 2 (so no pair that the
  /// list left out can touch it, and it cannot make the list stale).
  [[nodiscard]] bool is_free(std::int64_t k, double reach, double H) const {
    (void)H;
    if (g_.fixed[k] || asleep_[k] || floor_active_[k]) return false;
    const double b = pair_shapes_.radius[k];
    if (g_.x[k].z() - b - s_.floor_z <= reach) return false;
    // GrainMotion::body grows at most at the surface speed, so by at most `reach`. A pair the
    // list left out was more than a skin apart at the build; the other grain has moved less
    // than skin / 2 and moves at most `reach` more in H (or ends the long step), so this grain
    // must stay below skin / 2 - reach.
    if (motion_[k] + 2.0 * reach >= 0.5 * s_.skin) return false;
    for (std::int32_t e = pairs_.offset[k]; e < pairs_.offset[k + 1]; ++e) {
      const std::int32_t p = pairs_.incident[e];
      if (pair_active_[p]) return false;
      const std::int32_t j = pairs_.i[p] == k ? pairs_.j[p] : pairs_.i[p];
      // The gap now is at least the bounding spheres' gap, and at least the pair's separation
      // certificate less both grains' motions since the build (PairList::gap).
      double gap = image_(g_.x[j] - g_.x[k]).norm() - b - pair_shapes_.radius[j];
      if (pairs_.gap[p] >= 0.0) gap = std::max(gap, pairs_.gap[p] - (motion_[k] + motion_[j]));
      if (gap <= 2.0 * reach) return false;
    }
    return true;
  }
  /// The fluid's forces on grain k (the gather's last part): buoyancy into F, the drag
  /// coefficient beta_ and the fluid velocity u_fluid_, the vorticity torque into T.
  SEDPACK_ALWAYS_INLINE void add_fluid_forces(std::int64_t k, Vec3& F, Vec3& T) {
    beta_[k] = 0.0;
    if (dry()) return;
    const FluidSample fs = fluid_.sample(static_cast<std::size_t>(k), g_.x[k]);
    F -= volume_[k] * fs.grad_p;  // pressure gradient: buoyancy in a fluid at rest
    const Vec3 rel = fs.u - g_.v[k];
    beta_[k] =
        Shape::drag_beta(drag_closure_, rel, Shape::geometry(g_, k), os_[k], drag_[k], fs.eps);
    u_fluid_[k] = fs.u;
    T += gamma_[k] * fs.half_curl;
    fluid_.deposit(static_cast<std::size_t>(k), beta_[k] * rel, beta_[k]);
  }
  /// |v| + b |w| of grain k: no point of its surface moves faster.
  [[nodiscard]] double surface_speed(std::int64_t k) const {
    return g_.v[k].norm() + pair_shapes_.radius[k] * g_.w[k].norm();
  }
  /// Free grain k over h: gravity and buoyancy (f_ext_) and linear drag with the frozen beta_,
  /// exactly; its rotation decays under the rotational drag (the free rotor turned by the mean
  /// angular momentum of the interval). False when the state became non-finite.
  bool advance_free_grain(std::int64_t k, double h) {
    const double im = inv_mass_[k];
    const double beta = beta_[k];
    Vec3& v = g_.v[k];
    Vec3& x = g_.x[k];
    if (beta > 0.0) {
      const double rate = beta * im;
      const double decay = std::exp(-rate * h);
      const Vec3 v_inf = u_fluid_[k] + f_ext_[k] / beta;
      x = s_.box.wrap(x + h * v_inf + ((-std::expm1(-rate * h)) / rate) * (v - v_inf));
      v = v_inf + decay * (v - v_inf);
    } else {
      const Vec3 acc = im * f_ext_[k];
      x = s_.box.wrap(x + h * v + (0.5 * h * h) * acc);
      v += h * acc;
    }
    Vec3& L = g_.angmom[k];
    const Vec3& I = g_.inertia[k];
    Vec3 mean = L, end = L;
    for (int c = 0; c < 3; ++c) {
      const double r = gamma_[k] / I[c] * h;
      if (r > 0.0) {
        mean[c] = L[c] * relax_factor(r);
        end[c] = L[c] * std::exp(-r);
      }
    }
    Quat& q = g_.q[k];
    if (symmetric_top_[k]) {
      rotate_symmetric_top(q, mean, inv_iperp_[k], spin_coef_[k], h);
    } else {
      rotate_no_squish(q, mean, I, h);
    }
    q.normalize();
    if (symmetric_top_[k]) {  // the body-frame counter-rotation of the spin, as for `mean`
      double c2, s2;
      half_angle(0.5 * h * mean.z() * spin_coef_[k], c2, s2);
      const double ct = c2 * c2 - s2 * s2, st = 2.0 * s2 * c2;
      const double l0 = end.x(), l1 = end.y();
      end.x() = ct * l0 + st * l1;
      end.y() = -st * l0 + ct * l1;
    }
    L = end;
    g_.w[k] = rotate(q, L.cwiseQuotient(I));
    set_shape(k, Shape::tracked_axis(q));
    // Its forces at the new state, as the gather would find them (it touches nothing): the
    // next step's first kick and the next long step start from them.
    Vec3 F = g_.mass[k] * s_.gravity;
    Vec3 T = Vec3::Zero();
    add_fluid_forces(k, F, T);
    f_ext_[k] = F;
    t_ext_[k] = T;
    const double im2 = inv_mass_[k];
    kick_vf_[k] = 0.5 * s_.dt * im2 * relax_factor(beta_[k] * 0.5 * s_.dt * im2);
    store_net_force(k);
    return x.allFinite() && v.allFinite() && L.allFinite() && std::abs(x.z()) < s_.z_limit;
  }

 public:
  /// Evaluates forces for the current state without moving (for a fresh or loaded state).
  void refresh_forces() {
    prepare_pairs();
    compute_forces();
    store_net_forces();
  }

  /// Diagnostics and the static criterion of the current state.
  [[nodiscard]] StepDiagnostics diagnostics(const SettleCriterion& c) const {
    StepDiagnostics d;
    const std::size_t n = g_.size();
    std::vector<std::uint8_t> touched(floor_active_.begin(), floor_active_.end());
    std::size_t mobile = 0;
    for (std::size_t p = 0; p < pair_active_.size(); ++p) {
      d.contacts += pair_active_[p];
      if (pair_active_[p]) touched[pairs_.i[p]] = touched[pairs_.j[p]] = 1;
    }
    for (std::size_t k = 0; k < n; ++k) {
      d.contacts += floor_active_[k];
      if (g_.fixed[k]) continue;
      d.asleep += asleep_[k];
      d.in_contact += touched[k];
      const double ke = 0.5 * g_.mass[k] * g_.v[k].squaredNorm() +
                        0.5 * g_.angmom[k].dot(g_.angmom[k].cwiseQuotient(g_.inertia[k]));
      d.kinetic_energy += ke;
      d.max_speed = std::max(d.max_speed, g_.v[k].norm());
      if (is_settled(k, c)) ++d.settled;
      d.mean_z += g_.x[k].z();
      ++mobile;
    }
    if (mobile > 0) d.mean_z /= static_cast<double>(mobile);
    d.max_overlap_ratio = max_overlap_ratio_;
    d.long_steps = macro_free_;
    return d;
  }

  [[nodiscard]] bool is_settled(std::size_t k, const SettleCriterion& c) const {
    const double rv = rv_[k];
    const double wref = weight_ref_[k];
    return g_.force[k].norm() < c.force_ratio * wref &&
           g_.torque[k].norm() < c.torque_ratio * wref * rv && g_.v[k].norm() < c.speed &&
           g_.w[k].norm() * rv < c.speed;
  }

  /// The current contact network (grain-grain and grain-floor), for contacts.csv.
  [[nodiscard]] ContactList contact_network() const {
    ContactList out;
    for (std::size_t p = 0; p < pairs_.size(); ++p) {
      if (!pair_active_[p]) continue;
      const auto a = pairs_.i[p], b = pairs_.j[p];
      Oriented B = os_[b];
      B.c = os_[a].c + s_.box.minimum_image(os_[b].c - os_[a].c);
      const PWContact pw = Shape::contact(os_[a], B, pairs_.lambda[p], PWSettings{});
      out.push_back({a, b, s_.box.wrap(pw.point), pw.normal, pw.overlap, pair_fn_[p], pair_ft_[p]});
    }
    for (std::size_t k = 0; k < g_.size(); ++k) {
      if (!floor_active_[k]) continue;
      const FloorContact fc = Shape::floor(os_[k], s_.floor_z);
      out.push_back({static_cast<std::int64_t>(k), -1, fc.point, -Vec3::UnitZ(), fc.overlap,
                     floor_fn_[k], floor_ft_[k]});
    }
    return out;
  }

 private:
  [[nodiscard]] bool dry() const {
    return s_.fluid_density <= 0.0;
  }

  /// Phase-timer clock: omp_get_wtime() with timers, nothing without.
  [[nodiscard]] static double clock() {
    if constexpr (Timers::enabled) {
      return omp_get_wtime();
    } else {
      return 0.0;
    }
  }
  /// Adds the time since t0 to phase p and returns the new start time.
  double lap(Phase p, double t0) {
    if constexpr (Timers::enabled) {
      const double t = omp_get_wtime();
      timers_.seconds[static_cast<int>(p)] += t - t0;
      return t;
    } else {
      (void)p;
      return t0;
    }
  }
  /// The same from inside a parallel region, after a loop's implicit barrier: thread 0 only.
  void lap_in_region(Phase p, double& t0) {
    if constexpr (Timers::enabled) {
      if (omp_get_thread_num() == 0) t0 = lap(p, t0);
    } else {
      (void)p;
      (void)t0;
    }
  }

  void update_angular_velocity() {
    const auto n = static_cast<std::int64_t>(g_.size());
#pragma omp parallel for schedule(static) if (parallel_)
    for (std::int64_t k = 0; k < n; ++k) {
      g_.w[k] = rotate(g_.q[k], g_.angmom[k].cwiseQuotient(g_.inertia[k]));
    }
  }

  void prepare_pairs() {
    prepare_pairs(pairs_.stale(g_, s_.box, pair_shapes_, s_.skin));
  }
  /// `stale`: pairs_.stale() of the current positions (computed in the drift loop by step()).
  void prepare_pairs(bool stale) {
    if (stale) {
      pairs_.rebuild(g_, s_.box, pair_shapes_, s_.skin);
      slots_dirty_ = true;
      motion_.assign(g_.size(), 0.0);  // x = x_ref and u = u_ref now
      update_pair_constants();
    }
    const std::size_t np = pairs_.size();
    pair_force_.resize(np);
    pair_torque_a_.resize(np);
    pair_torque_b_.resize(np);
    pair_active_.resize(np);
    pair_fn_.resize(np);
    pair_ft_.resize(np);
    pair_overlap_.resize(np);
    floor_fn_.resize(g_.size());
    floor_ft_.resize(g_.size());
  }

  /// The law's constants of every listed pair (after a build or a load), from the pair's
  /// effective mass 1 / (1/m_a + 1/m_b).
  void update_pair_constants() {
    pair_law_.resize(pairs_.size());
    for (std::size_t p = 0; p < pairs_.size(); ++p) {
      const auto a = pairs_.i[p], b = pairs_.j[p];
      pair_law_[p] = law_.pair_constants(1.0 / (inv_mass_[a] + inv_mass_[b]));
    }
  }

  /// os_[k] for the current state of grain k, its tracked axis u (Shape::tracked_axis) given.
  /// Shape scalars cached at construction (the same expressions, so the same bits).
  void set_shape(std::int64_t k, const Vec3& u) {
    Shape::place(os_[k], shape_os_[k], g_.x[k], g_.q[k], u);
  }

  /// Forces of the current state, nothing moved (a fresh or loaded state, after a rebuild).
  void compute_forces() {
    step_region<false, false, false>();
  }
  /// The forces of the drifted state (os_ set by the drift), then the second kick over h.
  void forces_then_kick(double h) {
    step_region<true, true, false>(h);
  }

  /// The constants of one pass of the pair loop.
  struct PairPass {
    MinimumImage image;  ///< a local copy: the pair loop's stores cannot alias it
    double dt;
    bool slots_dirty;  ///< every pair's slots are rewritten (after a build or a load)
    /// A pair of two still grains (asleep or fixed) keeps its last evaluation.
    bool may_freeze;
    bool long_step;  ///< grains on a long step (free_) cannot touch anything
    bool prefetch;
  };

  /// One parallel region of a step, in its phases:
  ///   kDrift (kFusedStep only): the first kick over kick_h and the drift over drift_h
  ///     (drift_one); when that makes the list stale (or the state non-finite) the region ends
  ///     there, and the list is rebuilt and the forces computed after, in a region of their own;
  ///   !kShapesSet: the oriented shapes os_ (the drift sets them otherwise);
  ///   the pair forces, in blocks of pairs (pair_block: broad phase, narrow phase, contact law);
  ///   the body forces per grain (gather_grain: the incident pair forces in fixed order, the
  ///     floor, gravity, buoyancy and drag);
  ///   kKick: the second kick over kick_h and the net forces (kick_store_grain), unless the
  ///     overlap ran away.
  /// Then the runaway check.
  template <bool kShapesSet, bool kKick, bool kDrift>
  SEDPACK_FLATTEN void step_region(double kick_h = 0.0, double drift_h = 0.0) {
    static_assert(!kDrift || (kFusedStep && kShapesSet && kKick));
    if constexpr (kKick) ensure_kick_factors(kick_h);
    const auto n = static_cast<std::int64_t>(g_.size());
    double t0 = clock();
    int bad = 0, moved = 0;
    const bool have_ref = pairs_.x_ref.size() == g_.size() && pairs_.u_ref.size() == g_.size();
    const bool cached_vf = kick_vf_h_ == kick_h;
    if constexpr (kDrift) moved = have_ref ? 0 : 1;
    kick_vf_h_ = -1.0;             // beta_ changes
    fluid_.begin_step(g_, s_.dt);  // (a no-op when kDrift)
    const auto np = static_cast<std::int64_t>(pairs_.size());
    double overlap_max = 0.0;  // the largest pair_overlap_ (a max is exact: any order, same bits)
    const PairPass pass{image_,          s_.dt,
                        slots_dirty_,    sleeping_ && !slots_dirty_,
                        macro_left_ > 0, n >= kPrefetchMinGrains};
#pragma omp parallel if (parallel_)
    {
      if constexpr (kDrift) {
#pragma omp for schedule(static) reduction(| : bad, moved)
        for (std::int64_t k = 0; k < n; ++k) {
          drift_one(k, kick_h, drift_h, cached_vf, have_ref, bad, moved);
        }
        lap_in_region(Phase::Integrate, t0);
      }
      // bad and moved are complete for every thread since the drift loop's barrier.
      if (!kDrift || (bad | (moved & 1)) == 0) {
        if constexpr (!kShapesSet) {
#pragma omp for schedule(static)
          for (std::int64_t k = 0; k < n; ++k) set_shape(k, Shape::tracked_axis(g_.q[k]));
          lap_in_region(Phase::Shapes, t0);
        }
        const std::int64_t nblocks = (np + kPairBlock - 1) / kPairBlock;
#pragma omp for schedule(static) reduction(max : overlap_max)
        for (std::int64_t blk = 0; blk < nblocks; ++blk) pair_block(blk, np, pass, overlap_max);
        lap_in_region(Phase::PairLoop, t0);
        // No barrier after the gather: the kick below reads only what the gather wrote for the
        // same grain, and two static-schedule loops over the same n in one region give each
        // thread the same grains (OpenMP guarantees it), so every grain is kicked by the thread
        // that gathered it. (Without the kick, the region's end is the barrier.)
#pragma omp for schedule(static) nowait
        for (std::int64_t k = 0; k < n; ++k) gather_grain(k, n, pass);
        lap_in_region(Phase::Gather, t0);
        if constexpr (kKick) {
          // overlap_max, the pair loop's reduction, is complete for every thread since that
          // loop's barrier. A runaway overlap stops the run with the state before the kick.
          if (overlap_max <= s_.max_overlap_ratio) {
#pragma omp for schedule(static)
            for (std::int64_t k = 0; k < n; ++k) kick_store_grain(k, kick_h);
          }
          lap_in_region(Phase::Integrate, t0);
        }
      }
    }
    if constexpr (kDrift) {
      check_finite(bad);
      time_ += s_.dt;
      ++steps_;
      if ((moved & 2) != 0) macro_abort_ = true;
      if ((moved & 1) != 0 || bad) {  // the forces, after the rebuild, in a region of their own
        double t1 = clock();
        prepare_pairs(true);
        lap(Phase::Neighbour, t1);
        forces_then_kick(kick_h);
        return;
      }
    }
    // Maximum overlap: the pair loop's max reduction over the pairs in contact (the others hold
    // 0, the reduction's start), the same value as a pass over all pairs.
    const double mo = overlap_max;
    max_overlap_ratio_ = mo;
    slots_dirty_ = false;
    if (!(mo <= s_.max_overlap_ratio)) {
      report_runaway();
    }
    forces_valid_ = true;
    if constexpr (kKick) kick_vf_h_ = kick_h;  // stored by the kick (kick_grain)
  }

  /// A pair of the narrow phase's output: in contact, with its geometry.
  struct Touch {
    std::int32_t p;
    Vec3 normal, point, cb;
    double overlap;
  };

  /// The pair forces of block `blk` (pairs blk * kPairBlock ...), one phase at a time: the broad
  /// phase lists the pairs that may touch, the narrow phase (PW) those that do, the contact law
  /// runs over these, and the slots of contacts that ended are cleared. Each pair gets exactly
  /// the operations of a pair-by-pair loop (results are per pair, so the same bits); the
  /// pass/fail branches that a pair-by-pair loop mispredicts for about a third of the pairs
  /// become loop counts. (The mid phase, bounding capsules, is in the pair-list rebuild:
  /// neighbor/pair_list.hpp.)
  SEDPACK_ALWAYS_INLINE void pair_block(std::int64_t blk, std::int64_t np, const PairPass& pass,
                                        double& overlap_max) {
    const std::int64_t p0 = blk * kPairBlock;
    const int len = static_cast<int>(std::min<std::int64_t>(kPairBlock, np - p0));
    std::int32_t cand[kPairBlock];
    Vec3 cand_d[kPairBlock];
    std::uint8_t was_on[kPairBlock];
    const int nc = broad_phase(p0, len, pass, cand, cand_d, was_on, overlap_max);
    Touch touch[kPairBlock];
    const int nt = narrow_phase(cand, cand_d, nc, touch);
    apply_contact_law(touch, nt, pass.dt, overlap_max);
    clear_ended_contacts(p0, len, was_on);
  }

  /// Broad phase of a block: bounding spheres and separation certificates. Returns the number of
  /// candidates, listed in cand (pair) and cand_d (minimum-image centre offset); was_on records
  /// which pairs held a contact before.
  SEDPACK_ALWAYS_INLINE int broad_phase(std::int64_t p0, int len, const PairPass& pass,
                                        std::int32_t* cand, Vec3* cand_d, std::uint8_t* was_on,
                                        double& overlap_max) {
    const std::int64_t np = static_cast<std::int64_t>(pairs_.size());
    int nc = 0;
    for (int m = 0; m < len; ++m) {
      const std::int64_t p = p0 + m;
      was_on[m] = pass.slots_dirty ? 1 : pair_active_[p];
      if (pass.prefetch && p + kPairAhead < np) prefetch_pair(p + kPairAhead);
      const std::int32_t a = pairs_.i[p], b = pairs_.j[p];
      if (pass.may_freeze && (still_[a] & still_[b]) != 0) {
        // Frozen: pair_active_ and the slots stand; its overlap still counts in the max.
        overlap_max = std::max(overlap_max, pair_overlap_[p]);
        continue;
      }
      pair_active_[p] = 0;
      if (pass.long_step && (free_[a] | free_[b]) != 0) continue;  // cannot touch (is_free)
      const Vec3 d = pass.image(g_.x[b] - g_.x[a]);
      const double rr = pair_shapes_.radius[a] + pair_shapes_.radius[b];
      // Only the bounding spheres: the list holds just the pairs whose capsules were within the
      // skin at the rebuild (the capsule test is done there), and of these ~80 % still overlap,
      // so testing the capsules again here cost more (three dependent divisions and
      // unpredictable clamps per pair) than the PW solves it saved, which prove the other ~20 %
      // apart at their first iterate (docs/PERFORMANCE.md, "A shorter list, the exact drift,
      // separation certificates").
      // A pair with a separation certificate (PairList::gap) cannot touch while the two grains'
      // motions since the build add up to less than the certified gap: no PW solve.
      const bool pass_test = d.squaredNorm() < rr * rr && motion_[a] + motion_[b] >= pairs_.gap[p];
      cand[nc] = static_cast<std::int32_t>(p);
      cand_d[nc] = d;
      nc += pass_test ? 1 : 0;
    }
    return nc;
  }

  /// Narrow phase: PW over the candidates, warm-started from the pair history; the pairs in
  /// contact go to `touch`. Returns their number. Pairs proven apart stop early (kPairLoopPW):
  /// the 40 % of PW solves in a settled bed that end not touching cost one iteration instead of
  /// two or three. Two candidates at a time go to Shape::contact_two (for spheroids the two-lane
  /// solver, perram_wertheim_x2.hpp: the scalar solver's result bit for bit, for the
  /// one-iteration warm starts that are almost all of a settled bed's solves; a lane it does not
  /// finish takes the scalar solver), an odd last candidate to Shape::contact.
  SEDPACK_ALWAYS_INLINE int narrow_phase(const std::int32_t* cand, const Vec3* cand_d, int nc,
                                         Touch* touch) {
    int nt = 0;
    const auto record = [&](std::int32_t p, std::int32_t a, std::int32_t b, const PWContact& pw,
                            const Vec3& cb) {
      pairs_.lambda[p] = pw.lambda;
      pairs_.gap[p] = certified_gap(pw, a, b);
      touch[nt] = {p, pw.normal, pw.point, cb, pw.overlap};
      nt += pw.touching ? 1 : 0;
    };
    int mc = 0;
    for (; mc + 1 < nc; mc += 2) {
      const std::int32_t pair0 = cand[mc], pair1 = cand[mc + 1];
      const std::int32_t a0 = pairs_.i[pair0], b0 = pairs_.j[pair0];
      const std::int32_t a1 = pairs_.i[pair1], b1 = pairs_.j[pair1];
      Oriented B0 = os_[b0], B1 = os_[b1];
      B0.c = g_.x[a0] + cand_d[mc];
      B1.c = g_.x[a1] + cand_d[mc + 1];
      const ContactPair two = Shape::contact_two(os_[a0], B0, pairs_.lambda[pair0], os_[a1], B1,
                                                 pairs_.lambda[pair1], kPairLoopPW);
      record(pair0, a0, b0, two.c[0], B0.c);
      record(pair1, a1, b1, two.c[1], B1.c);
    }
    if (mc < nc) {
      const std::int32_t p = cand[mc];
      const std::int32_t a = pairs_.i[p], b = pairs_.j[p];
      Oriented B = os_[b];
      B.c = g_.x[a] + cand_d[mc];
      record(p, a, b, Shape::contact(os_[a], B, pairs_.lambda[p], kPairLoopPW), B.c);
    }
    return nt;
  }

  /// The contact law over the pairs in contact: force and torques into the pair's slots, the
  /// overlap ratio into the runaway maximum.
  SEDPACK_ALWAYS_INLINE void apply_contact_law(const Touch* touch, int nt, double dt,
                                               double& overlap_max) {
    for (int m = 0; m < nt; ++m) {
      const Touch& tc = touch[m];
      const std::int32_t p = tc.p;
      const std::int32_t a = pairs_.i[p], b = pairs_.j[p];
      const Vec3 ra = tc.point - g_.x[a];
      const Vec3 rb = tc.point - tc.cb;
      const Vec3 vrel = (g_.v[b] + g_.w[b].cross(rb)) - (g_.v[a] + g_.w[a].cross(ra));
      const ContactForce cf =
          law_.evaluate(tc.normal, tc.overlap, vrel, pair_law_[p], dt, pairs_.spring[p]);
      pair_active_[p] = 1;
      pair_force_[p] = cf.on_b;
      pair_torque_a_[p] = ra.cross(-cf.on_b);
      pair_torque_b_[p] = rb.cross(cf.on_b);
      pair_fn_[p] = cf.fn;
      pair_ft_[p] = cf.ft;
      pair_overlap_[p] =
          tc.overlap / std::min(pair_shapes_.inner_radius[a], pair_shapes_.inner_radius[b]);
      overlap_max = std::max(overlap_max, pair_overlap_[p]);  // a NaN is skipped
    }
  }

  /// A pair not in contact holds +0 spring, force and torques. Only a pair that was in contact at
  /// the last evaluation can hold anything else (the others were zeroed when their contact ended;
  /// after a rebuild or a load, slots_dirty_ makes every pair count as such). Contacts that end
  /// are rare, so the branch is predictable and the loop writes almost nothing.
  SEDPACK_ALWAYS_INLINE void clear_ended_contacts(std::int64_t p0, int len,
                                                  const std::uint8_t* was_on) {
    for (int m = 0; m < len; ++m) {
      const std::int64_t p = p0 + m;
      if (was_on[m] && !pair_active_[p]) {
        pair_overlap_[p] = 0.0;
        pairs_.spring[p].setZero();
        pair_force_[p].setZero();
        pair_torque_a_[p].setZero();
        pair_torque_b_[p].setZero();
      }
    }
  }

  /// Body forces of grain k: gravity, the incident pair forces in fixed pair order, the floor
  /// contact, and the fluid's buoyancy and drag, into f_ext_ and t_ext_.
  SEDPACK_ALWAYS_INLINE void gather_grain(std::int64_t k, std::int64_t n, const PairPass& pass) {
    floor_active_[k] = 0;
    floor_fn_[k] = 0.0;
    floor_ft_[k] = 0.0;
    if (free_[k]) return;  // on a long step: the forces of its first step stand
    if (g_.fixed[k]) {
      f_ext_[k].setZero();
      t_ext_[k].setZero();
      beta_[k] = 0.0;
      return;
    }
    Vec3 F = g_.mass[k] * s_.gravity;
    Vec3 T = Vec3::Zero();
    // Every incident pair is added, without a branch: a pair not in contact holds +0 (set by the
    // pair loop), and adding a zero leaves F and T unchanged bit for bit, because neither can be
    // -0 (both start at +0 or a non-zero value, and a sum of non-zero terms that cancels is +0).
    // F - f is F + (-f) exactly, so the sign flip is the subtraction.
    if (pass.prefetch && k + kGatherAhead < n) prefetch_gather(k + kGatherAhead);
    for (std::int32_t e = pairs_.offset[k]; e < pairs_.offset[k + 1]; ++e) {
      const std::int32_t p = pairs_.incident[e];
      const bool first = pairs_.i[p] == k;
      F += negate_if(pair_force_[p], first);
      T += first ? pair_torque_a_[p] : pair_torque_b_[p];
    }
    add_floor_force(k, pass.dt, F, T);
    add_fluid_forces(k, F, T);
    f_ext_[k] = F;
    t_ext_[k] = T;
  }

  /// The floor contact of grain k into F and T. A grain whose centre is 2 max(a, b) or more above
  /// the floor cannot touch it: no need to solve for its lowest point.
  SEDPACK_ALWAYS_INLINE void add_floor_force(std::int64_t k, double dt, Vec3& F, Vec3& T) {
    FloorContact fc;  // not touching
    if (g_.x[k].z() - s_.floor_z < floor_reach_[k]) fc = Shape::floor(os_[k], s_.floor_z);
    if (fc.touching) {
      const Vec3 r = fc.point - g_.x[k];
      const Vec3 vrel = -(g_.v[k] + g_.w[k].cross(r));  // floor relative to grain
      const ContactForce cf =
          law_.evaluate(-Vec3::UnitZ(), fc.overlap, vrel, floor_law_[k], dt, floor_spring_[k]);
      F -= cf.on_b;
      T += r.cross(-cf.on_b);
      floor_active_[k] = 1;
      floor_fn_[k] = cf.fn;
      floor_ft_[k] = cf.ft;
    } else {
      floor_spring_[k].setZero();
    }
  }

  /// The rotational drag factors of a kick over h: rate_c = gamma / I_c and h (1 - e^-x) / x with
  /// x = rate_c h. They depend only on the grain and h, so they are computed once per h (every
  /// kick is dt/2) instead of three expm1 per grain per kick; same expressions, same bits.
  void ensure_kick_factors(double h) {
    if (kick_h_ == h && kick_rate_.size() == g_.size()) return;
    const std::size_t n = g_.size();
    kick_rate_.resize(n);
    kick_hf_.resize(n);
    kick_vf_.resize(n);
    for (std::size_t k = 0; k < n; ++k) {
      for (int c = 0; c < 3; ++c) {
        const double rate = gamma_[k] / g_.inertia[k][c];
        kick_rate_[k][c] = rate;
        kick_hf_[k][c] = h * relax_factor(rate * h);
      }
    }
    kick_h_ = h;
  }

  /// Exact kick over h of mobile grain k for m dv/dt = F + beta (u - v), beta frozen (and
  /// likewise for rotation). Needs ensure_kick_factors(h). kStoreW = false skips the angular
  /// velocity, for the first kick, whose drift overwrites it without reading it.
  /// cached_vf: kick_vf_[k] holds h (1/m) (1 - e^-x)/x for this h and the current beta_ (the
  /// second kick of a step stores it; the next step's first kick, same h and same beta, reads
  /// it: one expm1 per grain and step instead of two, the same bits).
  template <bool kStoreW = true>
  void kick_grain(std::int64_t k, double h, bool cached_vf) {
    const double im = inv_mass_[k];
    const double b = beta_[k];
    const Vec3 F = f_ext_[k] + b * (u_fluid_[k] - g_.v[k]);
    double vf;
    if (cached_vf) {
      vf = kick_vf_[k];
    } else {
      vf = h * im * relax_factor(b * h * im);
      kick_vf_[k] = vf;
    }
    g_.v[k] += vf * F;
    // Rotation, body frame: dL_c/dt = tau_c - gamma L_c / I_c.
    const Vec3 tb = rotate_inverse(g_.q[k], t_ext_[k]);
    Vec3& L = g_.angmom[k];
    if (gamma_[k] > 0.0) {
      const Vec3& rate = kick_rate_[k];
      const Vec3& hf = kick_hf_[k];
      for (int c = 0; c < 3; ++c) {
        L[c] += hf[c] * (tb[c] - rate[c] * L[c]);
      }
    } else {
      L += h * tb;
    }
    if constexpr (kStoreW) g_.w[k] = rotate(g_.q[k], L.cwiseQuotient(g_.inertia[k]));
  }

  /// kick(h) and store_net_force of grain k (the loop after the gather in step_region).
  /// With sleeping on, also the grain's sleep and wake decisions (SleepSettings): per grain,
  /// from its own state only, so the same for any thread count.
  SEDPACK_ALWAYS_INLINE void kick_store_grain(std::int64_t k, double h) {
    if (free_[k]) return;  // on a long step (synchronize moves it)
    if (g_.fixed[k]) {
      g_.force[k].setZero();
      g_.torque[k].setZero();
      return;
    }
    if (sleeping_ && asleep_[k]) {
      store_net_force(k);  // at rest: the drag of v = 0
      // Its contacts were evaluated with v = 0 in this step's pair loop: from the next step on,
      // those with other still grains keep these forces (no dashpot term of the last motion).
      still_[k] = 1;
      if (!below(k, s_.sleep.wake_ratio)) {
        asleep_[k] = 0;
        still_[k] = 0;
        rest_steps_[k] = 0;
        // The next step's first kick reads the cached factor of the current beta (kick_grain).
        const double im = inv_mass_[k];
        kick_vf_[k] = h * im * relax_factor(beta_[k] * h * im);
      }
      return;
    }
    kick_grain(k, h, false);
    store_net_force(k);
    if (sleeping_) update_rest(k);
  }
  /// |net F| and |net T| of grain k below `ratio` of its weight (times r_v for the torque).
  [[nodiscard]] bool below(std::int64_t k, double ratio) const {
    const double w = weight_ref_[k];
    const double rv = rv_[k];
    return g_.force[k].norm() < ratio * w && g_.torque[k].norm() < ratio * w * rv;
  }
  /// Counts grain k's steps at rest; after s_.sleep.steps of them it falls asleep.
  void update_rest(std::int64_t k) {
    const double rv = rv_[k];
    const double vmax = s_.sleep.speed;
    const bool rest = g_.v[k].squaredNorm() < vmax * vmax &&
                      g_.w[k].squaredNorm() * rv * rv < vmax * vmax &&
                      below(k, s_.sleep.force_ratio);
    if (!rest) {
      rest_steps_[k] = 0;
      return;
    }
    if (++rest_steps_[k] < s_.sleep.steps) return;
    asleep_[k] = 1;  // still_ only after one evaluation at rest (the asleep branch above)
    g_.v[k].setZero();
    g_.w[k].setZero();
    g_.angmom[k].setZero();
    store_net_force(k);
  }
  /// still_ from fixed and asleep_.
  void refresh_still() {
    still_.resize(g_.size());
    for (std::size_t k = 0; k < g_.size(); ++k) still_[k] = (g_.fixed[k] || asleep_[k]) ? 1 : 0;
  }

  /// Rotation of the free rotor about body axis c by angle omega_c * h, with the body-frame
  /// angular momentum counter-rotated (the NO_SQUISH splitting, Miller et al. 2002).
  static void rotate_body_axis(Quat& q, Vec3& L, const Vec3& I, int c, double h) {
    const double theta = h * L[c] / I[c];
    // sin and cos of the half angle x. For |x| < 2^-27 the correctly rounded values are x and 1
    // (the Taylor remainders x^3/6 and x^2/2 are below half an ulp), which is what glibc returns
    // too, so skipping the call there changes no bit. It is the common case: a resting grain
    // turns by far less than 1e-8 rad per step, and a falling one in a quiescent fluid not at all.
    const double x = 0.5 * theta;
    double ch, sh;
    half_angle(x, ch, sh);
    Quat r(ch, 0.0, 0.0, 0.0);
    r.coeffs()[c] = sh;  // coeffs() = (x, y, z, w)
    q = q * r;
    const double ct = ch * ch - sh * sh, st = 2.0 * sh * ch;  // double-angle: one sincos
    const int c1 = (c + 1) % 3, c2 = (c + 2) % 3;
    const double l1 = L[c1], l2 = L[c2];
    L[c1] = ct * l1 + st * l2;
    L[c2] = -st * l1 + ct * l2;
  }

  /// cos and sin of a half angle x; for |x| < 2^-27 the correctly rounded values 1 and x without
  /// the libm call (see rotate_body_axis).
  static void half_angle(double x, double& ch, double& sh) {
    ch = 1.0;
    sh = x;
    if (!(std::fabs(x) < 0x1p-27)) {
      ch = std::cos(x);
      sh = std::sin(x);
    }
  }

 public:
  /// The exact free motion over h of a symmetric top (I_1 = I_2 = I_perp, symmetry axis 3, as
  /// every spheroid): with L the body-frame angular momentum and Omega = L_3 (1/I_3 - 1/I_perp),
  ///   q(h) = q ⊗ exp(h L / (2 I_perp)) ⊗ exp(h Omega e_3 / 2),   L(h) = R_3(-h Omega) L,
  /// i.e. a turn by h |L| / I_perp about L (which that leaves unchanged) and a spin by h Omega
  /// about the symmetry axis (which counter-rotates L about e_3). Two rotations instead of
  /// NO_SQUISH's five, and no splitting error: the drift is the exact flow of the free rotor, so
  /// kick-drift-kick stays a symplectic second-order scheme (the kicks are the only splitting).
  static void rotate_symmetric_top(Quat& q, Vec3& L, double inv_iperp, double spin_coef, double h) {
    const double l2 = L.squaredNorm();
    if (l2 > 0.0) {
      const double lm = std::sqrt(l2);
      double c1, s1;
      half_angle(0.5 * h * lm * inv_iperp, c1, s1);
      const double f = s1 / lm;
      q = q * Quat(c1, f * L.x(), f * L.y(), f * L.z());
    }
    const double x = 0.5 * h * L.z() * spin_coef;
    if (x != 0.0) {
      double c2, s2;
      half_angle(x, c2, s2);
      q = q * Quat(c2, 0.0, 0.0, s2);
      const double ct = c2 * c2 - s2 * s2, st = 2.0 * s2 * c2;
      const double l0 = L.x(), l1 = L.y();
      L.x() = ct * l0 + st * l1;
      L.y() = -st * l0 + ct * l1;
    }
  }
  /// The NO_SQUISH free-rotor drift over h (Miller et al. 2002): five rotations about body axes,
  /// R_3(h/2) R_2(h/2) R_1(h) R_2(h/2) R_3(h/2). For grains whose I_1 != I_2 (only tests make
  /// such), and the reference the symmetric-top rotation is tested against.
  static void rotate_no_squish(Quat& q, Vec3& L, const Vec3& I, double h) {
    rotate_body_axis(q, L, I, 2, 0.5 * h);
    rotate_body_axis(q, L, I, 1, 0.5 * h);
    rotate_body_axis(q, L, I, 0, h);
    rotate_body_axis(q, L, I, 1, 0.5 * h);
    rotate_body_axis(q, L, I, 2, 0.5 * h);
  }

 private:
  /// Drift of mobile grain k over h; false when its state became non-finite.
  bool drift_grain(std::int64_t k, double h) {
    g_.x[k] = s_.box.wrap(g_.x[k] + h * g_.v[k]);
    Quat& q = g_.q[k];
    Vec3& L = g_.angmom[k];
    const Vec3& I = g_.inertia[k];
    if (symmetric_top_[k]) {
      rotate_symmetric_top(q, L, inv_iperp_[k], spin_coef_[k], h);
    } else {
      rotate_no_squish(q, L, I, h);
    }
    q.normalize();
    g_.w[k] = rotate(q, L.cwiseQuotient(I));
    return g_.x[k].allFinite() && g_.v[k].allFinite() && L.allFinite() &&
           std::abs(g_.x[k].z()) < s_.z_limit;
  }

  /// kick(hk), then drift(hd), per grain in one pass; also returns pairs_.stale() of the new
  /// positions (the same test, evaluated in the same pass).
  SEDPACK_FLATTEN bool kick_drift(double hk, double hd) {
    ensure_kick_factors(hk);
    const auto n = static_cast<std::int64_t>(g_.size());
    const bool have_ref = pairs_.x_ref.size() == g_.size() && pairs_.u_ref.size() == g_.size();
    int bad = 0, moved = have_ref ? 0 : 1;
    const bool cached_vf = kick_vf_h_ == hk;
#pragma omp parallel for schedule(static) reduction(| : bad, moved) if (parallel_)
    for (std::int64_t k = 0; k < n; ++k) drift_one(k, hk, hd, cached_vf, have_ref, bad, moved);
    check_finite(bad);
    if ((moved & 2) != 0) macro_abort_ = true;
    return (moved & 1) != 0;
  }
  /// kick_drift's work for grain k; sets bad / moved (never clears them).
  SEDPACK_ALWAYS_INLINE void drift_one(std::int64_t k, double hk, double hd, bool cached_vf,
                                       bool have_ref, int& bad, int& moved) {
    // A grain asleep or on a long step does not move here: its shape (os_) and its motion
    // since the build stand.
    if ((sleeping_ && asleep_[k]) || free_[k]) return;
    if (!g_.fixed[k]) {
      kick_grain<false>(k, hk, cached_vf);  // drift_grain sets w
      if (!drift_grain(k, hd)) bad = 1;
      // Faster than the long step's speed bound: the long step ends after this step.
      if (macro_left_ > 0 && surface_speed(k) > macro_ub_) moved |= 2;
    }
    const Vec3 u = Shape::tracked_axis(g_.q[k]);
    set_shape(k, u);
    if (have_ref) {
      const GrainMotion gm = motion_of(k, u, s_.skin);
      motion_[k] = gm.body;
      if (gm.stale) moved |= 1;
    }
  }

  /// Grain k's motion since the last build (the staleness test and the certificate bound).
  SEDPACK_ALWAYS_INLINE GrainMotion motion_of(std::int64_t k, const Vec3& u, double skin) const {
    return grain_motion(image_(g_.x[k] - pairs_.x_ref[k]), u, pairs_.u_ref[k],
                        pair_shapes_.turn_lever[k], pair_shapes_.radius[k], skin);
  }
  /// motion_ of the current state: zero right after a build, else recomputed (after a load).
  void refresh_motion() {
    const std::size_t n = g_.size();
    motion_.assign(n, 0.0);
    if (pairs_.x_ref.size() != n || pairs_.u_ref.size() != n) return;
    for (std::size_t k = 0; k < n; ++k) {
      motion_[k] =
          motion_of(static_cast<std::int64_t>(k), Shape::tracked_axis(g_.q[k]), s_.skin).body;
    }
  }

  /// After archive(): every per-grain array has one entry per grain, every per-pair array one
  /// per pair, and the pairs are grain indices i < j in range. A checkpoint whose checksum
  /// matches always passes; this guards the reader against crafted or garbled payloads (the
  /// checkpoint fuzz target reads them with the checksum off). Throws std::runtime_error.
  void check_archived_state() const {
    const std::size_t n = g_.x.size(), np = pairs_.i.size();
    // Arrays that prepare_pairs() sizes may also be empty (a state saved before any force
    // evaluation).
    const auto sized = [](const auto& v, std::size_t m) { return v.empty() || v.size() == m; };
    bool ok = g_.q.size() == n && g_.v.size() == n && g_.w.size() == n && g_.angmom.size() == n &&
              g_.force.size() == n && g_.torque.size() == n && g_.shape.size() == n &&
              sized(g_.c, n) && g_.mass.size() == n && g_.inertia.size() == n &&
              g_.fixed.size() == n && g_.id.size() == n && floor_spring_.size() == n &&
              f_ext_.size() == n && t_ext_.size() == n && u_fluid_.size() == n &&
              beta_.size() == n && floor_active_.size() == n && sized(floor_fn_, n) &&
              sized(floor_ft_, n) && asleep_.size() == n && rest_steps_.size() == n &&
              still_.size() == n && free_.size() == n && macro_left_ >= 0 && macro_done_ >= 0 &&
              sized(pair_force_, np) && sized(pair_torque_a_, np) && sized(pair_torque_b_, np) &&
              pairs_.j.size() == np && pairs_.lambda.size() == np && pairs_.spring.size() == np &&
              pairs_.gap.size() == np && sized(pair_active_, np) && sized(pair_fn_, np) &&
              sized(pair_ft_, np) && sized(pair_overlap_, np) &&
              (pairs_.x_ref.empty() || pairs_.x_ref.size() == n) &&
              (pairs_.u_ref.empty() || pairs_.u_ref.size() == n) && n == inv_mass_.size();
    for (std::size_t p = 0; ok && p < np; ++p) {
      ok = pairs_.i[p] >= 0 && pairs_.i[p] < pairs_.j[p] &&
           static_cast<std::size_t>(pairs_.j[p]) < n;
    }
    if (!ok) throw std::runtime_error("the engine state's arrays do not match (corrupt)");
  }

  void check_finite(int bad) const {
    const auto n = static_cast<std::int64_t>(g_.size());
    if (bad) {
      for (std::int64_t k = 0; k < n; ++k) {
        if (!g_.x[k].allFinite() || !g_.v[k].allFinite() || !g_.angmom[k].allFinite()) {
          throw SimulationError("non-finite state of grain id " + std::to_string(g_.id[k]) +
                                " at step " + std::to_string(steps_ + 1));
        }
        if (!(std::abs(g_.x[k].z()) < s_.z_limit)) {
          throw SimulationError("grain id " + std::to_string(g_.id[k]) +
                                " left the domain (z = " + std::to_string(g_.x[k].z()) +
                                " m, limit " + std::to_string(s_.z_limit) + " m) at step " +
                                std::to_string(steps_ + 1));
        }
      }
    }
  }

  /// Net force and torque at the end of the step (drag at the final velocity), for the static
  /// criterion and the outputs.
  void store_net_forces() {
    const auto n = static_cast<std::int64_t>(g_.size());
#pragma omp parallel for schedule(static) if (parallel_)
    for (std::int64_t k = 0; k < n; ++k) {
      if (g_.fixed[k]) {
        g_.force[k].setZero();
        g_.torque[k].setZero();
        continue;
      }
      store_net_force(k);
    }
  }
  void store_net_force(std::int64_t k) {
    g_.force[k] = f_ext_[k] + beta_[k] * (u_fluid_[k] - g_.v[k]);
    g_.torque[k] = t_ext_[k] - gamma_[k] * g_.w[k];
  }

  [[noreturn]] void report_runaway() const {
    std::size_t worst = 0;
    for (std::size_t p = 1; p < pair_overlap_.size(); ++p) {
      if (!(pair_overlap_[p] <= pair_overlap_[worst])) worst = p;
    }
    throw SimulationError(
        "runaway overlap between grains id " + std::to_string(g_.id[pairs_.i[worst]]) + " and id " +
        std::to_string(g_.id[pairs_.j[worst]]) + " at step " + std::to_string(steps_) +
        ": overlap / a = " + std::to_string(pair_overlap_[worst]) +
        " (the time step is too large or the stiffness too low)");
  }

  /// Below this many grains a step is too short to share between threads (the fork/join cost
  /// dominates); results are the same either way.
  static constexpr std::size_t kMinGrainsForThreads = 256;
  /// Pairs per block of the pair loop (the block's lists live on the stack: ~10 KB).
  static constexpr std::int64_t kPairBlock = 64;
  /// The separation certificate of a pair that PW found apart (else -1): the gap bound of its F
  /// (separation_gap_bound), referred to the last build's configuration by subtracting the two
  /// grains' motions since then (triangle inequality).
  [[nodiscard]] double certified_gap(const PWContact& pw, std::int32_t a, std::int32_t b) const {
    if constexpr (!Shape::kSeparationCertificates) return -1.0;
    if (pw.touching || !(pw.F > 1.0)) return -1.0;
    return separation_gap_bound(pw.F, pair_shapes_.inner_radius[a], pair_shapes_.inner_radius[b]) -
           (motion_[a] + motion_[b]);
  }
  /// -v if neg, else v: the sign bits flipped by a mask (exactly -v; no branch).
  SEDPACK_ALWAYS_INLINE static Vec3 negate_if(const Vec3& v, bool neg) {
    const std::uint64_t mask = static_cast<std::uint64_t>(neg) << 63;
    Vec3 out;
    for (int c = 0; c < 3; ++c) {
      out[c] = std::bit_cast<double>(std::bit_cast<std::uint64_t>(v[c]) ^ mask);
    }
    return out;
  }
  /// Above this many grains the step's data (~1 KB per grain) is far beyond the L2 cache, and
  /// the pair loop's and the gather's reads of the partner grain's data (random within a few
  /// thousand grains) miss it: those loops then prefetch a few iterations ahead. A hint only:
  /// the same values are computed either way; below it the prefetches would cost more than
  /// they save (docs/PERFORMANCE.md, "Two PW solves per vector, grains numbered bottom up").
  static constexpr std::int64_t kPrefetchMinGrains = 20000;
  static constexpr std::int64_t kPairAhead = 32, kGatherAhead = 8;
  /// The second grain's data that pair p's bounding-sphere test and PW will read.
  SEDPACK_ALWAYS_INLINE void prefetch_pair(std::int64_t p) const {
    const std::int32_t b = pairs_.j[p];
    __builtin_prefetch(&g_.x[b]);
    __builtin_prefetch(&os_[b]);
    __builtin_prefetch(&pair_shapes_.radius[b]);
    __builtin_prefetch(&motion_[b]);
  }
  /// The incident pairs' loads that grain k's gather will read.
  SEDPACK_ALWAYS_INLINE void prefetch_gather(std::int64_t k) const {
    for (std::int32_t e = pairs_.offset[k]; e < pairs_.offset[k + 1]; ++e) {
      const std::int32_t p = pairs_.incident[e];
      __builtin_prefetch(&pairs_.i[p]);
      __builtin_prefetch(&pair_force_[p]);
      __builtin_prefetch(&pair_torque_a_[p]);
      __builtin_prefetch(&pair_torque_b_[p]);
    }
  }
  /// The fluid's begin_step does nothing (QuiescentFluid): step() is then one parallel region
  /// (drift, pair loop, gather, kick) while the list stays fresh; results are the same bits.
  static constexpr bool kFusedStep = requires {
    requires Fluid::kBeginStepIsNoop;
  };
  /// The pair loop's PW settings: the defaults, plus the exit for pairs proven apart.
  static constexpr PWSettings kPairLoopPW{.exit_when_separated = true};
  static_assert(kPairLoopPW.exit_when_separated &&
                    kPairLoopPW.step_tolerance == PWSettings{}.step_tolerance,
                "perram_wertheim_x2 (SpheroidShape::contact_two) implements these settings only");
  bool parallel_ = true;
  bool sleeping_ = false;   ///< s_.sleep.enabled
  bool multirate_ = false;  ///< s_.multirate.enabled
  // the long step in progress (MultirateSettings; archived)
  std::vector<std::uint8_t> free_;  ///< grain k is on it
  std::int64_t macro_left_ = 0;     ///< its steps still to go (0: none in progress)
  std::int64_t macro_done_ = 0;     ///< its steps done
  double macro_ub_ = 0.0;           ///< its speed bound [m/s]
  std::int64_t macro_free_ = 0;     ///< grains on the last long step
  bool macro_abort_ = false;        ///< a grain exceeded the bound: end it after this step
  bool sync_stale_ = false;         ///< the last long step's grains made the list stale
  MinimumImage image_;  ///< s_.box with cached reciprocal periods (the hot loops' minimum image)
  [[no_unique_address]] Timers timers_;
  Grains g_;
  EngineSettings s_;
  Law law_;
  Fluid fluid_;
  PairList pairs_;
  double time_ = 0.0;
  std::int64_t steps_ = 0;
  bool forces_valid_ = false;
  /// The per-pair slots (pair_active_, the forces, torques and springs of pairs not in contact)
  /// may not describe the current list: after a rebuild or a load. The next force evaluation
  /// then writes every slot.
  bool slots_dirty_ = true;
  double max_overlap_ratio_ = 0.0;
  // cold per-grain constants
  std::vector<double> inv_mass_, gamma_, weight_ref_;
  std::vector<DragShape> drag_;
  DragClosure drag_closure_;  ///< the fluid's part of the drag law (s_'s density, viscosity, area)
  PairShapes pair_shapes_;    ///< bounding radius and capsule per grain (list, pair loop, motion)
  std::vector<std::uint8_t> symmetric_top_;    ///< I_1 == I_2: the exact symmetric-top drift
  std::vector<double> inv_iperp_, spin_coef_;  ///< 1 / I_perp and 1/I_3 - 1/I_perp
  std::vector<Oriented> shape_os_;             ///< shape scalars of os_ (centre and axis unset)
  std::vector<double> volume_;
  double kick_h_ = -1.0;                   ///< h of the cached kick factors
  std::vector<Vec3> kick_rate_, kick_hf_;  ///< gamma / I_c and h (1 - e^-x)/x, per grain
  std::vector<double> kick_vf_;  ///< the translational kick factor (kick_grain), per grain
  double kick_vf_h_ = -1.0;      ///< the h kick_vf_ holds, -1 when it is stale
  // per-step work arrays (sized once; no allocation per step)
  std::vector<Oriented> os_;  ///< every grain's shape as the narrow phase reads it
  std::vector<Vec3> f_ext_, t_ext_, u_fluid_;
  std::vector<double> beta_;
  std::vector<double> motion_;  ///< GrainMotion::body of each grain since the last build [m]
  std::vector<Vec3> pair_force_, pair_torque_a_, pair_torque_b_;
  std::vector<std::uint8_t> pair_active_;
  std::vector<double> pair_fn_, pair_ft_, pair_overlap_;
  std::vector<typename Law::PairConstants> pair_law_;   ///< per pair, from its effective mass
  std::vector<typename Law::PairConstants> floor_law_;  ///< per grain, effective mass = its mass
  std::vector<double>
      floor_reach_;  ///< 2 max(a, b): a centre this high above the floor is off it [m]
  std::vector<Vec3> floor_spring_;
  std::vector<std::uint8_t> floor_active_;
  std::vector<double> floor_fn_, floor_ft_;
  // sleeping (SleepSettings; archived, so a resumed run continues bit for bit)
  std::vector<std::uint8_t> asleep_;      ///< mobile grain asleep
  std::vector<std::int32_t> rest_steps_;  ///< consecutive steps at rest (awake grains)
  std::vector<std::uint8_t> still_;       ///< fixed or asleep (derived)
  std::vector<double> rv_;                ///< equivalent radius r_v [m] (cold)
};

}  // namespace sedpack
