// The config key table: one row per key of docs/CONFIG.md with its member of Config
// (params.hpp), unit, allowed range, meaning and the source of its default. Parsing (apply_key),
// the key list, the JSON and TOML echo, `sedpack keys`, `sedpack run --help` and the CONFIG.md
// table all come from it; the default of each key is read from a default-constructed Config, so
// params.hpp stays the one place that sets it. Internal to src/sedpack/config.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "sedpack/config/toml_values.hpp"

namespace sedpack::config_detail {

struct KeySpec;
/// Convert `node` and store it in `config` (type and range checked, messages sited).
using ReadFn = void (*)(const KeySpec& spec, Config& config, const toml::node& node,
                        const Site& site);
/// The value as JSON; null when the key is omitted (analysis.slab unset).
using JsonFn = nlohmann::json (*)(const Config& config);
/// The value as TOML text that reads back exactly; empty when the key is omitted.
using TomlFn = std::string (*)(const Config& config);

struct KeySpec {
  std::string key;      ///< dotted: "fluid.viscosity"
  std::string unit;     ///< "m", "Pa s"; empty for a dimensionless value
  Interval range{};     ///< numbers and number lists
  std::int64_t lo = 0;  ///< integers: [lo, hi]
  std::int64_t hi = 0;
  std::string allowed;  ///< the allowed values, as docs/CONFIG.md writes them (Markdown)
  std::string meaning;  ///< one line (Markdown)
  std::string source;   ///< where the default comes from (Markdown)
  ReadFn read = nullptr;
  JsonFn json = nullptr;
  TomlFn toml = nullptr;

  [[nodiscard]] std::string_view section() const;
  [[nodiscard]] std::string_view leaf() const;
};

/// Every key, in section order (domain, particles, contact, fluid, run, analysis, output) and,
/// within a section, in params.hpp order.
const std::vector<KeySpec>& key_table();
/// The row of `key`, or nullptr.
const KeySpec* find_key(std::string_view key);

/// The strings an enum of params.hpp is written as in TOML, with their values.
template <class E>
struct Choices;

template <>
struct Choices<BaseKind> {
  static constexpr std::array<std::pair<std::string_view, BaseKind>, 2> list{
      {{"random_layer", BaseKind::RandomLayer}, {"floor", BaseKind::Floor}}};
};
template <>
struct Choices<FluidModel> {
  static constexpr std::array<std::pair<std::string_view, FluidModel>, 2> list{
      {{"quiescent", FluidModel::Quiescent}, {"stokes", FluidModel::Stokes}}};
};
template <>
struct Choices<DragArea> {
  static constexpr std::array<std::pair<std::string_view, DragArea>, 2> list{
      {{"projected", DragArea::Projected}, {"equivalent", DragArea::Equivalent}}};
};
template <>
struct Choices<FluidTop> {
  static constexpr std::array<std::pair<std::string_view, FluidTop>, 2> list{
      {{"lid", FluidTop::Lid}, {"open", FluidTop::Open}}};
};
template <>
struct Choices<Voidage> {
  static constexpr std::array<std::pair<std::string_view, Voidage>, 2> list{
      {{"none", Voidage::None}, {"di_felice", Voidage::DiFelice}}};
};
template <>
struct Choices<SizeDistribution> {
  static constexpr std::array<std::pair<std::string_view, SizeDistribution>, 4> list{
      {{"monodisperse", SizeDistribution::Monodisperse},
       {"lognormal", SizeDistribution::Lognormal},
       {"uniform", SizeDistribution::Uniform},
       {"discrete", SizeDistribution::Discrete}}};
};

template <>
struct Choices<GrainShape> {
  static constexpr std::array<std::pair<std::string_view, GrainShape>, 2> list{
      {{"spheroid", GrainShape::Spheroid}, {"ellipsoid", GrainShape::Ellipsoid}}};
};

/// The TOML string of an enum value ("stokes").
template <class E>
std::string_view choice_name(E value) {
  for (const auto& [name, v] : Choices<E>::list) {
    if (v == value) return name;
  }
  return Choices<E>::list[0].first;
}

}  // namespace sedpack::config_detail
