// Configuration parsing and validation (see config.hpp and docs/CONFIG.md).
//
// Flow of parse_config: TOML text -> toml::table (syntax errors carry line:column) -> the `--set`
// overrides are parsed into single nodes -> every file key that no override replaces is applied
// to a default Config, then every override in order -> cross-checks between keys. Each key is
// converted and range-checked by one function (apply_key), so the file, --set and apply_override
// all follow the same rules and produce the same messages.
#include "sedpack/config/config.hpp"

#include <fmt/format.h>
#include <toml++/toml.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <initializer_list>
#include <limits>
#include <map>
#include <sstream>
#include <utility>

#include "sedpack/fluid/stokes.hpp"
#include "sedpack/geometry/spheroid.hpp"
#include "sedpack/setup/size_distribution.hpp"

namespace sedpack {
namespace {

namespace fs = std::filesystem;

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr std::int64_t kInt64Max = std::numeric_limits<std::int64_t>::max();
constexpr std::int64_t kIntMax = std::numeric_limits<int>::max();
constexpr std::int64_t kMaxThreads = 1024;

// Plausibility bounds (plausibility_check; docs/CONFIG.md).
constexpr double kMinEquivalentRadius = 1e-6;  // [m]
constexpr double kMaxDiameters = 1e4;          // box sides in grain diameters
constexpr double kMaxProfileBinsOverColumn = 1e6;

constexpr std::array<std::string_view, 7> kSections = {"domain", "particles", "contact", "fluid",
                                                       "run",    "analysis",  "output"};

// Where a value came from: "config.toml:7" or "--set key=value", and the directory a relative
// CSV path in that value is resolved against.
struct Site {
  std::string where;
  fs::path base_dir;
};

[[noreturn]] void fail(const Site& site, const std::string& message) {
  throw ConfigError(fmt::format("{}: {}", site.where, message));
}

// ----------------------------------------------------------------------------------------------
// Ranges and their text ("(0, 1]", "[0, inf)")
// ----------------------------------------------------------------------------------------------

struct Interval {
  double lo;
  bool lo_closed;
  double hi;
  bool hi_closed;
};

constexpr Interval kPositive{0.0, false, kInf, false};
constexpr Interval kNonNegative{0.0, true, kInf, false};
constexpr Interval kUnitOpenClosed{0.0, false, 1.0, true};
constexpr Interval kUnitClosed{0.0, true, 1.0, true};
/// particles.aspect_ratio: prolate below 1, oblate above, the contact solver tested over it.
constexpr Interval kAspectRatio{0.0, false, 5.0, true};
/// particles.size_spread: sigma of ln r (lognormal) or the relative half-width (uniform, < 1).
constexpr Interval kSizeSpread{0.0, true, 1.0, true};
/// particles.sizes: factors of particles.equivalent_radius.
constexpr Interval kSizeFactor{0.0, false, 10.0, true};

std::string bound_text(double v) {
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  return fmt::format("{}", v);
}

std::string interval_text(const Interval& r) {
  return fmt::format("{}{}, {}{}", r.lo_closed ? '[' : '(', bound_text(r.lo), bound_text(r.hi),
                     r.hi_closed ? ']' : ')');
}

bool inside(double v, const Interval& r) {
  const bool lo_ok = r.lo_closed ? v >= r.lo : v > r.lo;
  const bool hi_ok = r.hi_closed ? v <= r.hi : v < r.hi;
  return lo_ok && hi_ok;
}

std::string int_interval_text(std::int64_t lo, std::int64_t hi) {
  if (hi == kInt64Max) return fmt::format("[{}, inf)", lo);
  return fmt::format("[{}, {}]", lo, hi);
}

// ----------------------------------------------------------------------------------------------
// Node conversion helpers
// ----------------------------------------------------------------------------------------------

std::string describe(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::string:
      return fmt::format("string \"{}\"", n.as_string()->get());
    case toml::node_type::integer:
      return fmt::format("integer {}", n.as_integer()->get());
    case toml::node_type::floating_point:
      return fmt::format("floating-point number {}", n.as_floating_point()->get());
    case toml::node_type::boolean:
      return fmt::format("boolean {}", n.as_boolean()->get());
    case toml::node_type::array:
      return "an array";
    case toml::node_type::table:
      return "a table";
    default:
      return "a date/time";
  }
}

// A number (integers accepted and converted), finite, inside `range`.
double read_number(const toml::node& n, const std::string& key, const Site& site,
                   const Interval& range, std::string_view unit) {
  double v = 0.0;
  if (const auto* d = n.as_floating_point()) {
    v = d->get();
  } else if (const auto* i = n.as_integer()) {
    v = static_cast<double>(i->get());
  } else {
    fail(site, fmt::format("{} must be a number{}, got {}", key,
                           unit.empty() ? std::string() : fmt::format(" [{}]", unit), describe(n)));
  }
  if (!std::isfinite(v)) {
    fail(site, fmt::format("{} = {} is not a finite number; allowed range {}", key, v,
                           interval_text(range)));
  }
  if (!inside(v, range)) {
    fail(site, fmt::format("{} = {} is out of range {}", key, v, interval_text(range)));
  }
  return v;
}

// An integer (a floating-point value is rejected even when it is whole), inside [lo, hi].
std::int64_t read_integer(const toml::node& n, const std::string& key, const Site& site,
                          std::int64_t lo, std::int64_t hi) {
  const auto* i = n.as_integer();
  if (i == nullptr) {
    fail(site, fmt::format("{} must be an integer, got {}", key, describe(n)));
  }
  const std::int64_t v = i->get();
  if (v < lo || v > hi) {
    fail(site, fmt::format("{} = {} is out of range {}", key, v, int_interval_text(lo, hi)));
  }
  return v;
}

bool read_bool(const toml::node& n, const std::string& key, const Site& site) {
  const auto* b = n.as_boolean();
  if (b == nullptr) fail(site, fmt::format("{} must be true or false, got {}", key, describe(n)));
  return b->get();
}

const std::string& read_string(const toml::node& n, const std::string& key, const Site& site) {
  const auto* s = n.as_string();
  if (s == nullptr) fail(site, fmt::format("{} must be a string, got {}", key, describe(n)));
  return s->get();
}

template <class E>
E read_choice(const toml::node& n, const std::string& key, const Site& site,
              std::initializer_list<std::pair<std::string_view, E>> choices) {
  std::string allowed;
  for (const auto& c : choices) {
    allowed += fmt::format("{}\"{}\"", allowed.empty() ? "" : " | ", c.first);
  }
  const auto* s = n.as_string();
  if (s == nullptr) {
    fail(site, fmt::format("{} must be one of {}, got {}", key, allowed, describe(n)));
  }
  for (const auto& c : choices) {
    if (s->get() == c.first) return c.second;
  }
  fail(site,
       fmt::format("{} = \"{}\" is not allowed; it must be one of {}", key, s->get(), allowed));
}

// ----------------------------------------------------------------------------------------------
// Enum names
// ----------------------------------------------------------------------------------------------

std::string_view base_name(BaseKind b) {
  return b == BaseKind::Floor ? "floor" : "random_layer";
}
std::string_view model_name(FluidModel m) {
  return m == FluidModel::Stokes ? "stokes" : "quiescent";
}
std::string_view drag_area_name(DragArea d) {
  return d == DragArea::Equivalent ? "equivalent" : "projected";
}
std::string_view top_name(FluidTop t) {
  return t == FluidTop::Open ? "open" : "lid";
}
std::string_view voidage_name(Voidage v) {
  return v == Voidage::DiFelice ? "di_felice" : "none";
}
std::string_view size_distribution_name(SizeDistribution d) {
  switch (d) {
    case SizeDistribution::Lognormal:
      return "lognormal";
    case SizeDistribution::Uniform:
      return "uniform";
    case SizeDistribution::Discrete:
      return "discrete";
    case SizeDistribution::Monodisperse:
      break;
  }
  return "monodisperse";
}

// An array of numbers (empty: none), each in `range`; elements are named key[i] in messages.
std::vector<double> read_number_list(const toml::node& n, const std::string& key, const Site& site,
                                     const Interval& range) {
  const auto* arr = n.as_array();
  if (arr == nullptr)
    fail(site, fmt::format("{} must be an array of numbers, got {}", key, describe(n)));
  std::vector<double> out;
  for (std::size_t k = 0; k < arr->size(); ++k) {
    out.push_back(read_number(*arr->get(k), fmt::format("{}[{}]", key, k), site, range, ""));
  }
  return out;
}

// ----------------------------------------------------------------------------------------------
// The keys
// ----------------------------------------------------------------------------------------------

// particles.initial: "random", or a CSV file that must exist. Relative paths are resolved against
// the site's base directory and stored absolute, so a checkpoint or a sweep case directory can be
// read from anywhere.
std::string resolve_initial(const toml::node& n, const std::string& key, const Site& site) {
  const std::string& text = read_string(n, key, site);
  if (text == "random") return text;
  if (text.empty()) {
    fail(site, fmt::format("{} is empty; it must be \"random\", the path of a particles.csv or "
                           "of a LAMMPS data file (.data)",
                           key));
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
                           key, text, p.string(),
                           from_set ? "the current directory" : "the config file's directory",
                           site.base_dir.string()));
  }
  return p.string();
}

