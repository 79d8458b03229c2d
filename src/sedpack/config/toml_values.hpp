// Reading and writing single TOML values for the config layer (config.cpp, key_table.cpp): each
// reader converts one node, checks its type and range and throws a ConfigError that names where
// the value came from, the key and the allowed range (docs/CONFIG.md, "Value types"). Internal to
// src/sedpack/config.
#pragma once

#include <fmt/format.h>
#include <toml++/toml.h>

#include <array>
#include <cstdint>
#include <filesystem>
#include <initializer_list>
#include <limits>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "sedpack/config/config.hpp"

namespace sedpack::config_detail {

inline constexpr double kInf = std::numeric_limits<double>::infinity();
inline constexpr std::int64_t kInt64Max = std::numeric_limits<std::int64_t>::max();
inline constexpr std::int64_t kIntMax = std::numeric_limits<int>::max();

/// Where a value came from ("config.toml:7" or "--set key=value") and the directory a relative
/// CSV path in that value is resolved against.
struct Site {
  std::string where;
  std::filesystem::path base_dir;
};

[[noreturn]] void fail(const Site& site, const std::string& message);

/// A range of real values, each end open or closed; written "(0, 1]", "[0, inf)".
struct Interval {
  double lo;
  bool lo_closed;
  double hi;
  bool hi_closed;
};

inline constexpr Interval kAnyReal{-kInf, false, kInf, false};
inline constexpr Interval kPositive{0.0, false, kInf, false};
inline constexpr Interval kNonNegative{0.0, true, kInf, false};
inline constexpr Interval kUnitOpenClosed{0.0, false, 1.0, true};
inline constexpr Interval kUnitClosed{0.0, true, 1.0, true};

std::string interval_text(const Interval& r);
/// "[lo, hi]", or "[lo, inf)" when hi is the largest int64.
std::string int_interval_text(std::int64_t lo, std::int64_t hi);

/// "string \"x\"", "integer 3", "an array": what a node is, for type errors.
std::string describe(const toml::node& n);

/// A number (an integer is accepted and converted), finite, inside `range`. `unit`, when not
/// empty, is named in the type error ("must be a number [m]").
double read_number(const toml::node& n, const std::string& key, const Site& site,
                   const Interval& range, std::string_view unit);
/// An integer (a whole floating-point value is refused too), inside [lo, hi].
std::int64_t read_integer(const toml::node& n, const std::string& key, const Site& site,
                          std::int64_t lo, std::int64_t hi);
bool read_bool(const toml::node& n, const std::string& key, const Site& site);
const std::string& read_string(const toml::node& n, const std::string& key, const Site& site);
/// An array of numbers (empty: none), each inside `range`; element k is named key[k].
std::vector<double> read_number_list(const toml::node& n, const std::string& key, const Site& site,
                                     const Interval& range);

/// `"a" | "b" | "c"`: the allowed strings of a choice, for messages.
template <class E, std::size_t N>
std::string choice_text(const std::array<std::pair<std::string_view, E>, N>& choices,
                        std::string_view separator = " | ") {
  std::string allowed;
  for (const auto& c : choices) {
    allowed += fmt::format("{}\"{}\"", allowed.empty() ? "" : separator, c.first);
  }
  return allowed;
}

/// One of the strings of `choices`, returned as its value.
template <class E, std::size_t N>
E read_choice(const toml::node& n, const std::string& key, const Site& site,
              const std::array<std::pair<std::string_view, E>, N>& choices) {
  const std::string allowed = choice_text(choices);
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

/// Shortest text that reads back to the same double; always a TOML float (never an integer).
std::string toml_double(double v);
/// A TOML basic string, quotes and control characters escaped.
std::string toml_string(std::string_view s);

}  // namespace sedpack::config_detail
