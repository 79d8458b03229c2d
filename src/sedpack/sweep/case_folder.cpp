// The case folders of a sweep on disk (see internal.hpp and docs/SWEEP.md, "Case folders"):
// whether a case is finished, interrupted or fresh, and whether a folder holds results of another
// config (refused, so stale results never mix into the tables).
#include <fmt/format.h>

#include <chrono>
#include <fstream>
#include <map>
#include <set>

#include "sedpack/config/config.hpp"
#include "sedpack/sweep/internal.hpp"

namespace sedpack::sweep_detail {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

/// Keys that may differ between a case folder and the sweep without changing its results.
bool ignored_in_comparison(const std::string& key) {
  return key == "run.threads" || key == "run.checkpoint_interval";
}

void flatten_json(const json& j, const std::string& prefix, std::map<std::string, json>& out) {
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string key = prefix.empty() ? it.key() : prefix + "." + it.key();
    if (it->is_object()) {
      flatten_json(*it, key, out);
    } else {
      out[key] = *it;
    }
  }
}

/// The first key (other than thread counts) where two configs differ, or "" when they agree.
/// A key absent from `have` agrees when `want` holds its default value: results written by a
/// sedpack that did not have that key were made with the behaviour its default keeps.
std::string first_difference(const json& have, const json& want, std::string& have_v,
                             std::string& want_v, bool limits_agree = false) {
  std::map<std::string, json> a, b, defaults;
  flatten_json(have, "", a);
  flatten_json(want, "", b);
  flatten_json(config_to_json(Config{}), "", defaults);
  std::set<std::string> keys;
  for (const auto& [k, v] : a) keys.insert(k);
  for (const auto& [k, v] : b) keys.insert(k);
  for (const auto& k : keys) {
    if (ignored_in_comparison(k)) continue;
    if (limits_agree && (k == "run.max_time" || k == "run.max_steps")) continue;
    const auto ia = a.find(k), ib = b.find(k);
    if (ia == a.end() && ib != b.end()) {
      const auto id = defaults.find(k);
      if (id != defaults.end() && id->second == ib->second) continue;
    }
    const json va = ia == a.end() ? json() : ia->second;
    const json vb = ib == b.end() ? json() : ib->second;
    if (va != vb) {
      have_v = ia == a.end() ? "(absent)" : va.dump();
      want_v = ib == b.end() ? "(absent)" : vb.dump();
      return k;
    }
  }
  return "";
}

/// How much older than checkpoint.bin a summary.json must be to count as superseded by it (see
/// inspect_case). A finished run writes its final checkpoint just before summary.json, so its
/// summary is never the older one; the margin keeps a folder copied without its times (plain
/// `cp -r` writes the files in directory order, each with the time of the copy) finished.
constexpr auto kSupersededMargin = std::chrono::seconds(2);

/// Whether summary.json is older than checkpoint.bin by more than kSupersededMargin.
bool summary_older_than_checkpoint(const fs::path& dir) {
  std::error_code e1, e2;
  const auto summary = fs::last_write_time(dir / kSummary, e1);
  const auto checkpoint = fs::last_write_time(dir / kCheckpoint, e2);
  return !e1 && !e2 && summary + kSupersededMargin < checkpoint;
}

/// A finished run that stopped settled before either of `want`'s limits (run.max_time,
/// run.max_steps) is the run those limits give: the stop criterion ends both at the same step.
/// Such a folder is reused when only the limits differ (a sweep that raises run.max_time for
/// the cases that did not settle keeps the ones that did).
bool settled_within_limits(const json& summary, const Config& want) {
  const auto number = [&](const char* key) {
    return summary.contains(key) && summary[key].is_number() ? summary[key].get<double>() : -1.0;
  };
  if (!summary.contains("stop_reason") || summary["stop_reason"] != "settled") return false;
  const double t = number("sim_time"), dt = number("time_step"), steps = number("steps");
  if (t < 0.0 || dt <= 0.0 || steps < 0.0) return false;
  // The run loop stops at max_time once t >= max_time - dt / 2; a margin of a whole step.
  if (!(t < want.run.max_time - dt)) return false;
  return want.run.max_steps == 0 || steps < static_cast<double>(want.run.max_steps);
}

}  // namespace

std::optional<json> read_summary(const fs::path& dir, std::string* error) {
  const fs::path p = dir / kSummary;
  std::ifstream in(p);
  if (!in) return std::nullopt;
  json j = json::parse(in, nullptr, false);
  if (j.is_discarded() || !j.is_object()) {
    if (error) *error = fmt::format("{}: not valid JSON", p.string());
    return std::nullopt;
  }
  return j;
}

// Whether a case folder is finished, interrupted or fresh:
///   - Done: summary.json exists and is not older than checkpoint.bin;
///   - Interrupted: checkpoint.bin exists and summary.json does not (a run stopped by a signal,
///     or killed; an extended resume renames the earlier final outputs to NAME.superseded
///     before it continues, so those folders land here too), or summary.json is older than
///     the checkpoint: a run resumed from a finished folder and killed after it wrote a newer
///     checkpoint (by a sedpack that did not set the old outputs aside), whose summary.json
///     describes an earlier state than the one the folder now continues from;
///   - Fresh: neither.
/// Throws ConfigError when the folder holds a run of a different configuration (stale results
/// of an edited sweep would otherwise be mixed into the tables silently).
CaseState inspect_case(const fs::path& dir, const Config& want) {
  const json want_j = config_to_json(want);
  std::string have_v, want_v;
  const auto refuse = [&](const std::string& what, const std::string& key) {
    throw ConfigError(fmt::format(
        "{}: holds {} of a different config ({} = {} there, {} in the sweep); move the folder "
        "away or choose another --out",
        dir.string(), what, key, have_v, want_v));
  };
  if (fs::exists(dir / kSummary) && !summary_older_than_checkpoint(dir)) {
    std::string error;
    const auto s = read_summary(dir, &error);
    if (!s) throw ConfigError(error);
    if (s->contains("config")) {
      const std::string key =
          first_difference((*s)["config"], want_j, have_v, want_v, settled_within_limits(*s, want));
      if (!key.empty()) refuse("results", key);
    }
    return CaseState::Done;
  }
  if (fs::exists(dir / kCheckpoint)) {
    if (fs::exists(dir / "config.toml")) {
      Config have;
      try {
        have = load_config(dir / "config.toml");
      } catch (const ConfigError& e) {
        throw ConfigError(
            fmt::format("{}: cannot check the interrupted case: {}", dir.string(), e.what()));
      }
      const std::string key = first_difference(config_to_json(have), want_j, have_v, want_v);
      if (!key.empty()) refuse("an interrupted run", key);
    }
    return CaseState::Interrupted;
  }
  return CaseState::Fresh;
}

}  // namespace sedpack::sweep_detail