void apply_key(Config& c, const std::string& key, const toml::node& n, const Site& site) {
  // [domain]
  if (key == "domain.width") {
    c.domain.width = read_number(n, key, site, kPositive, "m");
  } else if (key == "domain.height") {
    c.domain.height = read_number(n, key, site, kPositive, "m");
  } else if (key == "domain.base") {
    c.domain.base = read_choice<BaseKind>(
        n, key, site, {{"random_layer", BaseKind::RandomLayer}, {"floor", BaseKind::Floor}});
    // [particles]
  } else if (key == "particles.count") {
    c.particles.count = read_integer(n, key, site, 0, kInt64Max);
  } else if (key == "particles.equivalent_radius") {
    c.particles.equivalent_radius = read_number(n, key, site, kPositive, "m");
  } else if (key == "particles.aspect_ratio") {
    c.particles.aspect_ratio = read_number(n, key, site, kAspectRatio, "");
  } else if (key == "particles.density") {
    c.particles.density = read_number(n, key, site, kPositive, "kg/m^3");
  } else if (key == "particles.initial") {
    c.particles.initial = resolve_initial(n, key, site);
  } else if (key == "particles.size_distribution") {
    c.particles.size_distribution =
        read_choice<SizeDistribution>(n, key, site,
                                      {{"monodisperse", SizeDistribution::Monodisperse},
                                       {"lognormal", SizeDistribution::Lognormal},
                                       {"uniform", SizeDistribution::Uniform},
                                       {"discrete", SizeDistribution::Discrete}});
  } else if (key == "particles.size_spread") {
    c.particles.size_spread = read_number(n, key, site, kSizeSpread, "");
  } else if (key == "particles.sizes") {
    c.particles.sizes = read_number_list(n, key, site, kSizeFactor);
  } else if (key == "particles.size_fractions") {
    c.particles.size_fractions = read_number_list(n, key, site, kUnitOpenClosed);
  } else if (key == "particles.mixture_fraction") {
    c.particles.mixture_fraction = read_number(n, key, site, kUnitClosed, "");
  } else if (key == "particles.mixture_aspect_ratio") {
    c.particles.mixture_aspect_ratio = read_number(n, key, site, kAspectRatio, "");
    // [contact]
  } else if (key == "contact.normal_stiffness") {
    c.contact.normal_stiffness = read_number(n, key, site, kPositive, "N/m");
  } else if (key == "contact.restitution") {
    c.contact.restitution = read_number(n, key, site, kUnitOpenClosed, "");
  } else if (key == "contact.friction") {
    c.contact.friction = read_number(n, key, site, kNonNegative, "");
  } else if (key == "contact.tangential_stiffness_ratio") {
    c.contact.tangential_stiffness_ratio = read_number(n, key, site, kNonNegative, "");
    // [fluid]
  } else if (key == "fluid.model") {
    c.fluid.model = read_choice<FluidModel>(
        n, key, site, {{"quiescent", FluidModel::Quiescent}, {"stokes", FluidModel::Stokes}});
  } else if (key == "fluid.density") {
    c.fluid.density = read_number(n, key, site, kNonNegative, "kg/m^3");
  } else if (key == "fluid.viscosity") {
    c.fluid.viscosity = read_number(n, key, site, kNonNegative, "Pa s");
  } else if (key == "fluid.gravity") {
    c.fluid.gravity = read_number(n, key, site, kNonNegative, "m/s^2");
  } else if (key == "fluid.drag_area") {
    c.fluid.drag_area = read_choice<DragArea>(
        n, key, site, {{"projected", DragArea::Projected}, {"equivalent", DragArea::Equivalent}});
  } else if (key == "fluid.cell_size") {
    c.fluid.cell_size = read_number(n, key, site, kNonNegative, "m");
  } else if (key == "fluid.column_height") {
    c.fluid.column_height = read_number(n, key, site, kNonNegative, "m");
  } else if (key == "fluid.top_boundary") {
    c.fluid.top =
        read_choice<FluidTop>(n, key, site, {{"lid", FluidTop::Lid}, {"open", FluidTop::Open}});
  } else if (key == "fluid.voidage") {
    c.fluid.voidage = read_choice<Voidage>(
        n, key, site, {{"none", Voidage::None}, {"di_felice", Voidage::DiFelice}});
  } else if (key == "fluid.coupling_interval") {
    c.fluid.coupling_interval = read_integer(n, key, site, 0, 1'000'000);
  } else if (key == "fluid.solver_tolerance") {
    c.fluid.solver_tolerance = read_number(n, key, site, Interval{0.0, false, 1e-2, true}, "");
  } else if (key == "fluid.solver_max_iterations") {
    c.fluid.solver_max_iterations = read_integer(n, key, site, 1, 1'000'000);
  } else if (key == "fluid.smoothing") {
    c.fluid.smoothing = read_integer(n, key, site, 0, 100);
    // [run]
  } else if (key == "run.seed") {
    // TOML integers are signed 64-bit, so the seed range is [0, 2^63 - 1].
    c.run.seed = static_cast<std::uint64_t>(read_integer(n, key, site, 0, kInt64Max));
  } else if (key == "run.max_time") {
    c.run.max_time = read_number(n, key, site, kPositive, "s");
  } else if (key == "run.max_steps") {
    c.run.max_steps = read_integer(n, key, site, 0, kInt64Max);
  } else if (key == "run.time_step") {
    if (const auto* s = n.as_string()) {
      if (s->get() != "auto") {
        fail(site, fmt::format("{} = \"{}\" is not allowed; it must be \"auto\" or a number of "
                               "seconds in (0, inf)",
                               key, s->get()));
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
                               key));
      }
      c.run.time_step = read_number(n, key, site, kPositive, "s");
    } else {
      fail(site, fmt::format("{} must be \"auto\" or a number of seconds in (0, inf), got {}", key,
                             describe(n)));
    }
  } else if (key == "run.steps_per_collision") {
    c.run.steps_per_collision = static_cast<int>(read_integer(n, key, site, 5, kIntMax));
  } else if (key == "run.threads") {
    // More threads than any machine sedpack runs on has cores (libgomp cannot start 1e5).
    c.run.threads = static_cast<int>(read_integer(n, key, site, 0, kMaxThreads));
  } else if (key == "run.skin") {
    c.run.skin = read_number(n, key, site, kPositive, "fraction of r_v");
  } else if (key == "run.settle_force_ratio") {
    c.run.settle_force_ratio = read_number(n, key, site, kPositive, "");
  } else if (key == "run.settle_torque_ratio") {
    c.run.settle_torque_ratio = read_number(n, key, site, kPositive, "");
  } else if (key == "run.settle_speed") {
    c.run.settle_speed = read_number(n, key, site, kPositive, "m/s");
  } else if (key == "run.settle_time") {
    c.run.settle_time = read_number(n, key, site, kPositive, "s");
  } else if (key == "run.checkpoint_interval") {
    c.run.checkpoint_interval = read_number(n, key, site, kPositive, "s of wall time");
  } else if (key == "run.sleep") {
    c.run.sleep = read_bool(n, key, site);
  } else if (key == "run.sleep_speed") {
    c.run.sleep_speed = read_number(n, key, site, kPositive, "m/s");
  } else if (key == "run.sleep_force_ratio") {
    c.run.sleep_force_ratio = read_number(n, key, site, kPositive, "");
  } else if (key == "run.sleep_wake_ratio") {
    c.run.sleep_wake_ratio = read_number(n, key, site, kPositive, "");
  } else if (key == "run.sleep_time") {
    c.run.sleep_time = read_number(n, key, site, kPositive, "s");
  } else if (key == "run.multirate") {
    c.run.multirate = read_bool(n, key, site);
  } else if (key == "run.multirate_steps") {
    c.run.multirate_steps = read_integer(n, key, site, 2, 100000);
    // [analysis]
  } else if (key == "analysis.slab_thickness") {
    c.analysis.slab_thickness = read_number(n, key, site, kPositive, "m");
  } else if (key == "analysis.slab") {
    // "auto" (only useful from --set, to undo an explicit slab) or [z_lo, z_hi] with z_lo < z_hi.
    if (const auto* s = n.as_string(); s != nullptr && s->get() == "auto") {
      c.analysis.slab.reset();
      return;
    }
    const auto* arr = n.as_array();
    if (arr == nullptr || arr->size() != 2) {
      fail(site, fmt::format("{} must be an array of two numbers [z_lo, z_hi] in m, got {}{}", key,
                             describe(n),
                             arr != nullptr ? fmt::format(" of {} elements", arr->size()) : ""));
    }
    const Interval any{-kInf, false, kInf, false};
    const double lo = read_number(*arr->get(0), key + "[0]", site, any, "m");
    const double hi = read_number(*arr->get(1), key + "[1]", site, any, "m");
    if (!(lo < hi)) {
      fail(site, fmt::format("{} = [{}, {}] is not allowed: it must be [z_lo, z_hi] with "
                             "z_lo < z_hi",
                             key, lo, hi));
    }
    c.analysis.slab = std::array<double, 2>{lo, hi};
  } else if (key == "analysis.profile_bin") {
    c.analysis.profile_bin = read_number(n, key, site, kPositive, "m");
  } else if (key == "analysis.rattler_contacts") {
    c.analysis.rattler_contacts = static_cast<int>(read_integer(n, key, site, 0, kIntMax));
    // [output]
  } else if (key == "output.frame_interval") {
    c.output.frame_interval = read_number(n, key, site, kNonNegative, "s");
  } else if (key == "output.series_interval") {
    c.output.series_interval = read_number(n, key, site, kPositive, "s");
  } else {
    // config_keys() and this function list the same keys; reaching here is a programming error.
    throw std::logic_error("sedpack config: key " + key + " has no parser");
  }
}

