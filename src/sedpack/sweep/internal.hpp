// What the files of the sweep share (internal to src/sedpack/sweep): the plan (plan.cpp), the case
// folders on disk (case_folder.cpp), the result tables and figures (results.cpp) and the scheduler
// that runs the cases (scheduler.cpp). docs/SWEEP.md describes the behaviour.
#pragma once

#include <cstddef>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "sedpack/sweep/sweep.hpp"

namespace sedpack::sweep_detail {

// ---- text ---------------------------------------------------------------------------------------

/// Shortest text that reads back to the same double (fmt's default), e.g. 0.1, 1000, 1e-05.
std::string number_label(double v);
/// A CSV field, quoted when it holds a comma, a quote or a line break.
std::string csv_field(const std::string& s);
/// A file's whole text ("" when it cannot be read).
std::string read_text(const std::filesystem::path& p);
/// The last `n` lines of a file, each indented by four spaces (for reporting a failed case).
std::string tail_lines(const std::filesystem::path& p, std::size_t n);
/// "12.3 s", "4 min 05 s", "2 h 07 min".
std::string duration_text(double seconds);
/// One progress or warning line on stderr, flushed.
void say(const std::string& line);

// ---- case folders (case_folder.cpp) -------------------------------------------------------------

inline constexpr const char* kSummary = "summary.json";
inline constexpr const char* kCheckpoint = "checkpoint.bin";

enum class CaseState { Fresh, Interrupted, Done };

/// The case's summary.json, or nullopt when it is missing or not a JSON object (then `error`,
/// if given, says so for an unreadable one).
std::optional<nlohmann::json> read_summary(const std::filesystem::path& dir,
                                           std::string* error = nullptr);

/// Whether a case folder is finished, interrupted or fresh (docs/SWEEP.md, "Case folders").
/// Throws ConfigError when the folder holds a run of a different configuration.
CaseState inspect_case(const std::filesystem::path& dir, const Config& want);

// ---- results (results.cpp) ----------------------------------------------------------------------

/// A figure of summary.json as a number (settled as 1/0), nullopt when missing or null.
std::optional<double> figure_of(const nlohmann::json& summary, const std::string& name);
/// "particles.aspect_ratio=0.6 fluid.viscosity=1" (progress lines).
std::string case_label(const SweepPlan& plan, const SweepCase& c);
/// OUT/cases.csv: index, folder and swept values of every case.
void write_cases_csv(const SweepPlan& plan);
/// The first of `summaries` (folders holding case folders) whose <case>/summary.json is a
/// finished run of the case's config (inspect_case), or nullopt. Throws ConfigError for one of
/// another config, or one without a config to check; skips, with a warning, one older than its
/// checkpoint.
std::optional<std::filesystem::path> kept_summary(
    const std::vector<std::filesystem::path>& summaries, const SweepCase& c);
/// Reads every case's summary.json into results.csv, results_mean.csv and the figures; returns
/// the number of cases without one. A case whose OUT folder has no summary.json takes it from
/// the first of `summaries` (folders holding case folders) that has one, after inspect_case
/// has checked its config (a ConfigError before any table is written).
std::size_t collect(const SweepPlan& plan, const std::filesystem::path& binary, bool quiet,
                    const std::vector<std::filesystem::path>& summaries = {});

}  // namespace sedpack::sweep_detail
