// Plain parameter structs the engine runs from. Every field has its unit and its default here;
// docs/CONFIG.md lists the same with the TOML key. Parsing and validation live in
// config/config.hpp: by the time an engine sees these, every value is known to be in range.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace sedpack {

enum class BaseKind { RandomLayer, Floor };
enum class FluidModel { Quiescent, Stokes };
enum class DragArea { Projected, Equivalent };
enum class FluidTop { Lid, Open };
enum class Voidage { None, DiFelice };
enum class SizeDistribution { Monodisperse, Lognormal, Uniform, Discrete };
enum class GrainShape { Spheroid, Ellipsoid };

struct DomainParams {
  double width = 0.1;   ///< [m] periodic width and depth of the box (x and y)  `domain.width`
  double height = 0.8;  ///< [m] height of the initial fill region             `domain.height`
  BaseKind base = BaseKind::RandomLayer;  ///< `domain.base`: "random_layer" | "floor"
};

struct ParticleParams {
  std::int64_t count = 9000;  ///< number of mobile grains            `particles.count`
  double equivalent_radius =
      2e-3;  ///< [m] radius of the equal-volume sphere `particles.equivalent_radius`
  double aspect_ratio = 0.6;  ///< a/b in (0, 5]                       `particles.aspect_ratio`
  /// `particles.shape`: "spheroid" (particles.aspect_ratio) or "ellipsoid" (particles.axis_ratios).
  GrainShape shape = GrainShape::Spheroid;
  /// [-] `particles.axis_ratios`: "ellipsoid" only, the semi-axes along body x, y, z in these
  /// proportions, scaled to the equivalent radius (ax ay az = r_v^3). Empty for "spheroid".
  std::vector<double> axis_ratios;
  double density = 2700.0;         ///< [kg/m^3]                            `particles.density`
  std::string initial = "random";  ///< "random" or a CSV path             `particles.initial`
  /// `particles.size_distribution`: equivalent radii of a random fill, equivalent_radius times a
  /// factor drawn per grain (setup/size_distribution.hpp).
  SizeDistribution size_distribution = SizeDistribution::Monodisperse;
  /// [-] `particles.size_spread`: lognormal: sigma of ln(factor); uniform: half-width s, factor
  /// in [1 - s, 1 + s].
  double size_spread = 0.0;
  std::vector<double> sizes;           ///< [-] `particles.sizes`: discrete: the factors
  std::vector<double> size_fractions;  ///< [-] `particles.size_fractions`: their number fractions
  /// [-] `particles.mixture_fraction`: number fraction of the fill's grains of the second shape.
  double mixture_fraction = 0.0;
  double mixture_aspect_ratio = 1.0;  ///< [-] `particles.mixture_aspect_ratio`: its a/b
};

struct ContactParams {
  double normal_stiffness = 1e5;  ///< [N/m] k_n `contact.normal_stiffness`
  double restitution = 0.5;       ///< e in (0, 1]                          `contact.restitution`
  double friction = 1000.0;       ///< Coulomb mu >= 0                      `contact.friction`
  double tangential_stiffness_ratio =
      2.0 / 7.0;  ///< k_t / k_n           `contact.tangential_stiffness_ratio`
};

struct FluidParams {
  FluidModel model = FluidModel::Quiescent;  ///< `fluid.model`: "quiescent" | "stokes"
  double density = 1000.0;  ///< [kg/m^3] 0 = dry grains                 `fluid.density`
  double viscosity = 0.1;   ///< [Pa s]                                  `fluid.viscosity`
  double gravity = 9.81;    ///< [m/s^2] along -z; 0 = no gravity        `fluid.gravity`
  DragArea drag_area = DragArea::Projected;  ///< `fluid.drag_area`: "projected" | "equivalent"
  // fluid.model = "stokes" only (docs/FLUID.md):
  double cell_size = 0.0;      ///< [m] grid cell side, 0 = auto (about 2.5 d_v) `fluid.cell_size`
  double column_height = 0.0;  ///< [m] grid height, 0 = domain.height     `fluid.column_height`
  FluidTop top =
      FluidTop::Lid;  ///< `fluid.top_boundary`: "lid" (no slip) | "open" (p = 0, no shear)
  Voidage voidage = Voidage::None;            ///< `fluid.voidage`: "none" | "di_felice"
  std::int64_t coupling_interval = 0;         ///< DEM steps per fluid update, 0 = adaptive
                                              ///< `fluid.coupling_interval`
  double solver_tolerance = 1e-8;             ///< relative residual of the pressure solve
                                              ///< `fluid.solver_tolerance`
  std::int64_t solver_max_iterations = 2000;  ///< `fluid.solver_max_iterations`
  std::int64_t smoothing = 0;  ///< lateral smoothing passes of eps, 0 = none `fluid.smoothing`
};