bool is_key(std::string_view key) {
  const auto& keys = config_keys();
  return std::find(keys.begin(), keys.end(), key) != keys.end();
}

// ----------------------------------------------------------------------------------------------
// "Did you mean" suggestions
// ----------------------------------------------------------------------------------------------

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diag = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      const std::size_t cost = a[i - 1] == b[j - 1] ? 0 : 1;
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + cost});
      diag = up;
    }
  }
  return row[b.size()];
}

std::string_view leaf_of(std::string_view key) {
  return key.substr(key.find('.') + 1);
}
std::string_view section_of(std::string_view key) {
  return key.substr(0, key.find('.'));
}

// Names researchers type for the keys: the paper's symbols and other codes' names.
constexpr std::array<std::pair<std::string_view, std::string_view>, 22> kKeyAliases = {{
    {"eta", "fluid.viscosity"},
    {"mu_f", "fluid.viscosity"},
    {"mu", "contact.friction"},
    {"mu_s", "contact.friction"},
    {"alpha", "particles.aspect_ratio"},
    {"aspect", "particles.aspect_ratio"},
    {"e", "contact.restitution"},
    {"cor", "contact.restitution"},
    {"kn", "contact.normal_stiffness"},
    {"k_n", "contact.normal_stiffness"},
    {"stiffness", "contact.normal_stiffness"},
    {"kt", "contact.tangential_stiffness_ratio"},
    {"dt", "run.time_step"},
    {"timestep", "run.time_step"},
    {"r", "particles.equivalent_radius"},
    {"rv", "particles.equivalent_radius"},
    {"radius", "particles.equivalent_radius"},
    {"n", "particles.count"},
    {"number", "particles.count"},
    {"g", "fluid.gravity"},
    {"nthreads", "run.threads"},
    {"box", "domain.width"},
}};

