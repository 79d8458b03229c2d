// Configuration parsing and validation (see config.hpp and docs/CONFIG.md).
//
// Flow of parse_config: TOML text -> toml::table (syntax errors carry line:column) -> the `--set`
// overrides are parsed into single nodes -> every file key that no override replaces is applied
// to a default Config, then every override in order -> cross-checks between keys. Each key is
// converted and range-checked by its row of the key table (key_table.cpp), so the file, --set and
// apply_override all follow the same rules and produce the same messages, and the JSON and TOML
// echo write what the table reads.
#include "sedpack/config/config.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>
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

#include "sedpack/config/key_table.hpp"
#include "sedpack/config/toml_values.hpp"
#include "sedpack/fluid/stokes.hpp"
#include "sedpack/geometry/ellipsoid.hpp"
#include "sedpack/geometry/spheroid.hpp"
#include "sedpack/setup/size_distribution.hpp"

namespace sedpack {
namespace {

namespace fs = std::filesystem;
using namespace config_detail;

// Plausibility bounds (plausibility_check; docs/CONFIG.md).
constexpr double kMinEquivalentRadius = 1e-6;  // [m]
constexpr double kMaxDiameters = 1e4;          // box sides in grain diameters
constexpr double kMaxAxisRatioSpread = 5.0;    // particles.axis_ratios: largest / smallest
constexpr double kMaxProfileBinsOverColumn = 1e6;

constexpr std::array<std::string_view, 7> kSections = {"domain", "particles", "contact", "fluid",
                                                       "run",    "analysis",  "output"};

void apply_key(Config& c, const std::string& key, const toml::node& n, const Site& site) {
  const KeySpec* spec = find_key(key);
  // Every caller checks is_key first; reaching here is a programming error.
  if (spec == nullptr) throw std::logic_error("sedpack config: key " + key + " has no parser");
  spec->read(*spec, c, n, site);
}

bool is_key(std::string_view key) {
  return find_key(key) != nullptr;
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
// The largest grain of the fill as the checks below name it: its longest and shortest semi-axes
// with their symbols, its volume, and how the longest follows from r_v.
struct LargestGrain {
  double bounding = 0.0;   ///< [m] longest semi-axis
  double inscribed = 0.0;  ///< [m] shortest semi-axis
  double volume = 0.0;     ///< [m^3]
  const char* long_name = "b";
  const char* minor_name = "a";
  std::string formula;    ///< the longest semi-axis over r_v, as text
  std::string shape_key;  ///< "particles.aspect_ratio = 0.6" or "particles.axis_ratios = [...]"
};

LargestGrain largest_grain_of(const ParticleParams& p) {
  LargestGrain out;
  // The fill's largest grain (r_v, or the largest factor times r_v for a size distribution).
  const Ellipsoid e = largest_fill_grain(p);
  out.bounding = e.bounding_radius();
  out.inscribed = e.inscribed_radius();
  out.volume = e.volume();
  const double f_max = size_range(p).hi;
  const std::string scale = f_max == 1.0 ? "" : fmt::format("{} * ", f_max);
  if (p.shape == GrainShape::Ellipsoid) {
    out.long_name = "a_max";
    out.minor_name = "a_min";
    out.formula = scale + "max(axis_ratios) / cbrt(x y z)";
    out.shape_key = fmt::format("particles.axis_ratios = [{}]", fmt::join(p.axis_ratios, ", "));
    return out;
  }
  // The long semi-axis: b = r_v alpha^(-2/3) for a prolate grain, a = r_v alpha^(1/3) for an
  // oblate one.
  const bool oblate = largest_grain(p).is_oblate();
  out.long_name = oblate ? "a" : "b";
  out.minor_name = oblate ? "b" : "a";
  out.formula = scale + (oblate ? "alpha^(1/3)" : "alpha^(-2/3)");
  out.shape_key = fmt::format("particles.aspect_ratio = {}", p.aspect_ratio);
  return out;
}

void plausibility_check(const Config& c, const LargestGrain& shape, const Site& site) {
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
    const double n_base = area / (kPi * shape.inscribed * shape.inscribed);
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
  const double m = c.particles.density * shape.volume;
  const double g_eff = c.fluid.gravity * std::abs(1.0 - c.fluid.density / c.particles.density);
  const double k = c.contact.normal_stiffness;
  double v = std::sqrt(2.0 * g_eff * column);
  if (c.fluid.viscosity > 0.0) {
    v = std::min(v, std::abs(c.particles.density - c.fluid.density) * c.fluid.gravity * d * d /
                        (18.0 * c.fluid.viscosity));
  }
  const double impact = v * std::sqrt(0.5 * m / k);
  const double minor = shape.inscribed;
  const char* minor_name = shape.minor_name;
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
  const std::string_view name = choice_name(p.size_distribution);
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

// particles.shape and particles.axis_ratios (docs/CONFIG.md, "Triaxial ellipsoids"): the ratios
// belong to "ellipsoid" alone, and triaxial grains run with what their engine supports.
void check_grain_shape(const Config& c, const Site& site) {
  const ParticleParams& p = c.particles;
  if (p.shape == GrainShape::Spheroid) {
    if (!p.axis_ratios.empty()) {
      fail(site,
           "particles.axis_ratios has no effect with particles.shape = \"spheroid\" (it is "
           "for \"ellipsoid\"; a spheroid's shape is particles.aspect_ratio)");
    }
    return;
  }
  if (p.axis_ratios.size() != 3) {
    fail(site, fmt::format("particles.shape = \"ellipsoid\" needs particles.axis_ratios = [x, y, "
                           "z], three numbers (got {})",
                           p.axis_ratios.size()));
  }
  const auto [lo, hi] = std::minmax_element(p.axis_ratios.begin(), p.axis_ratios.end());
  if (*hi > kMaxAxisRatioSpread * *lo) {
    fail(site, fmt::format("particles.axis_ratios = [{}]: the largest is {:.4g} times the "
                           "smallest, at most {:g} allowed (the range over which the contact "
                           "solver is tested, as for particles.aspect_ratio)",
                           fmt::join(p.axis_ratios, ", "), *hi / *lo, kMaxAxisRatioSpread));
  }
  if (p.mixture_fraction > 0.0) {
    fail(site,
         "particles.mixture_fraction > 0 is for spheroids: with particles.shape = "
         "\"ellipsoid\" every grain has the shape of particles.axis_ratios");
  }
  if (c.fluid.model != FluidModel::Quiescent) {
    fail(site,
         "particles.shape = \"ellipsoid\" needs fluid.model = \"quiescent\" (the Stokes "
         "model's solid volumes are the spheroids')");
  }
  if (c.run.multirate) {
    fail(site,
         "run.multirate = true is for spheroids: with particles.shape = \"ellipsoid\" leave "
         "it false (long steps are not validated for triaxial grains)");
  }
}

// `shape_site`: where the grain-shape keys were set (their checks name that place).
void cross_check(const Config& c, const Site& site, const Site& shape_site) {
  check_size_distribution(c.particles, site);
  check_grain_shape(c, shape_site);
  // The largest grain the fill can hold (the reference grain when monodisperse): it sets the
  // periodic width, the fill height and the contact plausibility checks below.
  const LargestGrain shape = largest_grain_of(c.particles);
  const double b = shape.bounding;
  const char* b_name = shape.long_name;
  const std::string& b_formula = shape.formula;
  // With periodic x and y a grain of long semi-axis b reaches 2b across; two copies of one grain
  // a width w apart cannot touch when w >= 2 * (2b). The neighbour search also assumes it.
  if (c.domain.width < 4.0 * b) {
    fail(site, fmt::format("domain.width = {} is too small: it must be at least 2 * (2 * {}) = {} "
                           "m so that a grain cannot touch its own periodic image ({} = r_v * "
                           "{} = {} m for particles.equivalent_radius = {} and {})",
                           c.domain.width, b_name, 4.0 * b, b_name, b_formula, b,
                           c.particles.equivalent_radius, shape.shape_key));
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

}  // namespace

// ------------------------------------------------------------------------------------------------
// Public API
// ------------------------------------------------------------------------------------------------

const std::vector<std::string>& config_keys() {
  static const std::vector<std::string> keys = [] {
    std::vector<std::string> out;
    for (const auto& k : key_table()) out.push_back(k.key);
    return out;
  }();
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

  const Site whole{source_name, base};
  cross_check(config, site_for(sites, {"domain.width"}, whole),
              site_for(sites, {"particles.axis_ratios", "particles.shape"}, whole));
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
  cross_check(updated, o.site, o.site);
  config = std::move(updated);
}

nlohmann::json config_to_json(const Config& c) {
  nlohmann::json j;
  for (const auto& k : key_table()) {
    nlohmann::json v = k.json(c);
    if (!v.is_null()) j[std::string(k.section())][std::string(k.leaf())] = std::move(v);
  }
  return j;
}

std::string config_to_toml(const Config& c) {
  if (c.run.seed > static_cast<std::uint64_t>(kInt64Max)) {
    // TOML integers are signed 64-bit; parsing can never produce such a seed.
    throw ConfigError(fmt::format("run.seed = {} cannot be written to TOML (largest is {})",
                                  c.run.seed, kInt64Max));
  }
  std::string t = "# sedpack configuration, every key resolved (written by sedpack)\n";
  std::string_view section;
  for (const auto& k : key_table()) {
    if (k.section() != section) {
      section = k.section();
      t += fmt::format("\n[{}]\n", section);
    }
    const std::string v = k.toml(c);
    if (!v.empty()) t += fmt::format("{} = {}\n", k.leaf(), v);
  }
  return t;
}

std::string closest_config_key(std::string_view key) {
  return closest_key(key);
}

}  // namespace sedpack
