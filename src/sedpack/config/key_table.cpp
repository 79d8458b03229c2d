// The config key table (see key_table.hpp) and the public views of it in config.hpp.
#include "sedpack/config/key_table.hpp"

#include <algorithm>
#include <type_traits>

namespace sedpack {
namespace config_detail {
namespace {

namespace fs = std::filesystem;

constexpr std::int64_t kMaxThreads = 1024;
/// particles.aspect_ratio: prolate below 1, oblate above, the contact solver tested over it.
constexpr Interval kAspectRatio{0.0, false, 5.0, true};
/// particles.size_spread: sigma of ln r (lognormal) or the relative half-width (uniform, < 1).
constexpr Interval kSizeSpread{0.0, true, 1.0, true};
/// particles.sizes: factors of particles.equivalent_radius.
constexpr Interval kSizeFactor{0.0, false, 10.0, true};
constexpr Interval kSolverTolerance{0.0, false, 1e-2, true};

// The member `S.M` of a Config (`&Config::fluid`, `&FluidParams::viscosity`).
template <auto S, auto M>
auto& field(Config& c) {
  return (c.*S).*M;
}
template <auto S, auto M>
const auto& field(const Config& c) {
  return (c.*S).*M;
}

KeySpec row(std::string_view key, std::string_view unit, std::string_view meaning,
            std::string_view source) {
  KeySpec k;
  k.key = key;
  k.unit = unit;
  k.meaning = meaning;
  k.source = source;
  return k;
}

// A real number in `range`; `note` is appended to the allowed text (a cross-check).
template <auto S, auto M>
KeySpec number(std::string_view key, std::string_view unit, Interval range,
               std::string_view meaning, std::string_view source, std::string_view note = {}) {
  KeySpec k = row(key, unit, meaning, source);
  k.range = range;
  k.allowed = interval_text(range) + std::string(note);
  k.read = [](const KeySpec& s, Config& c, const toml::node& n, const Site& site) {
    field<S, M>(c) = read_number(n, s.key, site, s.range, s.unit);
  };
  k.json = [](const Config& c) { return nlohmann::json(field<S, M>(c)); };
  k.toml = [](const Config& c) { return toml_double(field<S, M>(c)); };
  return k;
}

// An integer in [lo, hi], stored in the member's own integer type.
template <auto S, auto M>
KeySpec integer(std::string_view key, std::string_view unit, std::int64_t lo, std::int64_t hi,
                std::string_view meaning, std::string_view source) {
  KeySpec k = row(key, unit, meaning, source);
  k.lo = lo;
  k.hi = hi;
  k.allowed = "integer in " + int_interval_text(lo, hi);
  k.read = [](const KeySpec& s, Config& c, const toml::node& n, const Site& site) {
    using T = std::remove_reference_t<decltype(field<S, M>(c))>;
    field<S, M>(c) = static_cast<T>(read_integer(n, s.key, site, s.lo, s.hi));
  };
  k.json = [](const Config& c) { return nlohmann::json(field<S, M>(c)); };
  k.toml = [](const Config& c) { return fmt::format("{}", field<S, M>(c)); };
  return k;
}

template <auto S, auto M>
KeySpec flag(std::string_view key, std::string_view meaning, std::string_view source) {
  KeySpec k = row(key, "", meaning, source);
  k.allowed = "true or false";
  k.read = [](const KeySpec& s, Config& c, const toml::node& n, const Site& site) {
    field<S, M>(c) = read_bool(n, s.key, site);
  };
  k.json = [](const Config& c) { return nlohmann::json(field<S, M>(c)); };
  k.toml = [](const Config& c) { return std::string(field<S, M>(c) ? "true" : "false"); };
  return k;
}

// One of the strings of Choices<E>, E the member's enum type.
template <auto S, auto M>
KeySpec choice(std::string_view key, std::string_view meaning, std::string_view source) {
  using E = std::remove_cvref_t<decltype(field<S, M>(std::declval<Config&>()))>;
  KeySpec k = row(key, "", meaning, source);
  for (const auto& [name, value] : Choices<E>::list) {
    k.allowed += fmt::format("{}`\"{}\"`", k.allowed.empty() ? "" : " \\| ", name);
  }
  k.read = [](const KeySpec& s, Config& c, const toml::node& n, const Site& site) {
    field<S, M>(c) = read_choice(n, s.key, site, Choices<E>::list);
  };
  k.json = [](const Config& c) { return nlohmann::json(choice_name(field<S, M>(c))); };
  k.toml = [](const Config& c) { return toml_string(choice_name(field<S, M>(c))); };
  return k;
}

// An array of numbers, each in `range`.
template <auto S, auto M>
KeySpec number_list(std::string_view key, Interval range, std::string_view meaning,
                    std::string_view source) {
  KeySpec k = row(key, "", meaning, source);
  k.range = range;
  k.allowed = "each in " + interval_text(range);
  k.read = [](const KeySpec& s, Config& c, const toml::node& n, const Site& site) {
    field<S, M>(c) = read_number_list(n, s.key, site, s.range);
  };
  k.json = [](const Config& c) { return nlohmann::json(field<S, M>(c)); };
  k.toml = [](const Config& c) {
    std::string out = "[";
    for (const double v : field<S, M>(c)) out += (out.size() > 1 ? ", " : "") + toml_double(v);
    return out + "]";
  };
  return k;
}

// A key whose value is not one plain type: its reader and writers are given.
KeySpec special(std::string_view key, std::string_view unit, std::string_view allowed,
                std::string_view meaning, std::string_view source, ReadFn read, JsonFn json,
                TomlFn toml) {
  KeySpec k = row(key, unit, meaning, source);
  k.allowed = allowed;
  k.read = read;
  k.json = json;
  k.toml = toml;
  return k;
}

// particles.initial: "random", or a CSV file that must exist. Relative paths are resolved against
// the site's base directory and stored absolute, so a checkpoint or a sweep case directory can be
// read from anywhere.
void read_initial(const KeySpec& s, Config& c, const toml::node& n, const Site& site) {
  const std::string& text = read_string(n, s.key, site);
  if (text == "random") {
    c.particles.initial = text;
    return;
  }
  if (text.empty()) {
    fail(site, fmt::format("{} is empty; it must be \"random\", the path of a particles.csv or "
                           "of a LAMMPS data file (.data)",
                           s.key));
  }
  fs::path p(text);
  if (p.is_relative()) p = site.base_dir / p;
  p = fs::absolute(p).lexically_normal();
  std::error_code ec;
  if (!fs::is_regular_file(p, ec)) {
    // docs/CONFIG.md, "Notes": a path from --set is relative to the current directory, one in
    // a file to that file's directory.
    const bool from_set = site.where.rfind("--set ", 0) == 0;
    fail(site, fmt::format("{} = \"{}\": the file {} does not exist (it must be \"random\", a "
                           "particles.csv or a LAMMPS data file; a relative path is resolved "
                           "against {}, {})",
                           s.key, text, p.string(),
                           from_set ? "the current directory" : "the config file's directory",
                           site.base_dir.string()));
  }
  c.particles.initial = p.string();
}

// run.time_step: "auto" (stored as 0) or a number of seconds.
void read_time_step(const KeySpec& s, Config& c, const toml::node& n, const Site& site) {
  if (const auto* str = n.as_string()) {
    if (str->get() != "auto") {
      fail(site, fmt::format("{} = \"{}\" is not allowed; it must be \"auto\" or a number of "
                             "seconds in (0, inf)",
                             s.key, str->get()));
    }
    c.run.time_step = 0.0;
  } else if (n.is_number()) {
    // 0 is how "auto" is stored, but as input it is refused: it reads like a mistake (a unit
    // slip, an unset variable), and docs/CONFIG.md asks for the word.
    const auto v = n.value<double>();
    if (v && *v == 0.0) {
      fail(site, fmt::format("{} = 0 is not a time step; for the automatic one (t_c / "
                             "run.steps_per_collision) write \"auto\", otherwise a number of "
                             "seconds in (0, inf)",
                             s.key));
    }
    c.run.time_step = read_number(n, s.key, site, kPositive, s.unit);
  } else {
    fail(site, fmt::format("{} must be \"auto\" or a number of seconds in (0, inf), got {}", s.key,
                           describe(n)));
  }
}

// analysis.slab: [z_lo, z_hi] with z_lo < z_hi, or "auto" (only useful from --set, to undo an
// explicit slab).
void read_slab(const KeySpec& s, Config& c, const toml::node& n, const Site& site) {
  if (const auto* str = n.as_string(); str != nullptr && str->get() == "auto") {
    c.analysis.slab.reset();
    return;
  }
  const auto* arr = n.as_array();
  if (arr == nullptr || arr->size() != 2) {
    fail(site, fmt::format("{} must be an array of two numbers [z_lo, z_hi] in m, got {}{}", s.key,
                           describe(n),
                           arr != nullptr ? fmt::format(" of {} elements", arr->size()) : ""));
  }
  const double lo = read_number(*arr->get(0), s.key + "[0]", site, kAnyReal, "m");
  const double hi = read_number(*arr->get(1), s.key + "[1]", site, kAnyReal, "m");
  if (!(lo < hi)) {
    fail(site, fmt::format("{} = [{}, {}] is not allowed: it must be [z_lo, z_hi] with "
                           "z_lo < z_hi",
                           s.key, lo, hi));
  }
  c.analysis.slab = std::array<double, 2>{lo, hi};
}

std::vector<KeySpec> build_table() {
  using C = Config;
  using P = ParticleParams;
  using F = FluidParams;
  using R = RunParams;
  std::vector<KeySpec> t;
  // [domain]
  t.push_back(number<&C::domain, &DomainParams::width>(
      "domain.width", "m", kPositive, "width and depth of the box (periodic in x and y)",
      "paper (w = 0.1 m)", ", and ≥ 2·(2b), see below"));
  t.push_back(number<&C::domain, &DomainParams::height>(
      "domain.height", "m", kPositive, "height of the region the grains start in",
      "paper (h = 0.8 m)", ", and ≥ 2b for a random fill"));
  t.push_back(choice<&C::domain, &DomainParams::base>(
      "domain.base",
      "what the grains settle on: `\"random_layer\"` = one layer of grains fixed at random "
      "orientations on the floor; `\"floor\"` = the bare floor plane only",
      "paper (fixed disordered base)"));
  // [particles]
  t.push_back(integer<&C::particles, &P::count>(
      "particles.count", "", 0, kInt64Max, "number of mobile grains",
      "sedpack choice (≈ 9000 grains make a 5 cm bed at w = 0.1 m)"));
  t.push_back(number<&C::particles, &P::equivalent_radius>(
      "particles.equivalent_radius", "m", kPositive, "r_v, radius of the sphere of equal volume",
      "paper (2 mm)", ", and ≥ 10⁻⁶ (see plausibility checks)"));
  t.push_back(number<&C::particles, &P::aspect_ratio>(
      "particles.aspect_ratio", "", kAspectRatio,
      "α = a/b of the spheroid, b along its symmetry axis: < 1 prolate, 1 sphere, > 1 oblate "
      "(docs/PHYSICS.md section 1)",
      "sedpack choice inside the paper's range 0.3 … 1.0; oblate grains beyond the paper"));
  t.push_back(choice<&C::particles, &P::shape>(
      "particles.shape",
      "`\"spheroid\"`: every grain a spheroid of aspect ratio `particles.aspect_ratio`; "
      "`\"ellipsoid\"`: every grain (base layer too) a triaxial ellipsoid with semi-axes in the "
      "proportions `particles.axis_ratios` (docs/PHYSICS.md, \"Triaxial ellipsoids\"; see "
      "\"Triaxial ellipsoids\" below)",
      "sedpack choice (the paper's grains are spheroids)"));
  t.push_back(number_list<&C::particles, &P::axis_ratios>(
      "particles.axis_ratios", kPositive,
      "`\"ellipsoid\"` only: three numbers [x, y, z], the semi-axes along body x, y and z in "
      "these proportions, scaled to the equivalent radius (a_x a_y a_z = r_v³); the largest at "
      "most 5 times the smallest; must be empty for `\"spheroid\"`",
      "sedpack choice"));
  t.push_back(number<&C::particles, &P::density>("particles.density", "kg/m³", kPositive,
                                                 "grain density", "paper (D = 2.7·10³ kg/m³)"));
  t.push_back(special(
      "particles.initial", "", "`\"random\"` or an existing file",
      "`\"random\"`: random sequential fill of the box; otherwise the path of a CSV with every "
      "grain (columns of the output `particles.csv`) or of a LAMMPS data file (`.data`, `.lmp`, "
      "`.lammps`; atom_style ellipsoid, docs/FORMATS.md)",
      "sedpack choice", read_initial,
      [](const Config& c) { return nlohmann::json(c.particles.initial); },
      [](const Config& c) { return toml_string(c.particles.initial); }));
  t.push_back(choice<&C::particles, &P::size_distribution>(
      "particles.size_distribution",
      "equivalent radii of a random fill's grains, drawn by number for each grain as r_v × a "
      "factor: `\"monodisperse\"` (factor 1), `\"lognormal\"` (factor e^(σZ), Z standard normal "
      "redrawn beyond \\|Z\\| = 3, so r_v is the median), `\"uniform\"` (factor uniform in "
      "[1 − s, 1 + s]), `\"discrete\"` (factor `particles.sizes[k]` with probability "
      "`particles.size_fractions[k]`). The fixed base layer is of grains of radius r_v; see "
      "\"Size distributions\" below",
      "sedpack choice (the paper's grains are monodisperse)"));
  t.push_back(number<&C::particles, &P::size_spread>(
      "particles.size_spread", "", kSizeSpread,
      "σ of ln(factor) for `\"lognormal\"`, the relative half-width s for `\"uniform\"`; must be "
      "0 otherwise",
      "sedpack choice", ", and < 1 for `\"uniform\"`"));
  t.push_back(number_list<&C::particles, &P::sizes>(
      "particles.sizes", kSizeFactor,
      "the factors of r_v for `\"discrete\"`, e.g. `[0.8, 1.25]`; must be empty otherwise",
      "sedpack choice"));
  t.push_back(number_list<&C::particles, &P::size_fractions>(
      "particles.size_fractions", kUnitOpenClosed,
      "the number fractions of `particles.sizes`, same length, adding up to 1 (within 10⁻⁶)",
      "sedpack choice"));
  t.push_back(number<&C::particles, &P::mixture_fraction>(
      "particles.mixture_fraction", "", kUnitClosed,
      "number fraction of a random fill's grains that have the second shape, "
      "`particles.mixture_aspect_ratio` (drawn per grain; the base layer has the first)",
      "sedpack choice"));
  t.push_back(number<&C::particles, &P::mixture_aspect_ratio>(
      "particles.mixture_aspect_ratio", "", kAspectRatio,
      "α of the second shape of a mixture (prolate, sphere or oblate, as "
      "`particles.aspect_ratio`); must stay 1 when `particles.mixture_fraction` is 0",
      "sedpack choice"));
  // [contact]
  t.push_back(number<&C::contact, &ContactParams::normal_stiffness>(
      "contact.normal_stiffness", "N/m", kPositive, "k_n of the linear spring",
      "paper (k_n = 10⁵ N/m)"));
  t.push_back(number<&C::contact, &ContactParams::restitution>(
      "contact.restitution", "", kUnitOpenClosed,
      "coefficient of restitution e, sets the normal dashpot", "paper (e = 0.5)"));
  t.push_back(number<&C::contact, &ContactParams::friction>(
      "contact.friction", "", kNonNegative, "Coulomb coefficient μ",
      "paper (μ = 0 and 1000; 1000 ≈ no sliding)"));
  t.push_back(number<&C::contact, &ContactParams::tangential_stiffness_ratio>(
      "contact.tangential_stiffness_ratio", "", kNonNegative, "k_t / k_n (default 2/7)",
      "sedpack choice (paper silent)"));
  // [fluid]
  t.push_back(choice<&C::fluid, &F::model>(
      "fluid.model",
      "`\"quiescent\"`: fluid at rest, hydrostatic pressure; `\"stokes\"`: coarse-grid "
      "volume-averaged Stokes flow, two-way coupled",
      "sedpack choice (the paper solves the Stokes equations for the fluid: `\"stokes\"`, "
      "docs/FLUID.md)"));
  t.push_back(number<&C::fluid, &F::density>("fluid.density", "kg/m³", kNonNegative,
                                             "fluid density ρ_f; 0 = dry grains (no fluid forces)",
                                             "paper (ρ = 10³ kg/m³)"));
  t.push_back(number<&C::fluid, &F::viscosity>(
      "fluid.viscosity", "Pa s", kNonNegative, "dynamic viscosity η",
      "sedpack choice inside the paper's range 0 … 1 Pa s"));
  t.push_back(number<&C::fluid, &F::gravity>("fluid.gravity", "m/s²", kNonNegative,
                                             "g, along −z; 0 = no gravity", "paper"));
  t.push_back(choice<&C::fluid, &F::drag_area>(
      "fluid.drag_area",
      "area the Hölzer–Sommerfeld C_D multiplies: `\"projected\"` = A_⊥ (the paper's eq. 3), "
      "`\"equivalent\"` = π r_v² (Hölzer–Sommerfeld's own reference area)",
      "paper (eq. 3)"));
  t.push_back(number<&C::fluid, &F::cell_size>(
      "fluid.cell_size", "m", kNonNegative,
      "side of the cubic cells of the Stokes grid; must divide `domain.width` into ≥ 3 cells and "
      "be at least a grain's length 2b; 0 = auto: the largest cell of at most max(2.5 d_v, 2b) "
      "that divides the width (1 cm for the paper's grains in a 10 cm box). Stokes only",
      "sedpack choice (docs/FLUID.md)"));
  t.push_back(number<&C::fluid, &F::column_height>(
      "fluid.column_height", "m", kNonNegative,
      "height of the Stokes grid (rounded up to whole cells, at least 3); 0 = `domain.height`. "
      "Grains above it count in the top layer",
      "sedpack choice"));
  t.push_back(choice<&C::fluid, &F::top>(
      "fluid.top_boundary",
      "top of the Stokes grid: `\"lid\"` = no-slip wall (closed box), `\"open\"` = p = 0 and no "
      "shear stress (fluid may flow through)",
      "sedpack choice"));
  t.push_back(choice<&C::fluid, &F::voidage>(
      "fluid.voidage",
      "voidage correction of the drag in the Stokes model: `\"none\"` = the single-grain law of "
      "docs/PHYSICS.md section 7, `\"di_felice\"` = Di Felice (1994) ε^(1−χ) with Re at "
      "ε\\|u−v\\| (hindered settling n ≈ 4.7; see docs/FLUID.md). No effect with "
      "`\"quiescent\"`",
      "paper (single-grain law; the correction is off by default, docs/FLUID.md)"));
  t.push_back(integer<&C::fluid, &F::coupling_interval>(
      "fluid.coupling_interval", "steps", 0, 1'000'000,
      "DEM steps per fluid update; 0 = adaptive (grains move ≤ 5 % of a cell, and the explicit "
      "viscous and drag-reaction terms stay inside their stability limit)",
      "sedpack choice"));
  t.push_back(number<&C::fluid, &F::solver_tolerance>(
      "fluid.solver_tolerance", "", kSolverTolerance,
      "relative residual ‖b − Ap‖/‖b‖ at which the pressure solve stops", "sedpack choice"));
  t.push_back(integer<&C::fluid, &F::solver_max_iterations>(
      "fluid.solver_max_iterations", "", 1, 1'000'000,
      "conjugate-gradient iterations before the run stops with a diagnostic (exit code 3, the "
      "last checkpoint kept)",
      "sedpack choice"));
  t.push_back(integer<&C::fluid, &F::smoothing>(
      "fluid.smoothing", "", 0, 100,
      "passes of a lateral smoothing of the grains' solid volume in the Stokes grid (each pass: "
      "v += ⅛ Σ of the 4 lateral neighbours' differences; every layer keeps its exact total); "
      "0 = none",
      "sedpack choice"));
  // [run]
  // TOML integers are signed 64-bit, so the seed range is [0, 2^63 - 1].
  t.push_back(integer<&C::run, &R::seed>(
      "run.seed", "", 0, kInt64Max, "random seed (initial fill, base layer)", "sedpack choice"));
  t.push_back(number<&C::run, &R::max_time>(
      "run.max_time", "s", kPositive,
      "simulated-time limit; the run stops here if it has not settled", "sedpack choice"));
  t.push_back(integer<&C::run, &R::max_steps>("run.max_steps", "", 0, kInt64Max,
                                              "step limit, 0 = none", "sedpack choice"));
  t.push_back(special(
      "run.time_step", "s", "`\"auto\"` or (0, inf)",
      "Δt: `\"auto\"` = t_c / `run.steps_per_collision`, or a fixed number of seconds",
      "sedpack choice (paper silent; docs/PHYSICS.md section 9)", read_time_step,
      [](const Config& c) {
        return c.run.time_step == 0.0 ? nlohmann::json("auto") : nlohmann::json(c.run.time_step);
      },
      [](const Config& c) {
        return c.run.time_step == 0.0 ? std::string("\"auto\"") : toml_double(c.run.time_step);
      }));
  t.push_back(integer<&C::run, &R::steps_per_collision>(
      "run.steps_per_collision", "", 5, kIntMax, "N in Δt = t_c / N for `\"auto\"`",
      "sedpack choice (paper silent; docs/PHYSICS.md section 9); fewer than 5 steps per contact "
      "cannot resolve a collision"));
  // More threads than any machine sedpack runs on has cores (libgomp cannot start 1e5).
  t.push_back(integer<&C::run, &R::threads>(
      "run.threads", "", 0, kMaxThreads,
      "OpenMP threads, 0 = all cores (results do not depend on it); more than the machine's "
      "cores is a warning at the start of the run",
      "sedpack choice"));
  t.push_back(number<&C::run, &R::skin>("run.skin", "r_v", kPositive,
                                        "Verlet-list skin as a fraction of r_v", "sedpack choice"));
  t.push_back(number<&C::run, &R::settle_force_ratio>(
      "run.settle_force_ratio", "", kPositive,
      "settled when every mobile grain has \\|net F\\| / buoyant weight below this …",
      "sedpack choice (docs/PHYSICS.md section 11)"));
  t.push_back(number<&C::run, &R::settle_torque_ratio>(
      "run.settle_torque_ratio", "", kPositive,
      "… and \\|net torque\\| / (buoyant weight · r_v) below this …", "sedpack choice"));
  t.push_back(number<&C::run, &R::settle_speed>("run.settle_speed", "m/s", kPositive,
                                                "… and \\|v\\| and \\|ω\\| r_v below this …",
                                                "sedpack choice"));
  t.push_back(number<&C::run, &R::settle_time>("run.settle_time", "s", kPositive,
                                               "… all at once, for this long", "sedpack choice"));
  t.push_back(number<&C::run, &R::settle_compaction>(
      "run.settle_compaction", "", kNonNegative,
      "… and, when > 0, the mean height of the mobile grains fallen by less than this fraction "
      "over the last doubling of the simulated time (docs/PHYSICS.md section 11, "
      "\"Compaction\"); 0 = off",
      "sedpack choice: a frictionless bed creeps below run.settle_speed"));
  t.push_back(number<&C::run, &R::checkpoint_interval>(
      "run.checkpoint_interval", "s (wall)", kPositive, "wall-clock time between checkpoints",
      "sedpack choice"));
  t.push_back(flag<&C::run, &R::sleep>(
      "run.sleep",
      "(experimental) sleeping: grains at rest stop being integrated and contacts between still "
      "grains keep their forces, until a force wakes them (docs/PHYSICS.md, \"Sleeping\")",
      "sedpack choice"));
  t.push_back(number<&C::run, &R::sleep_speed>(
      "run.sleep_speed", "m/s", kPositive,
      "a grain may fall asleep when \\|v\\| and \\|ω\\| r_v are below this …",
      "sedpack choice (its dashpot force, c_n v ≈ 1e-6 N, is 0.2 % of a paper grain's buoyant "
      "weight)",
      ", and ≤ `run.settle_speed` with `run.sleep`"));
  t.push_back(number<&C::run, &R::sleep_force_ratio>(
      "run.sleep_force_ratio", "", kPositive,
      "… and \\|net F\\| / buoyant weight and \\|net torque\\| / (buoyant weight · r_v) below "
      "this …",
      "sedpack choice", ", and < `run.sleep_wake_ratio` with `run.sleep`"));
  t.push_back(number<&C::run, &R::sleep_wake_ratio>(
      "run.sleep_wake_ratio", "", kPositive,
      "a grain asleep wakes when its net force or torque ratio reaches this",
      "sedpack choice: at most the static criterion's ratios, so a grain asleep is static by "
      "the stop criterion",
      ", and ≤ min(`run.settle_force_ratio`, `run.settle_torque_ratio`) with `run.sleep`"));
  t.push_back(number<&C::run, &R::sleep_time>("run.sleep_time", "s", kPositive, "… for this long",
                                              "sedpack choice"));
  t.push_back(flag<&C::run, &R::multirate>(
      "run.multirate",
      "(experimental) long steps for free grains: grains that cannot touch anything for "
      "`run.multirate_steps` steps skip them and are then advanced over the whole interval at "
      "once (docs/PHYSICS.md, \"Long steps for free grains\"); quiescent fluid only",
      "sedpack choice"));
  t.push_back(integer<&C::run, &R::multirate_steps>(
      "run.multirate_steps", "steps", 2, 100000, "the long step, in time steps", "sedpack choice"));
  // [analysis]
  t.push_back(number<&C::analysis, &AnalysisParams::slab_thickness>(
      "analysis.slab_thickness", "m", kPositive,
      "δ, thickness of the measuring slab, centred in the bed", "paper (δ = 1 cm)"));
  t.push_back(special(
      "analysis.slab", "m", "two finite numbers with z_lo < z_hi",
      "explicit slab `[z_lo, z_hi]` instead of the centred one (then `slab_thickness` is not "
      "used); omitted = centred slab",
      "sedpack choice", read_slab,
      [](const Config& c) {
        if (!c.analysis.slab) return nlohmann::json();
        return nlohmann::json{(*c.analysis.slab)[0], (*c.analysis.slab)[1]};
      },
      [](const Config& c) {
        if (!c.analysis.slab) return std::string();
        return fmt::format("[{}, {}]", toml_double((*c.analysis.slab)[0]),
                           toml_double((*c.analysis.slab)[1]));
      }));
  t.push_back(number<&C::analysis, &AnalysisParams::profile_bin>(
      "analysis.profile_bin", "m", kPositive,
      "bin height of the solid-fraction profile used to find the bed top",
      "sedpack choice (r_v / 8)"));
  t.push_back(integer<&C::analysis, &AnalysisParams::rattler_contacts>(
      "analysis.rattler_contacts", "", 0, kIntMax,
      "grains with fewer contacts than this are rattlers",
      "sedpack choice (docs/ANALYSIS.md, \"Contact number Z\")"));
  // [output]
  t.push_back(number<&C::output, &OutputParams::frame_interval>(
      "output.frame_interval", "s", kNonNegative,
      "simulated time between VTK frames; 0 = final frame only", "sedpack choice"));
  t.push_back(number<&C::output, &OutputParams::series_interval>(
      "output.series_interval", "s", kPositive, "simulated time between rows of `series.csv`",
      "sedpack choice"));
  return t;
}

// The default as docs/CONFIG.md writes it: strings and arrays in code quotes, a whole float
// without its ".0", an omitted key as "omitted".
std::string default_text(const KeySpec& k) {
  std::string v = k.toml(Config{});
  if (v.empty()) return "omitted";
  if (v.front() == '"' || v.front() == '[') return "`" + v + "`";
  if (v.size() > 2 && v.ends_with(".0")) v.resize(v.size() - 2);
  return v;
}

}  // namespace

std::string_view KeySpec::section() const {
  return std::string_view(key).substr(0, key.find('.'));
}
std::string_view KeySpec::leaf() const {
  return std::string_view(key).substr(key.find('.') + 1);
}

const std::vector<KeySpec>& key_table() {
  static const std::vector<KeySpec> table = build_table();
  return table;
}

const KeySpec* find_key(std::string_view key) {
  const auto& t = key_table();
  const auto it = std::find_if(t.begin(), t.end(), [&](const KeySpec& k) { return k.key == key; });
  return it == t.end() ? nullptr : &*it;
}

}  // namespace config_detail

const std::vector<ConfigKeyDoc>& config_key_docs() {
  static const std::vector<ConfigKeyDoc> docs = [] {
    std::vector<ConfigKeyDoc> out;
    for (const auto& k : config_detail::key_table()) {
      out.push_back(ConfigKeyDoc{k.key, k.meaning, k.unit.empty() ? "–" : k.unit,
                                 config_detail::default_text(k), k.allowed, k.source});
    }
    return out;
  }();
  return docs;
}

std::string config_keys_markdown() {
  std::string t =
      "| key | meaning | unit | default | allowed | source of the default |\n"
      "|---|---|---|---|---|---|\n";
  for (const auto& d : config_key_docs()) {
    t += fmt::format("| `{}` | {} | {} | {} | {} | {} |\n", d.key, d.meaning, d.unit,
                     d.default_value, d.allowed, d.source);
  }
  return t;
}

namespace {

// Markdown to terminal text: no code quotes, "\\|" back to "|".
std::string plain(std::string_view md) {
  std::string out;
  for (std::size_t i = 0; i < md.size(); ++i) {
    if (md[i] == '`') continue;
    if (md[i] == '\\' && i + 1 < md.size() && md[i + 1] == '|') continue;
    out += md[i];
  }
  return out;
}

}  // namespace

std::string config_keys_text(const std::vector<std::string>& keys) {
  for (const auto& k : keys) {
    if (config_detail::find_key(k) == nullptr) {
      throw ConfigError(
          fmt::format("unknown key '{}'; did you mean '{}'?", k, closest_config_key(k)));
    }
  }
  std::string t;
  for (const auto& d : config_key_docs()) {
    if (!keys.empty() && std::find(keys.begin(), keys.end(), d.key) == keys.end()) continue;
    t += fmt::format("{} = {}  [{}]  allowed: {}\n    {}\n    default: {}\n", d.key,
                     plain(d.default_value), d.unit, plain(d.allowed), plain(d.meaning),
                     plain(d.source));
  }
  return t;
}

std::string config_keys_brief() {
  std::size_t width = 0;
  for (const auto& d : config_key_docs()) width = std::max(width, d.key.size());
  std::string t;
  for (const auto& d : config_key_docs()) {
    const std::string unit = d.unit == "–" ? std::string() : fmt::format("  [{}]", d.unit);
    t += fmt::format("  {:<{}} = {}{}\n", d.key, width, plain(d.default_value), unit);
  }
  return t;
}

}  // namespace sedpack