// The valid key closest to `key` ("section.leaf" or a bare leaf), in this order: a known alias
// of the leaf (eta -> fluid.viscosity; rho -> the section's density); a key of the same section
// (then of any section) whose leaf starts with the given one (particles.aspect ->
// particles.aspect_ratio); else the smallest edit distance, where a leaf that exists in another
// section scores 1.
std::string closest_key(std::string_view key) {
  const bool dotted = key.find('.') != std::string_view::npos;
  const std::string_view leaf = dotted ? leaf_of(key) : key;
  const std::string_view section = dotted ? section_of(key) : std::string_view();
  std::string lower(leaf);
  for (char& ch : lower) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  if (lower == "rho" || lower == "rho_p" || lower == "rho_f") {
    const std::string sec = lower == "rho_f"   ? "fluid"
                            : lower == "rho_p" ? "particles"
                                               : std::string(section);
    if (is_key(sec + ".density")) return sec + ".density";
    return "particles.density";
  }
  for (const auto& [alias, target] : kKeyAliases) {
    if (lower == alias) return std::string(target);
  }
  if (leaf.size() >= 3) {
    for (const bool same_section : {true, false}) {
      for (const auto& k : config_keys()) {
        if (same_section && dotted && section_of(k) != section) continue;
        if (leaf_of(k).rfind(leaf, 0) == 0) return k;
      }
    }
  }
  std::string best;
  std::size_t best_score = std::numeric_limits<std::size_t>::max();
  for (const auto& k : config_keys()) {
    std::size_t score = edit_distance(leaf, leaf_of(k)) + (section_of(k) == section ? 0 : 1);
    if (dotted) score = std::min(score, edit_distance(key, k));
    if (score < best_score) {
      best_score = score;
      best = k;
    }
  }
  return best;
}

std::string closest_section(std::string_view name) {
  std::string best;
  std::size_t best_score = std::numeric_limits<std::size_t>::max();
  for (const auto& s : kSections) {
    const std::size_t score = edit_distance(name, s);
    if (score < best_score) {
      best_score = score;
      best = s;
    }
  }
  return best;
}

std::string sections_list() {
  std::string out;
  for (const auto& s : kSections) out += fmt::format("{}[{}]", out.empty() ? "" : " ", s);
  return out;
}

// ----------------------------------------------------------------------------------------------
// Overrides
// ----------------------------------------------------------------------------------------------

std::string trim(std::string_view s) {
  const auto first = s.find_first_not_of(" \t\r\n");
  if (first == std::string_view::npos) return {};
  const auto last = s.find_last_not_of(" \t\r\n");
  return std::string(s.substr(first, last - first + 1));
}

struct Override {
  std::string key;
  toml::table holder;  // holds the value as its only entry, "v"
  Site site;
  [[nodiscard]] const toml::node& value() const { return *holder.get("v"); }
};

// "key=value": the value is parsed as a TOML value; anything that is not exactly one valid TOML
// value (a bare word such as stokes or data/two.csv) is taken as a string. Relative paths in an
// override are resolved against the current working directory (where the command was typed).
Override parse_override(const std::string& key_equals_value) {
  const auto eq = key_equals_value.find('=');
  if (eq == std::string::npos) {
    throw ConfigError(fmt::format(
        "--set {}: expected key=value with a dotted key, e.g. --set fluid.viscosity=0.5",
        key_equals_value));
  }
  Override o;
  o.key = trim(std::string_view(key_equals_value).substr(0, eq));
  const std::string value = trim(std::string_view(key_equals_value).substr(eq + 1));
  o.site = Site{fmt::format("--set {}", key_equals_value), fs::current_path()};
  if (!is_key(o.key)) {
    throw ConfigError(fmt::format("{}: unknown key '{}'; did you mean '{}'?", o.site.where, o.key,
                                  closest_key(o.key)));
  }
  bool parsed = false;
  try {
    const std::string doc = "v = " + value;
    o.holder = toml::parse(std::string_view(doc), std::string_view("--set"));
    parsed = o.holder.size() == 1 && o.holder.contains("v");
  } catch (const toml::parse_error&) {
    parsed = false;
  }
  if (!parsed) {
    o.holder = toml::table{};
    o.holder.insert("v", value);
  }
  return o;
}

// ----------------------------------------------------------------------------------------------
// Cross-checks between keys
// ----------------------------------------------------------------------------------------------

