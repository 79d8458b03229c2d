// Reading, validating and writing the run configuration (docs/CONFIG.md).
//
// The TOML file has the sections [domain] [particles] [contact] [fluid] [run] [analysis] [output]
// with exactly the fields of params.hpp; every key is optional and defaults to the params.hpp
// value. Everything is checked before anything runs: unknown sections and keys (with the closest
// valid key suggested), wrong types, out-of-range or non-finite values, a missing initial-state
// CSV, TOML syntax errors and the cross-checks between keys. Each message names where the value
// came from ("config.toml:7" or "--set key=value"), the key and the allowed range.
// docs/CONFIG.md lists every key with its unit, default, range and source.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "sedpack/config/params.hpp"

namespace sedpack {

/// Any problem with a configuration: syntax, unknown key, type, range, missing file.
struct ConfigError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// Parse a TOML file, apply `--set key=value` overrides in order (later ones win), validate
/// everything and return the resolved config. An override's key is dotted (`fluid.viscosity`);
/// its value is parsed as a TOML value, and a bare word that is not valid TOML
/// (`--set fluid.model=stokes`) is taken as a string. A relative `particles.initial` path from the
/// file is resolved against the file's directory, one from `--set` against the current working
/// directory; the stored path is absolute.
Config load_config(const std::filesystem::path& file,
                   const std::vector<std::string>& overrides = {});

/// As load_config, from TOML text. `source_name` prefixes every message ("config.toml:7: ...");
/// relative CSV paths in the text are resolved against `base_dir` (the current working directory
/// when empty).
Config parse_config(std::string_view toml_text, const std::string& source_name,
                    const std::filesystem::path& base_dir,
                    const std::vector<std::string>& overrides = {});

/// Every key with its resolved value, grouped by section (for summary.json): enums as their
/// strings, run.time_step as "auto" when 0, analysis.slab omitted when unset or [z_lo, z_hi].
nlohmann::json config_to_json(const Config& config);

/// TOML text that parse_config reads back to an identical Config: every key is written, doubles
/// in shortest round-trip form (exact), the CSV path absolute. Used by checkpoints and sweeps.
std::string config_to_toml(const Config& config);

/// Apply one `key=value` override to an already-resolved config, with the same parsing and
/// validation as --set (including the cross-checks). On error `config` is left unchanged.
void apply_override(Config& config, const std::string& key_equals_value);

/// Every valid dotted key, in section order (domain, particles, contact, fluid, run, analysis,
/// output) and, within a section, in params.hpp order.
const std::vector<std::string>& config_keys();

/// One row of the key table (docs/CONFIG.md, "Keys"), as Markdown text. Parsing, config_keys(),
/// config_to_json, config_to_toml, `sedpack keys` and docs/CONFIG.md all come from the same table
/// (src/sedpack/config/key_table.cpp); the default is read from a default-constructed Config.
struct ConfigKeyDoc {
  std::string key;            ///< dotted: "fluid.viscosity"
  std::string meaning;        ///< one line
  std::string unit;           ///< "Pa s", or "–" for a dimensionless value
  std::string default_value;  ///< as written in TOML; strings and arrays in `code quotes`
  std::string allowed;        ///< the range or the allowed strings, and cross-checks
  std::string source;         ///< where the default comes from (the paper, or a sedpack choice)
};

/// Every key's row, in config_keys() order.
const std::vector<ConfigKeyDoc>& config_key_docs();

/// The Markdown table of docs/CONFIG.md, "Keys" (header, separator and one line per key).
std::string config_keys_markdown();

/// The key table for a terminal (`sedpack keys`): per key a line "key = default  [unit]  allowed"
/// and its meaning and source indented below; Markdown quotes and escapes removed. With `keys`
/// not empty, only those (each must be a key; ConfigError names the closest one otherwise).
std::string config_keys_text(const std::vector<std::string>& keys = {});

/// One line per key, "key = default [unit]": the list at the end of `sedpack run --help`.
std::string config_keys_brief();

/// The valid dotted key closest to `key` (a dotted key or a bare leaf), for "did you mean" hints.
std::string closest_config_key(std::string_view key);

}  // namespace sedpack
