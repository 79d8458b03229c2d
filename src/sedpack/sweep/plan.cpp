// The sweep plan (see sweep.hpp and docs/SWEEP.md): load_sweep reads the sweep file, resolves the
// base config and builds every case's config with the same parser as `sedpack run --set`, so a
// case that `sedpack run` would refuse is refused here, before anything runs.
#include <fmt/format.h>
#include <toml++/toml.h>

#include <algorithm>
#include <set>

#include "sedpack/config/config.hpp"
#include "sedpack/config/toml_values.hpp"
#include "sedpack/sweep/internal.hpp"
#include "sedpack/sweep/sweep.hpp"

namespace sedpack {
namespace {

namespace fs = std::filesystem;
using config_detail::toml_string;
using sweep_detail::number_label;
using sweep_detail::read_text;

/// A grid of more than this many cases is a slip (the paper's whole study is ~320).
constexpr std::size_t kMaxSweepCases = 100000;

/// A TOML value's text that reads back to the same value *and type*: a float keeps a '.' or an
/// exponent so that 1000.0 stays a float (an integer key refuses it, a float key accepts both).
std::string toml_value_text(const toml::node& n) {
  if (const auto* d = n.as_floating_point()) {
    std::string t = number_label(d->get());
    if (t.find_first_of(".eEn") == std::string::npos) t += ".0";  // "nan"/"inf" contain 'n'
    return t;
  }
  if (const auto* i = n.as_integer()) return fmt::format("{}", i->get());
  if (const auto* b = n.as_boolean()) return b->get() ? "true" : "false";
  if (const auto* s = n.as_string()) return toml_string(s->get());
  if (const auto* a = n.as_array()) {
    std::string out = "[";
    for (std::size_t k = 0; k < a->size(); ++k) {
      if (k) out += ", ";
      out += toml_value_text(*a->get(k));
    }
    return out + "]";
  }
  throw ConfigError("a table or date cannot be a config value");
}

/// The human label of a grid value (folder names, CSV columns, progress lines).
std::string value_label(const toml::node& n) {
  if (const auto* d = n.as_floating_point()) return number_label(d->get());
  if (const auto* i = n.as_integer()) return fmt::format("{}", i->get());
  if (const auto* b = n.as_boolean()) return b->get() ? "true" : "false";
  if (const auto* s = n.as_string()) return std::string(s->get());
  if (const auto* a = n.as_array()) {
    // A list of numbers (particles.axis_ratios = [0.8, 1.0, 1.25]): "[0.8, 1, 1.25]".
    std::string out = "[";
    for (const auto& e : *a) out += (out.size() > 1 ? ", " : "") + value_label(e);
    return out + "]";
  }
  return toml_value_text(n);
}

/// True for a TOML array whose elements are all numbers (and that has one).
bool is_number_list(const toml::node& n) {
  const auto* a = n.as_array();
  return a != nullptr && !a->empty() &&
         std::all_of(a->begin(), a->end(), [](const toml::node& e) { return e.is_number(); });
}

/// "number", "string", "boolean", ... : integers and floats are both numbers, so that
/// [0, 1000.0] is one type (the config layer accepts integers for real-valued keys).
std::string kind_of(const toml::node& n) {
  if (n.is_number()) return "number";
  if (n.is_string()) return "string";
  if (n.is_boolean()) return "boolean";
  if (n.is_array()) return "array";
  if (n.is_table()) return "table";
  return "date/time";
}

/// Folder-name characters: letters, digits and . _ + - =; anything else becomes '_'.
std::string sanitise(std::string_view s) {
  std::string out(s);
  for (char& c : out) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '.' || c == '_' || c == '+' || c == '-' || c == '=';
    if (!ok) c = '_';
  }
  return out;
}

std::uint64_t fnv1a(std::string_view s) {
  std::uint64_t h = 1469598103934665603ull;
  for (const char c : s) {
    h ^= static_cast<unsigned char>(c);
    h *= 1099511628211ull;
  }
  return h;
}

struct Entry {
  std::string key;
  const toml::node* node;
  toml::source_position pos;
};

/// Flattens a [grid] or [set] table into dotted keys in file order. Both `"fluid.viscosity" = x`
/// and `fluid.viscosity = x` (a nested table in TOML) name the key fluid.viscosity.
void flatten(const toml::table& t, const std::string& prefix, std::vector<Entry>& out) {
  for (const auto& [k, node] : t) {
    const std::string key =
        prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
    if (const auto* sub = node.as_table()) {
      flatten(*sub, key, out);
    } else {
      out.push_back({key, &node, k.source().begin});
    }
  }
}

std::vector<Entry> section_entries(const toml::table& t) {
  std::vector<Entry> out;
  flatten(t, "", out);
  // toml++ keeps keys sorted; the sweep order is the order of the file.
  std::stable_sort(out.begin(), out.end(), [](const Entry& a, const Entry& b) {
    return a.pos.line != b.pos.line ? a.pos.line < b.pos.line : a.pos.column < b.pos.column;
  });
  return out;
}

/// "--set key=value: message" from the config layer, rephrased for the sweep file.
std::string rephrase(const std::string& message, const std::set<std::string>& grid_keys) {
  constexpr std::string_view kSet = "--set ";
  if (message.rfind(kSet, 0) != 0) return message;
  const std::string rest = message.substr(kSet.size());
  const std::string key = rest.substr(0, rest.find('='));
  return fmt::format("{} {}", grid_keys.count(key) ? "[grid]" : "[set]", rest);
}

fs::path default_out(const fs::path& sweep_file, const toml::table& root,
                     const std::string& where) {
  if (const auto* o = root.get("out")) {
    const auto* s = o->as_string();
    if (s == nullptr || s->get().empty()) {
      throw ConfigError(
          fmt::format("{}:{}: 'out' must be a non-empty string (the output folder), "
                      "got {}",
                      where, o->source().begin.line, kind_of(*o)));
    }
    return fs::path(s->get());
  }
  return sweep_file.stem();
}

}  // namespace