// Unit slips and values that pass their key's range but make no sense together (docs/CONFIG.md,
// "Plausibility checks"). Each refusal says which keys disagree and by how much.
void plausibility_check(const Config& c, const Spheroid& shape, const Site& site) {
  const double rv = c.particles.equivalent_radius;
  const double d = 2.0 * rv;
  // Grains below a micrometre are outside the model (Brownian motion and surface forces, which
  // it does not have, dominate there); and a cell grid over a box of more than 1e4 grain
  // diameters is no packing study (a unit slip, metres for centimetres).
  if (rv < kMinEquivalentRadius) {
    fail(site, fmt::format("particles.equivalent_radius = {} m is below {} m: grains that small "
                           "are outside the model (Brownian motion and surface forces dominate); "
                           "is it in metres?",
                           rv, kMinEquivalentRadius));
  }
  for (const auto& [key, v] : {std::pair<const char*, double>{"domain.width", c.domain.width},
                               {"domain.height", c.domain.height},
                               {"fluid.column_height", c.fluid.column_height}}) {
    if (v > kMaxDiameters * d) {
      fail(site, fmt::format("{} = {} m is more than {:g} grain diameters (2 * "
                             "particles.equivalent_radius = {} m): is it in metres?",
                             key, v, kMaxDiameters, d));
    }
  }
  const bool random = c.particles.initial == "random";
  const double column = std::max(c.domain.height, c.fluid.column_height);
  const double area = c.domain.width * c.domain.width;
  // The base layer is a saturated random layer: about one grain per footprint, at most
  // area / (pi r^2), r the smallest semi-axis (every prolate grain upright, every oblate one on
  // its edge: an upper bound).
  if (random && c.domain.base == BaseKind::RandomLayer) {
    const double n_base = area / (kPi * shape.inscribed_radius() * shape.inscribed_radius());
    const double limit = std::max(100.0 * static_cast<double>(c.particles.count), 1e5);
    if (n_base > limit) {
      fail(site, fmt::format("domain.width = {} m needs a base layer of up to {:.3g} fixed grains "
                             "under particles.count = {} mobile ones (refused above {:.3g}): is "
                             "domain.width in metres?",
                             c.domain.width, n_base, c.particles.count, limit));
    }
  }
  // Contacts: the head-on overlap of two grains meeting at the fastest speed they can reach
  // (free fall over the column, capped by the Stokes terminal speed of the equivalent sphere in
  // a viscous fluid) is v sqrt(m* / k_n), m* = m / 2; above the minor semi-axis a the grains
  // pass through each other. And a grain resting under its own buoyant weight alone should not
  // sink more than 5 % of a into its support.
  const double m = c.particles.density * shape.volume();
  const double g_eff = c.fluid.gravity * std::abs(1.0 - c.fluid.density / c.particles.density);
  const double k = c.contact.normal_stiffness;
  double v = std::sqrt(2.0 * g_eff * column);
  if (c.fluid.viscosity > 0.0) {
    v = std::min(v, std::abs(c.particles.density - c.fluid.density) * c.fluid.gravity * d * d /
                        (18.0 * c.fluid.viscosity));
  }
  const double impact = v * std::sqrt(0.5 * m / k);
  const double minor = shape.inscribed_radius();
  const char* minor_name = shape.is_oblate() ? "b" : "a";
  if (impact > minor) {
    fail(site, fmt::format("grains would meet at up to {:.3g} m/s (fluid.gravity = {} m/s^2 over "
                           "the {} m column) and overlap by {:.3g} m, more than their minor "
                           "semi-axis {} = {:.3g} m: lower fluid.gravity or raise "
                           "contact.normal_stiffness",
                           v, c.fluid.gravity, column, impact, minor_name, minor));
  }
  const double sag = m * g_eff / k;
  if (sag > 0.05 * minor) {
    fail(site, fmt::format("a grain's buoyant weight alone would press it {:.3g} m into its "
                           "support, more than 5 % of {} = {:.3g} m: contact.normal_stiffness = {} "
                           "N/m is too soft for fluid.gravity = {} m/s^2",
                           sag, minor_name, minor, k, c.fluid.gravity));
  }
  // Analysis: the profile's bins over the column, and a slab inside it.
  if (column / c.analysis.profile_bin > kMaxProfileBinsOverColumn) {
    fail(site, fmt::format("analysis.profile_bin = {} m would cut the {} m column into more than "
                           "{:g} bins: is it in metres?",
                           c.analysis.profile_bin, column, kMaxProfileBinsOverColumn));
  }
  if (c.analysis.slab && random) {
    const auto [lo, hi] = *c.analysis.slab;
    if (hi <= 0.0 || lo >= column) {
      fail(site, fmt::format("analysis.slab = [{}, {}] m lies outside the column [0, {}] m: is it "
                             "in metres?",
                             lo, hi, column));
    }
  }
  if (c.analysis.slab_thickness > column) {
    fail(site, fmt::format("analysis.slab_thickness = {} m is thicker than the {} m column: is it "
                           "in metres?",
                           c.analysis.slab_thickness, column));
  }
}

void check_size_distribution(const ParticleParams& p, const Site& site) {
  const std::string_view name = size_distribution_name(p.size_distribution);
  const bool discrete = p.size_distribution == SizeDistribution::Discrete;
  const bool spread = p.size_distribution == SizeDistribution::Lognormal ||
                      p.size_distribution == SizeDistribution::Uniform;
  if (!spread && p.size_spread != 0.0) {
    fail(site, fmt::format("particles.size_spread = {} has no effect with "
                           "particles.size_distribution = \"{}\" (it is for \"lognormal\" and "
                           "\"uniform\")",
                           p.size_spread, name));
  }
  if (p.size_distribution == SizeDistribution::Uniform && !(p.size_spread < 1.0)) {
    fail(site, fmt::format("particles.size_spread = {} is not allowed with "
                           "particles.size_distribution = \"uniform\": radii run over [1 - s, "
                           "1 + s] times particles.equivalent_radius, so s must be below 1",
                           p.size_spread));
  }
  if (p.mixture_fraction == 0.0 && p.mixture_aspect_ratio != 1.0) {
    fail(site, fmt::format("particles.mixture_aspect_ratio = {} has no effect with "
                           "particles.mixture_fraction = 0 (set the number fraction of the "
                           "second shape)",
                           p.mixture_aspect_ratio));
  }
  if (!discrete && (!p.sizes.empty() || !p.size_fractions.empty())) {
    fail(site, fmt::format("particles.sizes and particles.size_fractions have no effect with "
                           "particles.size_distribution = \"{}\" (they are for \"discrete\")",
                           name));
  }
  if (discrete) {
    if (p.sizes.empty() || p.sizes.size() != p.size_fractions.size()) {
      fail(site, fmt::format("particles.size_distribution = \"discrete\" needs particles.sizes "
                             "and particles.size_fractions of the same, non-zero length (got {} "
                             "and {})",
                             p.sizes.size(), p.size_fractions.size()));
    }
    double sum = 0.0;
    for (const double f : p.size_fractions) sum += f;
    if (!(std::fabs(sum - 1.0) <= 1e-6)) {
      fail(site, fmt::format("particles.size_fractions add up to {}, not 1 (they are number "
                             "fractions)",
                             sum));
    }
  }
}

