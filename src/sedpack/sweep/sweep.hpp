// `sedpack sweep SWEEP.toml`: a grid of `sedpack run` cases over any config keys (the paper's
// study over aspect ratio, friction, viscosity and seeds), run several at once, resumable,
// shardable across machines, then collected into results.csv / results_mean.csv and figures.
// docs/SWEEP.md describes the sweep file, the case directories, the tables and the exit codes.
//
// Each case runs as a separate `sedpack run` process (the sedpack executable itself), so a crash
// or a killed case never takes the others down and every case leaves an ordinary run directory
// that `sedpack run --resume`, `analyze` and `render` understand.
#pragma once

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "sedpack/config/params.hpp"

namespace sedpack {

struct SweepOptions {
  std::filesystem::path sweep_file;
  /// Output folder; default: the sweep file's `out` (relative to the current directory), else
  /// the sweep file's stem.
  std::optional<std::filesystem::path> out;
  int jobs = 0;  ///< cases run at once; 0 = number of cores available to this process
  int shard_index = 0, shard_count = 1;  ///< run only the cases with index % count == index
  bool collect = false;  ///< no runs: merge every case's summary.json into the tables and figures
  /// Folders of finished cases kept elsewhere (e.g. summaries committed to git). A case not
  /// finished in OUT takes DIR/<case>/summary.json from the first of these that holds one (its
  /// config checked against the case's as in OUT) for the tables; a case not begun in OUT
  /// that one of them holds is not run.
  std::vector<std::filesystem::path> summaries;
  bool quiet = false;  ///< no progress lines (warnings and failures are still printed)
  /// Path of the sedpack executable, started once per case (`sedpack run ...`). Empty: this
  /// process's own executable (/proc/self/exe), which is right for the sedpack binary itself.
  std::filesystem::path sedpack_binary;
  /// Optional: set asynchronously (by the CLI's SIGINT, SIGTERM and SIGHUP handler). No new
  /// case starts; the stop signal is passed on to every running case that has not had it yet
  /// (each writes a checkpoint and exits), and the sweep returns 128 + the signal once they have
  /// all exited.
  const std::atomic<bool>* stop = nullptr;
  /// Optional: the number of the signal that set `stop`; null or 0 counts as SIGINT.
  const std::atomic<int>* stop_signal = nullptr;
};

/// Name of the environment variable that carries the sweep's pid to each `sedpack run` case.
/// A run that finds it set dies with its parent (prctl PR_SET_PDEATHSIG) and stops at once if
/// its parent is already another process (docs/SWEEP.md).
inline constexpr const char* kParentPidVariable = "SEDPACK_PARENT_PID";

/// Exit codes of run_sweep (besides 2, which the caller returns for a ConfigError).
inline constexpr int kSweepOk = 0;             ///< every case of this invocation finished
inline constexpr int kSweepCaseFailed = 3;     ///< at least one case exited non-zero
inline constexpr int kSweepIncomplete = 4;     ///< --collect: some cases have no summary.json
inline constexpr int kSweepInterrupted = 130;  ///< stopped by SIGINT; rerun to continue
/// Exit code of a sweep stopped by signal `sig` (SIGINT 130, SIGHUP 129, SIGTERM 143).
inline constexpr int sweep_interrupted_code(int sig) {
  return 128 + sig;
}

/// Runs (or, with options.collect, collects) the sweep and returns the process exit code.
/// Throws ConfigError for a bad sweep file (unknown key, empty or mixed-type list, missing base,
/// a case whose config does not validate, a case folder holding results of another config)
/// before any case runs; the message names the sweep file and the key. Throws InputError when
/// another sweep holds the output folder's lock (DirLock, docs/SWEEP.md): an unsharded sweep
/// holds it exclusively, a shard and --collect shared (shards may run side by side), and a
/// shard also holds its own shard's lock exclusively.
int run_sweep(const SweepOptions& options);

/// Parses "i/n" (as given to --shard) into {i, n}; throws ConfigError unless 0 <= i < n.
std::pair<int, int> parse_shard(std::string_view text);

// ------------------------------------------------------------------------------------------------
// The plan: the sweep file resolved into its cases (exposed for tests and tools)
// ------------------------------------------------------------------------------------------------

struct SweepCase {
  std::size_t index = 0;               ///< position in the Cartesian product (0-based)
  std::vector<std::string> values;     ///< one label per swept key ("0.5", "1000", "stokes")
  std::vector<std::string> overrides;  ///< every "key=value" applied to the base ([set] then grid)
  std::string dir_name;                ///< "particles.aspect_ratio=0.5__run.seed=1" (sanitised)
  Config config;  ///< the resolved, validated config (run.threads not yet chosen)
};

struct SweepPlan {
  std::filesystem::path sweep_file;  ///< as given
  std::filesystem::path base_file;   ///< absolute
  std::filesystem::path out;         ///< output folder (absolute)
  std::vector<std::string> keys;     ///< swept keys, in file order
  bool sets_threads = false;         ///< the sweep file itself sets run.threads
  std::vector<SweepCase> cases;      ///< the Cartesian product, last key fastest
};

/// Reads and validates the sweep file; `out` overrides its `out`. Throws ConfigError.
SweepPlan load_sweep(const std::filesystem::path& sweep_file,
                     const std::optional<std::filesystem::path>& out = std::nullopt);

// ------------------------------------------------------------------------------------------------
// Result tables
// ------------------------------------------------------------------------------------------------

/// The summary.json figures of results.csv, in column order.
const std::vector<std::string>& sweep_figures();

struct ResultsRow {
  std::vector<std::string> keys;               ///< swept values (labels), as key_columns
  std::vector<std::optional<double>> figures;  ///< as sweep_figures(); nullopt = null/missing
  std::string case_dir;                        ///< the case's folder name
};

struct ResultsTable {
  std::vector<std::string> key_columns;  ///< the swept dotted keys
  std::vector<ResultsRow> rows;
};

struct MeanRow {
  std::vector<std::string> keys;            ///< the group's values of MeanTable::key_columns
  std::int64_t n_seeds = 0;                 ///< rows in the group
  std::vector<std::optional<double>> mean;  ///< per figure, over the group's non-null values
  /// Standard error of the mean: sample standard deviation (n - 1) / sqrt(n); nullopt when
  /// fewer than two non-null values.
  std::vector<std::optional<double>> sem;
};

struct MeanTable {
  std::vector<std::string> key_columns;  ///< ResultsTable's minus the seed key
  std::vector<MeanRow> rows;             ///< groups in order of first appearance
};

/// Groups the rows whose values of every key column except `seed_key` are equal and averages
/// each figure over the group. Without a `seed_key` column every row is its own group.
MeanTable mean_over_seeds(const ResultsTable& table, std::string_view seed_key = "run.seed");

/// results.csv: key columns, the figures, then `case`; null as an empty field; settled as 1/0.
void write_results_csv(const ResultsTable& table, const std::filesystem::path& path);

/// results_mean.csv: key columns, n_seeds, then <figure>_mean,<figure>_sem for each figure.
void write_results_mean_csv(const MeanTable& table, const std::filesystem::path& path);

}  // namespace sedpack