struct RunParams {
  std::uint64_t seed = 1;        ///< random seed                          `run.seed`
  double max_time = 60.0;        ///< [s] simulated-time limit            `run.max_time`
  std::int64_t max_steps = 0;    ///< step limit, 0 = none                `run.max_steps`
  double time_step = 0.0;        ///< [s] 0 = "auto"                      `run.time_step`
  int steps_per_collision = 20;  ///< N in dt = t_c / N for "auto"        `run.steps_per_collision`
  int threads = 0;               ///< OpenMP threads, 0 = all cores       `run.threads`
  double skin = 0.2;             ///< Verlet skin as a fraction of r_v     `run.skin`
  // Static criterion (docs/PHYSICS.md section 11): every mobile grain at once, for settle_time.
  double settle_force_ratio =
      5e-2;  ///< |net F| / buoyant weight below this  `run.settle_force_ratio`
  double settle_torque_ratio =
      5e-2;                    ///< |net torque| / (buoyant weight * r_v)  `run.settle_torque_ratio`
  double settle_speed = 1e-3;  ///< [m/s] max |v| (and |w| r_v) below this `run.settle_speed`
  double settle_time = 0.05;   ///< [s] how long the criterion must hold `run.settle_time`
  /// bound on the bed's projected compaction per doubling of t, 0 = off `run.settle_compaction`
  double settle_compaction = 0.0;
  double checkpoint_interval =
      60.0;  ///< [s of wall time] between checkpoints `run.checkpoint_interval`
  // Sleeping (docs/PHYSICS.md, "Sleeping"): grains at rest stop being integrated.
  bool sleep = false;               ///< `run.sleep`
  double sleep_speed = 1e-6;        ///< [m/s] |v| (and |w| r_v) below this `run.sleep_speed`
  double sleep_force_ratio = 5e-3;  ///< |net F| / weight (torque alike) `run.sleep_force_ratio`
  double sleep_wake_ratio = 1e-2;   ///< |net F| / weight that wakes `run.sleep_wake_ratio`
  double sleep_time = 0.01;         ///< [s] at rest this long to sleep `run.sleep_time`
  // Long steps for free grains (docs/PHYSICS.md, "Long steps for free grains").
  bool multirate = false;             ///< `run.multirate`
  std::int64_t multirate_steps = 50;  ///< [steps] the long step `run.multirate_steps`
};

struct AnalysisParams {
  double slab_thickness = 0.01;               ///< [m] delta `analysis.slab_thickness`
  std::optional<std::array<double, 2>> slab;  ///< [m] explicit [z_lo, z_hi]  `analysis.slab`
  double profile_bin =
      2.5e-4;  ///< [m] bin height of the solid-fraction profile `analysis.profile_bin`
  int rattler_contacts =
      2;  ///< grains with fewer contacts are rattlers `analysis.rattler_contacts`
};

struct OutputParams {
  double frame_interval =
      0.0;  ///< [s simulated] between VTK frames, 0 = final frame only `output.frame_interval`
  double series_interval =
      1e-3;  ///< [s simulated] between series.csv rows  `output.series_interval`
};

/// The fully resolved configuration of one run.
struct Config {
  DomainParams domain;
  ParticleParams particles;
  ContactParams contact;
  FluidParams fluid;
  RunParams run;
  AnalysisParams analysis;
  OutputParams output;
};

}  // namespace sedpack