void cross_check(const Config& c, const Site& site) {
  check_size_distribution(c.particles, site);
  // The largest grain the fill can hold (the reference grain when monodisperse): it sets the
  // periodic width, the fill height and the contact plausibility checks below.
  const Spheroid shape = largest_grain(c.particles);
  // The long semi-axis: b = r_v alpha^(-2/3) for a prolate grain, a = r_v alpha^(1/3) for an
  // oblate one.
  const double b = shape.bounding_radius();
  const char* b_name = shape.is_oblate() ? "a" : "b";
  // r_v, or the largest factor times r_v for a size distribution (its largest grain).
  const double f_max = size_range(c.particles).hi;
  const std::string b_formula = fmt::format("{}{}", f_max == 1.0 ? "" : fmt::format("{} * ", f_max),
                                            shape.is_oblate() ? "alpha^(1/3)" : "alpha^(-2/3)");
  // With periodic x and y a grain of long semi-axis b reaches 2b across; two copies of one grain
  // a width w apart cannot touch when w >= 2 * (2b). The neighbour search also assumes it.
  if (c.domain.width < 4.0 * b) {
    fail(site, fmt::format("domain.width = {} is too small: it must be at least 2 * (2 * {}) = {} "
                           "m so that a grain cannot touch its own periodic image ({} = r_v * "
                           "{} = {} m for particles.equivalent_radius = {} and "
                           "particles.aspect_ratio = {})",
                           c.domain.width, b_name, 4.0 * b, b_name, b_formula, b,
                           c.particles.equivalent_radius, c.particles.aspect_ratio));
  }
  if (c.fluid.model == FluidModel::Stokes) {
    if (!(c.fluid.density > 0.0) || !(c.fluid.viscosity > 0.0)) {
      fail(site, fmt::format("fluid.model = \"stokes\" needs a fluid: fluid.density = {} and "
                             "fluid.viscosity = {} must both be > 0",
                             c.fluid.density, c.fluid.viscosity));
    }
    StokesGrid grid;
    const std::string err = resolve_stokes_grid(c, grid);
    if (!err.empty()) fail(site, err);
  }
  // A random fill places grains at random orientations inside the fill region, so at least one
  // grain of any orientation (height 2b, b the long semi-axis) must fit.
  if (c.particles.initial == "random" && c.particles.count > 0 && c.domain.height < 2.0 * b) {
    fail(site,
         fmt::format("domain.height = {} is too small: a random fill needs at least 2 * {} = {} m "
                     "({} = r_v * {} = {} m)",
                     c.domain.height, b_name, 2.0 * b, b_name, b_formula, b));
  }
  // A grain asleep must be static by the stop criterion (docs/PHYSICS.md, "Sleeping"): it falls
  // asleep below sleep_force_ratio, wakes at sleep_wake_ratio, and both must stay below the
  // static criterion's force and torque ratios; its speed is zero while it sleeps.
  if (c.run.sleep) {
    const double settle = std::min(c.run.settle_force_ratio, c.run.settle_torque_ratio);
    if (!(c.run.sleep_force_ratio < c.run.sleep_wake_ratio) ||
        !(c.run.sleep_wake_ratio <= settle)) {
      fail(site, fmt::format("run.sleep_force_ratio = {} and run.sleep_wake_ratio = {} must "
                             "satisfy sleep_force_ratio < sleep_wake_ratio <= min("
                             "run.settle_force_ratio, run.settle_torque_ratio) = {}, so that a "
                             "grain asleep is static by the stop criterion",
                             c.run.sleep_force_ratio, c.run.sleep_wake_ratio, settle));
    }
    if (!(c.run.sleep_speed <= c.run.settle_speed)) {
      fail(site, fmt::format("run.sleep_speed = {} m/s must be at most run.settle_speed = {} m/s",
                             c.run.sleep_speed, c.run.settle_speed));
    }
  }
  if (c.run.multirate && c.fluid.model != FluidModel::Quiescent) {
    fail(site,
         "run.multirate = true needs fluid.model = \"quiescent\" (a grain on a long step "
         "does not exchange momentum with the coupled fluid every step)");
  }
  plausibility_check(c, shape, site);
}

// Site for a cross-check message: where the first of `keys` was set, else the source as a whole.
Site site_for(const std::map<std::string, Site>& sites, std::initializer_list<const char*> keys,
              const Site& fallback) {
  for (const char* k : keys) {
    if (auto it = sites.find(k); it != sites.end()) return it->second;
  }
  return fallback;
}

// ----------------------------------------------------------------------------------------------
// TOML writing
// ----------------------------------------------------------------------------------------------

// Shortest text that reads back to the same double; always a TOML float (never an integer).
std::string toml_double(double v) {
  std::string s = fmt::format("{}", v);
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}

std::string toml_string(std::string_view s) {
  std::string out = "\"";
  for (const char ch : s) {
    const auto u = static_cast<unsigned char>(ch);
    if (ch == '"') {
      out += "\\\"";
    } else if (ch == '\\') {
      out += "\\\\";
    } else if (u < 0x20 || u == 0x7f) {
      out += fmt::format("\\u{:04X}", static_cast<unsigned>(u));
    } else {
      out += ch;
    }
  }
  out += '"';
  return out;
}

}  // namespace

// ------------------------------------------------------------------------------------------------
// Public API
// ------------------------------------------------------------------------------------------------

