// Initial states (docs/PHYSICS.md section 10): the fixed random base layer, the random
// non-overlapping fill of the column, or a state read from a particles CSV.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "sedpack/config/params.hpp"
#include "sedpack/contact/periodic.hpp"
#include "sedpack/neighbor/cell_grid.hpp"
#include "sedpack/setup/rng.hpp"
#include "sedpack/state/grains.hpp"

namespace sedpack {

/// The requested state cannot be built (the column cannot hold the grains, for example).
struct SetupError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// Random sequential addition of one grain shape into a region, with the exact PW overlap test
/// against every grain already in `g` (periodic in x and y).
class SequentialPlacer {
 public:
  /// Grains up to `max_radius` (bounding radius) placed among the grains already in g, at heights
  /// up to about z_top (higher ones are placed correctly too, only slower); `expected_grains`
  /// bounds the grid's size (neighbor/cell_grid.hpp).
  SequentialPlacer(Grains& g, const PeriodicXY& box, double max_radius, double z_top = 0.0,
                   std::size_t expected_grains = 0);
  /// True (and the grain is added) when a grain of `shape` at (pos, ori) overlaps nothing.
  bool try_add(std::int64_t id, const Spheroid& shape, double density, const Vec3& pos,
               const Quat& ori, bool fixed);
  /// True when a grain of `shape` at (pos, ori) would overlap nothing.
  [[nodiscard]] bool fits(const Spheroid& shape, const Vec3& pos, const Quat& ori) const;
  /// The same for a triaxial ellipsoid (body axes the columns of ori's rotation); once the
  /// region holds a triaxial grain every test takes the 3x3 solver (perram_wertheim_3x3.hpp).
  bool try_add(std::int64_t id, const Ellipsoid& shape, double density, const Vec3& pos,
               const Quat& ori, bool fixed);
  [[nodiscard]] bool fits(const Ellipsoid& shape, const Vec3& pos, const Quat& ori) const;

 private:
  void insert(std::size_t index);
  Grains& g_;
  bool triaxial_ = false;  ///< g_ holds a triaxial grain
  PeriodicXY box_;
  CellGrid grid_;
  std::vector<std::vector<std::int64_t>> buckets_;  // per cell; setup only: allocation is fine
};

struct BaseLayerInfo {
  std::int64_t count = 0;  ///< grains in the base layer
  double top = 0.0;        ///< highest point of the layer [m]
  double coverage = 0.0;   ///< sum of the grains' horizontal footprints / box area
};

/// The fixed base (domain.base = "random_layer"): grains at random positions and uniformly random
/// orientations, each with its lowest point between the floor and a/2 above it, added by
/// orientation-first random sequential addition to saturation (`saturation_failures` / 40
/// orientations in a row that fit nowhere in 400 tries); then every place (on a grid of a/2)
/// where an upright grain, the narrowest way through, could still reach the floor gets a grain.
/// The floor plane stays a contact surface as a safeguard.
BaseLayerInfo add_base_layer(Grains& g, SequentialPlacer& placer, const Spheroid& shape,
                             double density, const PeriodicXY& box, Rng& rng,
                             int saturation_failures = 4000);
/// The same layer of triaxial grains (particles.shape = "ellipsoid"): the probe of step 2 is an
/// upright spheroid of radius 0.8 a_min and half-length a_max.
BaseLayerInfo add_base_layer(Grains& g, SequentialPlacer& placer, const Ellipsoid& shape,
                             double density, const PeriodicXY& box, Rng& rng,
                             int saturation_failures = 4000);

/// `count` mobile grains at uniformly random positions (centres with z in [z_lo, z_hi]) and
/// orientations, at rest, without overlaps. Throws SetupError when the column cannot hold them.
void add_random_fill(Grains& g, SequentialPlacer& placer, std::int64_t count, const Spheroid& shape,
                     double density, const PeriodicXY& box, double z_lo, double z_hi, Rng& rng);
/// The same with one shape per grain, placed in the order given (the placer's cell must hold the
/// largest; z_lo and z_hi must keep the largest inside the column).
void add_random_fill(Grains& g, SequentialPlacer& placer, const std::vector<Spheroid>& shapes,
                     double density, const PeriodicXY& box, double z_lo, double z_hi, Rng& rng);
void add_random_fill(Grains& g, SequentialPlacer& placer, const std::vector<Ellipsoid>& shapes,
                     double density, const PeriodicXY& box, double z_lo, double z_hi, Rng& rng);

/// Renumbers grains first .. size() - 1 from the bottom up (increasing centre height, ties by
/// index) and sets their ids to their new indices. Why: the engine's threads each take a
/// contiguous range of grains (and of the pairs, which follow the grains), so with grains
/// numbered by height each thread holds a layer of the column and almost every contact has both
/// grains on the same thread; numbered in the random order of placement, half the contacts
/// straddle the two threads, whose caches then trade those grains' data every step (measured on
/// the settled bed: 1.62x on two threads in placement order, 1.85x bottom-up; docs/PERFORMANCE.md,
/// "Two PW solves per vector, grains numbered bottom up"). Touching grains are close in memory too.
void number_bottom_up(Grains& g, std::size_t first);

/// Bounds on an initial state read from a CSV (validate_initial_state).
inline constexpr double kMaxLateralWidths = 1e3;   ///< |x|, |y| in box widths
inline constexpr double kMaxColumns = 10.0;        ///< z in columns above the floor
inline constexpr double kMaxInitialOverlap = 0.5;  ///< overlap / a: the engine's runaway limit

/// Refuses (SetupError naming `file` and the grain id) a state that the engine could not run
/// sensibly: a grain too long for the periodic box (4 b > domain.width), a centre more than
/// kMaxLateralWidths widths away laterally, below the floor (a fixed grain: more than b below
/// it) or above kMaxColumns columns, a
/// speed or tip speed at which a head-on contact would overlap by more than the minor
/// semi-axis, an overlap above kMaxInitialOverlap of the minor semi-axis, or a height span
/// that analysis.profile_bin would cut into more than 1e6 bins.
void validate_initial_state(const Grains& g, const Config& cfg, const std::string& file);

/// The whole initial state of a run from its config: base layer (or none) and random fill, or the
/// CSV named by particles.initial (which then holds every grain, fixed ones too, in the file's
/// order). With particles.shape = "ellipsoid" the base layer and the fill are triaxial grains of
/// particles.axis_ratios. The fill is numbered bottom up (number_bottom_up) after the base layer,
/// whose grains keep their placement order.
Grains make_initial_state(const Config& cfg);

}  // namespace sedpack
