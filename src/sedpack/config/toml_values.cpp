// Reading and writing single TOML values (see toml_values.hpp).
#include "sedpack/config/toml_values.hpp"

#include <cmath>

namespace sedpack::config_detail {

void fail(const Site& site, const std::string& message) {
  throw ConfigError(fmt::format("{}: {}", site.where, message));
}

namespace {

std::string bound_text(double v) {
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  return fmt::format("{}", v);
}

bool inside(double v, const Interval& r) {
  const bool lo_ok = r.lo_closed ? v >= r.lo : v > r.lo;
  const bool hi_ok = r.hi_closed ? v <= r.hi : v < r.hi;
  return lo_ok && hi_ok;
}

}  // namespace

std::string interval_text(const Interval& r) {
  return fmt::format("{}{}, {}{}", r.lo_closed ? '[' : '(', bound_text(r.lo), bound_text(r.hi),
                     r.hi_closed ? ']' : ')');
}

std::string int_interval_text(std::int64_t lo, std::int64_t hi) {
  if (hi == kInt64Max) return fmt::format("[{}, inf)", lo);
  return fmt::format("[{}, {}]", lo, hi);
}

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

std::vector<double> read_number_list(const toml::node& n, const std::string& key, const Site& site,
                                     const Interval& range) {
  const auto* arr = n.as_array();
  if (arr == nullptr) {
    fail(site, fmt::format("{} must be an array of numbers, got {}", key, describe(n)));
  }
  std::vector<double> out;
  out.reserve(arr->size());
  for (std::size_t k = 0; k < arr->size(); ++k) {
    out.push_back(read_number(*arr->get(k), fmt::format("{}[{}]", key, k), site, range, ""));
  }
  return out;
}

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

}  // namespace sedpack::config_detail