const std::vector<std::string>& config_keys() {
  static const std::vector<std::string> keys = {
      "domain.width",
      "domain.height",
      "domain.base",
      "particles.count",
      "particles.equivalent_radius",
      "particles.aspect_ratio",
      "particles.density",
      "particles.initial",
      "particles.size_distribution",
      "particles.size_spread",
      "particles.sizes",
      "particles.size_fractions",
      "particles.mixture_fraction",
      "particles.mixture_aspect_ratio",
      "contact.normal_stiffness",
      "contact.restitution",
      "contact.friction",
      "contact.tangential_stiffness_ratio",
      "fluid.model",
      "fluid.density",
      "fluid.viscosity",
      "fluid.gravity",
      "fluid.drag_area",
      "fluid.cell_size",
      "fluid.column_height",
      "fluid.top_boundary",
      "fluid.voidage",
      "fluid.coupling_interval",
      "fluid.solver_tolerance",
      "fluid.solver_max_iterations",
      "fluid.smoothing",
      "run.seed",
      "run.max_time",
      "run.max_steps",
      "run.time_step",
      "run.steps_per_collision",
      "run.threads",
      "run.skin",
      "run.settle_force_ratio",
      "run.settle_torque_ratio",
      "run.settle_speed",
      "run.settle_time",
      "run.checkpoint_interval",
      "run.sleep",
      "run.sleep_speed",
      "run.sleep_force_ratio",
      "run.sleep_wake_ratio",
      "run.sleep_time",
      "run.multirate",
      "run.multirate_steps",
      "analysis.slab_thickness",
      "analysis.slab",
      "analysis.profile_bin",
      "analysis.rattler_contacts",
      "output.frame_interval",
      "output.series_interval",
  };
  return keys;
}

Config parse_config(std::string_view toml_text, const std::string& source_name,
                    const fs::path& base_dir, const std::vector<std::string>& overrides) {
  const fs::path base = base_dir.empty() ? fs::current_path() : fs::absolute(base_dir);

  toml::table root;
  try {
    root = toml::parse(toml_text, std::string_view(source_name));
  } catch (const toml::parse_error& e) {
    throw ConfigError(fmt::format("{}:{}:{}: TOML syntax error: {}", source_name,
                                  e.source().begin.line, e.source().begin.column, e.description()));
  }

  // Overrides first: a bad --set is reported even when the file is fine, and a file value that an
  // override replaces is never read.
  std::vector<Override> parsed_overrides;
  parsed_overrides.reserve(overrides.size());
  std::map<std::string, std::size_t> overridden;
  for (const auto& kv : overrides) {
    parsed_overrides.push_back(parse_override(kv));
    overridden[parsed_overrides.back().key] = parsed_overrides.size() - 1;
  }

  auto file_site = [&](const toml::node& n) {
    const auto line = n.source().begin.line;
    return Site{line > 0 ? fmt::format("{}:{}", source_name, line) : source_name, base};
  };

  Config config;
  std::map<std::string, Site> sites;  // where each key's value came from
  for (const auto& [section_key, section_node] : root) {
    const std::string section(section_key.str());
    const bool known = std::find(kSections.begin(), kSections.end(), section) != kSections.end();
    if (!known) {
      if (section_node.is_table()) {
        fail(file_site(section_node),
             fmt::format("unknown section [{}]; did you mean [{}]? (valid sections: {})", section,
                         closest_section(section), sections_list()));
      }
      fail(file_site(section_node),
           fmt::format("unknown key '{}' outside any section; did you mean '{}'?", section,
                       closest_key(section)));
    }
    const auto* table = section_node.as_table();
    if (table == nullptr) {
      fail(file_site(section_node), fmt::format("'{}' must be the section [{}], got {}", section,
                                                section, describe(section_node)));
    }
    for (const auto& [leaf, node] : *table) {
      const std::string key = section + "." + std::string(leaf.str());
      const Site site = file_site(node);
      if (!is_key(key)) {
        fail(site, fmt::format("unknown key '{}'; did you mean '{}'?", key, closest_key(key)));
      }
      if (overridden.count(key) != 0) continue;
      apply_key(config, key, node, site);
      sites[key] = site;
    }
  }
  for (const auto& o : parsed_overrides) {
    apply_key(config, o.key, o.value(), o.site);
    sites[o.key] = o.site;
  }

  cross_check(config, site_for(sites, {"domain.width"}, Site{source_name, base}));
  return config;
}

Config load_config(const fs::path& file, const std::vector<std::string>& overrides) {
  std::error_code ec;
  if (!fs::exists(file, ec)) {
    throw ConfigError(fmt::format("config file {} does not exist", file.string()));
  }
  if (!fs::is_regular_file(file, ec)) {
    throw ConfigError(fmt::format("config file {} is not a regular file", file.string()));
  }
  std::ifstream in(file, std::ios::binary);
  if (!in) throw ConfigError(fmt::format("config file {} cannot be read", file.string()));
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw ConfigError(fmt::format("config file {} cannot be read", file.string()));
  return parse_config(text.str(), file.string(), fs::absolute(file).parent_path(), overrides);
}

void apply_override(Config& config, const std::string& key_equals_value) {
  const Override o = parse_override(key_equals_value);
  Config updated = config;
  apply_key(updated, o.key, o.value(), o.site);
  cross_check(updated, o.site);
  config = std::move(updated);
}

nlohmann::json config_to_json(const Config& c) {
  nlohmann::json j;
  j["domain"] = {
      {"width", c.domain.width}, {"height", c.domain.height}, {"base", base_name(c.domain.base)}};
  j["particles"] = {{"count", c.particles.count},
                    {"equivalent_radius", c.particles.equivalent_radius},
                    {"aspect_ratio", c.particles.aspect_ratio},
                    {"density", c.particles.density},
                    {"initial", c.particles.initial},
                    {"size_distribution", size_distribution_name(c.particles.size_distribution)},
                    {"size_spread", c.particles.size_spread},
                    {"sizes", c.particles.sizes},
                    {"size_fractions", c.particles.size_fractions},
                    {"mixture_fraction", c.particles.mixture_fraction},
                    {"mixture_aspect_ratio", c.particles.mixture_aspect_ratio}};
  j["contact"] = {{"normal_stiffness", c.contact.normal_stiffness},
                  {"restitution", c.contact.restitution},
                  {"friction", c.contact.friction},
                  {"tangential_stiffness_ratio", c.contact.tangential_stiffness_ratio}};
  j["fluid"] = {{"model", model_name(c.fluid.model)},
                {"density", c.fluid.density},
                {"viscosity", c.fluid.viscosity},
                {"gravity", c.fluid.gravity},
                {"drag_area", drag_area_name(c.fluid.drag_area)},
                {"cell_size", c.fluid.cell_size},
                {"column_height", c.fluid.column_height},
                {"top_boundary", top_name(c.fluid.top)},
                {"voidage", voidage_name(c.fluid.voidage)},
                {"coupling_interval", c.fluid.coupling_interval},
                {"solver_tolerance", c.fluid.solver_tolerance},
                {"solver_max_iterations", c.fluid.solver_max_iterations},
                {"smoothing", c.fluid.smoothing}};
  nlohmann::json run = {{"seed", c.run.seed},
                        {"max_time", c.run.max_time},
                        {"max_steps", c.run.max_steps},
                        {"steps_per_collision", c.run.steps_per_collision},
                        {"threads", c.run.threads},
                        {"skin", c.run.skin},
                        {"settle_force_ratio", c.run.settle_force_ratio},
                        {"settle_torque_ratio", c.run.settle_torque_ratio},
                        {"settle_speed", c.run.settle_speed},
                        {"settle_time", c.run.settle_time},
                        {"checkpoint_interval", c.run.checkpoint_interval},
                        {"sleep", c.run.sleep},
                        {"sleep_speed", c.run.sleep_speed},
                        {"sleep_force_ratio", c.run.sleep_force_ratio},
                        {"sleep_wake_ratio", c.run.sleep_wake_ratio},
                        {"sleep_time", c.run.sleep_time},
                        {"multirate", c.run.multirate},
                        {"multirate_steps", c.run.multirate_steps}};
  if (c.run.time_step == 0.0) {
    run["time_step"] = "auto";
  } else {
    run["time_step"] = c.run.time_step;
  }
  j["run"] = std::move(run);
  nlohmann::json analysis = {{"slab_thickness", c.analysis.slab_thickness},
                             {"profile_bin", c.analysis.profile_bin},
                             {"rattler_contacts", c.analysis.rattler_contacts}};
  if (c.analysis.slab) analysis["slab"] = {(*c.analysis.slab)[0], (*c.analysis.slab)[1]};
  j["analysis"] = std::move(analysis);
  j["output"] = {{"frame_interval", c.output.frame_interval},
                 {"series_interval", c.output.series_interval}};
  return j;
}