std::pair<int, int> parse_shard(std::string_view text) {
  const auto slash = text.find('/');
  int i = -1, n = -1;
  bool ok = slash != std::string_view::npos;
  if (ok) {
    try {
      std::size_t pi = 0, pn = 0;
      const std::string a(text.substr(0, slash)), b(text.substr(slash + 1));
      i = std::stoi(a, &pi);
      n = std::stoi(b, &pn);
      ok = pi == a.size() && pn == b.size();
    } catch (const std::exception&) {
      ok = false;
    }
  }
  if (!ok || n < 1 || i < 0 || i >= n) {
    throw ConfigError(
        fmt::format("--shard {}: expected i/n with 0 <= i < n, e.g. --shard 0/4 (the cases with "
                    "index % n == i)",
                    text));
  }
  return {i, n};
}

SweepPlan load_sweep(const fs::path& sweep_file, const std::optional<fs::path>& out) {
  const std::string where = sweep_file.string();
  std::error_code ec;
  if (!fs::is_regular_file(sweep_file, ec)) {
    throw ConfigError(fmt::format("sweep file {} does not exist", where));
  }
  toml::table root;
  try {
    root = toml::parse_file(sweep_file.string());
  } catch (const toml::parse_error& e) {
    throw ConfigError(fmt::format("{}:{}:{}: TOML syntax error: {}", where, e.source().begin.line,
                                  e.source().begin.column, e.description()));
  }
  const auto at = [&](const toml::node& n) {
    return fmt::format("{}:{}", where, n.source().begin.line);
  };
  for (const auto& [k, node] : root) {
    const std::string key(k.str());
    if (key != "base" && key != "out" && key != "grid" && key != "set") {
      throw ConfigError(fmt::format(
          "{}: unknown entry '{}': a sweep file holds base, out, [grid] and [set] (config keys go "
          "under [grid] or [set] as dotted names, e.g. \"fluid.viscosity\")",
          at(node), key));
    }
    if ((key == "grid" || key == "set") && !node.is_table()) {
      throw ConfigError(fmt::format("{}: '{}' must be the section [{}]", at(node), key, key));
    }
  }

  SweepPlan plan;
  plan.sweep_file = sweep_file;
  const fs::path sweep_dir = fs::absolute(sweep_file).parent_path();
  const toml::node* base_node = root.get("base");
  if (base_node == nullptr) {
    throw ConfigError(
        fmt::format("{}: 'base' is missing: name the config every case starts "
                    "from, relative to the sweep file (base = \"../demo.toml\")",
                    where));
  }
  const auto* base_str = base_node->as_string();
  if (base_str == nullptr) {
    throw ConfigError(fmt::format("{}: base must be a string (a config file path), got {}",
                                  at(*base_node), kind_of(*base_node)));
  }
  plan.base_file = (sweep_dir / fs::path(base_str->get())).lexically_normal();
  if (!fs::is_regular_file(plan.base_file, ec)) {
    throw ConfigError(fmt::format("{}: base = \"{}\": the config file {} does not exist",
                                  at(*base_node), base_str->get(), plan.base_file.string()));
  }
  plan.out = fs::absolute(out ? *out : default_out(sweep_file, root, where)).lexically_normal();

  // Base config on its own first: its errors name its own file and line.
  const std::string base_text = read_text(plan.base_file);
  try {
    (void)parse_config(base_text, plan.base_file.string(), plan.base_file.parent_path());
  } catch (const ConfigError& e) {
    throw ConfigError(fmt::format("{}: base config: {}", where, e.what()));
  }

  const auto check_key = [&](const Entry& e, const char* section) {
    if (std::find(config_keys().begin(), config_keys().end(), e.key) == config_keys().end()) {
      throw ConfigError(fmt::format("{}:{}: [{}] unknown key '{}'; did you mean '{}'?", where,
                                    e.pos.line, section, e.key, closest_config_key(e.key)));
    }
  };
  // A relative particles.initial path in the sweep file is relative to the sweep file.
  const auto override_text = [&](const std::string& key, const toml::node& n) {
    if (key == "particles.initial" && n.is_string()) {
      const std::string v(n.as_string()->get());
      if (v != "random" && fs::path(v).is_relative()) {
        return key + "=" + toml_string((sweep_dir / v).lexically_normal().string());
      }
    }
    return key + "=" + toml_value_text(n);
  };

  std::vector<std::string> set_overrides;
  std::set<std::string> seen;
  if (const auto* set = root.get_as<toml::table>("set")) {
    for (const Entry& e : section_entries(*set)) {
      check_key(e, "set");
      if (kind_of(*e.node) == "date/time") {
        throw ConfigError(fmt::format("{}:{}: [set] {}: a date/time is not a config value", where,
                                      e.pos.line, e.key));
      }
      set_overrides.push_back(override_text(e.key, *e.node));
      seen.insert(e.key);
      plan.sets_threads = plan.sets_threads || e.key == "run.threads";
    }
  }

  struct Axis {
    std::vector<std::string> overrides, labels;
  };
  std::vector<Axis> axes;
  std::set<std::string> grid_keys;
  if (const auto* grid = root.get_as<toml::table>("grid")) {
    for (const Entry& e : section_entries(*grid)) {
      check_key(e, "grid");
      if (seen.count(e.key)) {
        throw ConfigError(fmt::format("{}:{}: [grid] {} is also in [set]: give it in one place",
                                      where, e.pos.line, e.key));
      }
      const auto* list = e.node->as_array();
      if (list == nullptr) {
        throw ConfigError(fmt::format(
            "{}:{}: [grid] {} must be a list of values (e.g. [0.3, 0.6]), got a {}; put a single "
            "fixed value under [set]",
            where, e.pos.line, e.key, kind_of(*e.node)));
      }
      if (list->empty()) {
        throw ConfigError(
            fmt::format("{}:{}: [grid] {}: the list is empty", where, e.pos.line, e.key));
      }
      Axis axis;
      const std::string kind = kind_of(*list->get(0));
      std::set<std::string> labels;
      for (const auto& v : *list) {
        if (kind_of(v) != kind) {
          throw ConfigError(fmt::format(
              "{}:{}: [grid] {}: mixed types in the list ({} and {}); every value must be of "
              "one type",
              where, e.pos.line, e.key, kind, kind_of(v)));
        }
        if ((v.is_array() && !is_number_list(v)) || v.is_table() || kind == "date/time") {
          throw ConfigError(fmt::format(
              "{}:{}: [grid] {}: values must be numbers, strings, booleans or "
              "lists of numbers, got a {}",
              where, e.pos.line, e.key, v.is_array() ? "list of other values" : kind_of(v)));
        }
        const std::string label = value_label(v);
        if (!labels.insert(label).second) {
          throw ConfigError(fmt::format("{}:{}: [grid] {}: the value {} appears twice", where,
                                        e.pos.line, e.key, label));
        }
        axis.overrides.push_back(override_text(e.key, v));
        axis.labels.push_back(label);
      }
      plan.keys.push_back(e.key);
      grid_keys.insert(e.key);
      plan.sets_threads = plan.sets_threads || e.key == "run.threads";
      axes.push_back(std::move(axis));
    }
  }

  // The Cartesian product, keys in file order, the last key varying fastest. Its size is
  // bounded before anything is built: a grid of more than kMaxSweepCases cases is a slip (the
  // paper's whole study is ~320), and the product could overflow.
  std::size_t n_cases = 1;
  for (const auto& a : axes) {
    if (a.labels.empty() || n_cases > kMaxSweepCases / a.labels.size()) {
      if (a.labels.empty()) break;
      std::string sizes;
      for (const auto& b : axes)
        sizes += fmt::format("{}{}", sizes.empty() ? "" : " x ", b.labels.size());
      throw ConfigError(
          fmt::format("{}: [grid] makes {} cases, more than {} (one sweep is at most "
                      "{} cases: split it, or use fewer values per key)",
                      where, sizes, kMaxSweepCases, kMaxSweepCases));
    }
    n_cases *= a.labels.size();
  }
  std::set<std::string> names;
  plan.cases.reserve(n_cases);
  for (std::size_t index = 0; index < n_cases; ++index) {
    SweepCase c;
    c.index = index;
    c.overrides = set_overrides;
    std::size_t rest = index;
    std::vector<std::size_t> pick(axes.size());
    for (std::size_t j = axes.size(); j-- > 0;) {
      pick[j] = rest % axes[j].labels.size();
      rest /= axes[j].labels.size();
    }
    std::string name;
    for (std::size_t j = 0; j < axes.size(); ++j) {
      c.values.push_back(axes[j].labels[pick[j]]);
      c.overrides.push_back(axes[j].overrides[pick[j]]);
      if (j) name += "__";
      name += plan.keys[j] + "=" + c.values.back();
    }
    c.dir_name = name.empty() ? std::string("case") : sanitise(name);
    if (c.dir_name.size() > 200) {
      // Keep folder names within file-system limits; the hash keeps them distinct.
      c.dir_name = fmt::format("{}__{:016x}", c.dir_name.substr(0, 180), fnv1a(name));
    }
    if (!names.insert(c.dir_name).second) {
      throw ConfigError(
          fmt::format("{}: two cases would share the folder {} (values that differ "
                      "only in characters replaced by '_')",
                      where, c.dir_name));
    }
    try {
      c.config = parse_config(base_text, plan.base_file.string(), plan.base_file.parent_path(),
                              c.overrides);
    } catch (const ConfigError& e) {
      throw ConfigError(fmt::format("{}: case {} of {} ({}): {}", where, index + 1, n_cases,
                                    name.empty() ? "the only case" : name,
                                    rephrase(e.what(), grid_keys)));
    }
    plan.cases.push_back(std::move(c));
  }
  return plan;
}

}  // namespace sedpack