std::string config_to_toml(const Config& c) {
  if (c.run.seed > static_cast<std::uint64_t>(kInt64Max)) {
    // TOML integers are signed 64-bit; parsing can never produce such a seed.
    throw ConfigError(fmt::format("run.seed = {} cannot be written to TOML (largest is {})",
                                  c.run.seed, kInt64Max));
  }
  std::string t;
  auto line = [&t](std::string_view key, const std::string& value) {
    t += fmt::format("{} = {}\n", key, value);
  };
  auto num = [](double v) { return toml_double(v); };
  t += "# sedpack configuration, every key resolved (written by sedpack)\n\n[domain]\n";
  line("width", num(c.domain.width));
  line("height", num(c.domain.height));
  line("base", toml_string(base_name(c.domain.base)));
  t += "\n[particles]\n";
  line("count", fmt::format("{}", c.particles.count));
  line("equivalent_radius", num(c.particles.equivalent_radius));
  line("aspect_ratio", num(c.particles.aspect_ratio));
  line("density", num(c.particles.density));
  line("initial", toml_string(c.particles.initial));
  line("size_distribution", toml_string(size_distribution_name(c.particles.size_distribution)));
  line("size_spread", num(c.particles.size_spread));
  const auto list = [&num](const std::vector<double>& v) {
    std::string s = "[";
    for (std::size_t k = 0; k < v.size(); ++k) s += (k ? ", " : "") + num(v[k]);
    return s + "]";
  };
  line("sizes", list(c.particles.sizes));
  line("size_fractions", list(c.particles.size_fractions));
  line("mixture_fraction", num(c.particles.mixture_fraction));
  line("mixture_aspect_ratio", num(c.particles.mixture_aspect_ratio));
  t += "\n[contact]\n";
  line("normal_stiffness", num(c.contact.normal_stiffness));
  line("restitution", num(c.contact.restitution));
  line("friction", num(c.contact.friction));
  line("tangential_stiffness_ratio", num(c.contact.tangential_stiffness_ratio));
  t += "\n[fluid]\n";
  line("model", toml_string(model_name(c.fluid.model)));
  line("density", num(c.fluid.density));
  line("viscosity", num(c.fluid.viscosity));
  line("gravity", num(c.fluid.gravity));
  line("drag_area", toml_string(drag_area_name(c.fluid.drag_area)));
  line("cell_size", num(c.fluid.cell_size));
  line("column_height", num(c.fluid.column_height));
  line("top_boundary", toml_string(top_name(c.fluid.top)));
  line("voidage", toml_string(voidage_name(c.fluid.voidage)));
  line("coupling_interval", std::to_string(c.fluid.coupling_interval));
  line("solver_tolerance", num(c.fluid.solver_tolerance));
  line("solver_max_iterations", std::to_string(c.fluid.solver_max_iterations));
  line("smoothing", std::to_string(c.fluid.smoothing));
  t += "\n[run]\n";
  line("seed", fmt::format("{}", c.run.seed));
  line("max_time", num(c.run.max_time));
  line("max_steps", fmt::format("{}", c.run.max_steps));
  line("time_step", c.run.time_step == 0.0 ? std::string("\"auto\"") : num(c.run.time_step));
  line("steps_per_collision", fmt::format("{}", c.run.steps_per_collision));
  line("threads", fmt::format("{}", c.run.threads));
  line("skin", num(c.run.skin));
  line("settle_force_ratio", num(c.run.settle_force_ratio));
  line("settle_torque_ratio", num(c.run.settle_torque_ratio));
  line("settle_speed", num(c.run.settle_speed));
  line("settle_time", num(c.run.settle_time));
  line("checkpoint_interval", num(c.run.checkpoint_interval));
  line("sleep", c.run.sleep ? "true" : "false");
  line("sleep_speed", num(c.run.sleep_speed));
  line("sleep_force_ratio", num(c.run.sleep_force_ratio));
  line("sleep_wake_ratio", num(c.run.sleep_wake_ratio));
  line("sleep_time", num(c.run.sleep_time));
  line("multirate", c.run.multirate ? "true" : "false");
  line("multirate_steps", std::to_string(c.run.multirate_steps));
  t += "\n[analysis]\n";
  line("slab_thickness", num(c.analysis.slab_thickness));
  if (c.analysis.slab) {
    line("slab", fmt::format("[{}, {}]", num((*c.analysis.slab)[0]), num((*c.analysis.slab)[1])));
  }
  line("profile_bin", num(c.analysis.profile_bin));
  line("rattler_contacts", fmt::format("{}", c.analysis.rattler_contacts));
  t += "\n[output]\n";
  line("frame_interval", num(c.output.frame_interval));
  line("series_interval", num(c.output.series_interval));
  return t;
}

std::string closest_config_key(std::string_view key) {
  return closest_key(key);
}

}  // namespace sedpack
