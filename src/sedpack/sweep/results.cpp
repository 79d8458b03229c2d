// The sweep's results (see sweep.hpp and docs/SWEEP.md, "Results"): every case's summary.json
// merged into results.csv and results_mean.csv (mean and standard error over seeds), cases.csv,
// and the figures drawn by scripts/plot_sweep.py.
#include <fmt/format.h>

#include <cmath>
#include <map>
#include <optional>
#include <stdexcept>

#include "sedpack/config/config.hpp"
#include "sedpack/io/atomic_file.hpp"
#include "sedpack/io/build_info.hpp"
#include "sedpack/io/process.hpp"
#include "sedpack/io/scripts.hpp"
#include "sedpack/sweep/internal.hpp"

namespace sedpack {
namespace sweep_detail {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::string opt_field(const std::optional<double>& v) {
  return v ? number_label(*v) : "";
}

void make_figures(const SweepPlan& plan, const fs::path& binary, bool quiet,
                  const std::vector<fs::path>& summaries) {
  constexpr const char* kPython = "/usr/bin/python3";
  if (!fs::exists(kPython)) {
    if (!quiet) say("sweep: no /usr/bin/python3: figures skipped (scripts/plot_sweep.py OUT)");
    return;
  }
  const auto script = find_script(binary, "plot_sweep.py");
  if (!script) {
    say(
        fmt::format("warning: plot_sweep.py not found beside {} nor in its share/sedpack: "
                    "figures skipped",
                    binary.string()));
    return;
  }
  const fs::path log = plan.out / "plot.log";
  std::error_code ec;
  fs::remove(log, ec);
  int code = 0;
  try {
    // plot_sweep.py reads the keys the sweep does not vary from a case's summary.json: it looks
    // in the --summaries folders too when OUT holds no case folders.
    std::vector<std::string> args = {kPython, script->string(), plan.out.string()};
    for (const auto& d : summaries) {
      args.emplace_back("--summaries");
      args.push_back(d.string());
    }
    code = wait_for_child(spawn_child(args, {log}));
  } catch (const std::runtime_error& e) {
    say(fmt::format("warning: figures skipped: {}", e.what()));
    return;
  }
  if (code != 0) {
    say(fmt::format("warning: figures failed ({} exited with {}); last lines of {}:\n{}",
                    script->string(), code, log.string(), tail_lines(log, 8)));
  } else if (!quiet) {
    say(fmt::format("sweep: figures written to {}", plan.out.string()));
  }
}

}  // namespace

std::optional<double> figure_of(const json& s, const std::string& name) {
  if (!s.contains(name)) return std::nullopt;
  const json& v = s[name];
  if (v.is_boolean()) return v.get<bool>() ? 1.0 : 0.0;
  if (v.is_number()) return v.get<double>();
  return std::nullopt;
}

std::string case_label(const SweepPlan& plan, const SweepCase& c) {
  std::string out;
  for (std::size_t k = 0; k < plan.keys.size(); ++k) {
    if (k) out += ' ';
    out += plan.keys[k] + "=" + c.values[k];
  }
  return out.empty() ? "(the base config)" : out;
}

void write_cases_csv(const SweepPlan& plan) {
  write_file_atomically(plan.out / "cases.csv", [&](std::ostream& os) {
    os << "index,case";
    for (const auto& k : plan.keys) os << ',' << csv_field(k);
    os << '\n';
    for (const auto& c : plan.cases) {
      os << c.index << ',' << csv_field(c.dir_name);
      for (const auto& v : c.values) os << ',' << csv_field(v);
      os << '\n';
    }
  });
}

namespace {
void warn_stale(const fs::path& dir) {
  say(
      fmt::format("warning: {}: summary.json is older than checkpoint.bin (the run went on after "
                  "it): not collected",
                  dir.string()));
}
}  // namespace

std::optional<fs::path> kept_summary(const std::vector<fs::path>& summaries, const SweepCase& c) {
  for (const auto& d : summaries) {
    const fs::path dir = d / c.dir_name;
    if (!fs::exists(dir / kSummary)) continue;
    std::string error;
    const auto s = read_summary(dir, &error);
    if (!s) throw ConfigError(error.empty() ? dir.string() + ": unreadable summary.json" : error);
    if (!s->contains("config")) {
      throw ConfigError(fmt::format(
          "{}: summary.json holds no config to check against the case's; drop the folder "
          "from --summaries",
          dir.string()));
    }
    if (inspect_case(dir, c.config) != CaseState::Done) {
      warn_stale(dir);
      continue;
    }
    return dir;
  }
  return std::nullopt;
}

namespace {

/// The build a summary.json names (its "build", docs/FORMATS.md) as a build_label, or nullopt
/// for a summary that names none (written before summaries carried it) or names it badly.
std::optional<std::string> summary_build(const json& s) {
  const auto b = s.find("build");
  if (b == s.end() || !b->is_object()) return std::nullopt;
  const auto text = [&](const char* key) -> std::string {
    const auto v = b->find(key);
    return v != b->end() && v->is_string() ? v->get<std::string>() : std::string("?");
  };
  const std::string commit = text("commit");
  const std::string compiler = text("compiler");
  const std::string flags = text("flags");
  const auto d = b->find("dirty");
  BuildInfo info;
  info.commit = commit;
  info.dirty = d != b->end() && d->is_boolean() && d->get<bool>();
  info.compiler = compiler;
  info.flags = flags;
  return build_label(info);
}

/// The warning for a table whose cases come from more than one build, or "" when they do not:
/// one chaotic trajectory differs from another build's in every digit, so a table should hold
/// one build's cases (docs/SWEEP.md, "Results").
std::string mixed_builds_warning(const std::map<std::string, std::size_t>& builds,
                                 std::size_t unrecorded) {
  if (builds.size() < 2) return {};
  std::string parts;
  for (const auto& [label, n] : builds) {
    parts += fmt::format("{}{} from {}", parts.empty() ? "" : ", ", n, label);
  }
  return fmt::format(
      "warning: the table mixes {} builds: {}{}; a chaotic run differs between builds, so "
      "compare cases of one build",
      builds.size(), parts,
      unrecorded ? fmt::format(" ({} more name no build)", unrecorded) : std::string());
}

}  // namespace

std::size_t collect(const SweepPlan& plan, const fs::path& binary, bool quiet,
                    const std::vector<fs::path>& summaries) {
  // Where each case's summary is, decided (and every folder taken from `summaries` checked)
  // before anything is written: a mismatched folder throws with the tables untouched. A folder
  // counts only when inspect_case finds it finished: a summary.json older than the folder's
  // checkpoint describes a state the run has since continued from.
  std::vector<std::optional<fs::path>> source(plan.cases.size());
  std::size_t borrowed = 0;
  for (std::size_t k = 0; k < plan.cases.size(); ++k) {
    const auto& c = plan.cases[k];
    const fs::path own = plan.out / c.dir_name;
    if (fs::exists(own / kSummary)) {
      if (inspect_case(own, c.config) == CaseState::Done) {
        source[k] = own;
        continue;
      }
      warn_stale(own);
    }
    source[k] = kept_summary(summaries, c);
    if (source[k]) ++borrowed;
  }
  fs::create_directories(plan.out);
  write_cases_csv(plan);
  ResultsTable table;
  table.key_columns = plan.keys;
  std::size_t missing = 0;
  std::map<std::string, std::size_t> builds;  // build_label -> cases
  std::size_t unrecorded = 0;                 // cases whose summary names no build
  for (std::size_t k = 0; k < plan.cases.size(); ++k) {
    const auto& c = plan.cases[k];
    std::string error;
    const auto s = source[k] ? read_summary(*source[k], &error) : std::nullopt;
    if (!s) {
      if (!error.empty()) say("warning: " + error);
      ++missing;
      continue;
    }
    if (const auto b = summary_build(*s)) {
      ++builds[*b];
    } else {
      ++unrecorded;
    }
    ResultsRow row;
    row.keys = c.values;
    row.case_dir = c.dir_name;
    for (const auto& f : sweep_figures()) row.figures.push_back(figure_of(*s, f));
    table.rows.push_back(std::move(row));
  }
  if (const std::string w = mixed_builds_warning(builds, unrecorded); !w.empty()) say(w);
  write_results_csv(table, plan.out / "results.csv");
  write_results_mean_csv(mean_over_seeds(table), plan.out / "results_mean.csv");
  if (!quiet || missing) {
    say(fmt::format("sweep: {} of {} cases collected into {}{}{}", table.rows.size(),
                    plan.cases.size(), (plan.out / "results.csv").string(),
                    borrowed ? fmt::format(" ({} from --summaries)", borrowed) : "",
                    missing ? fmt::format(" ({} have no summary.json yet)", missing) : ""));
  }
  if (!table.rows.empty()) make_figures(plan, binary, quiet, summaries);
  return missing;
}

}  // namespace sweep_detail

namespace fs = std::filesystem;
using sweep_detail::csv_field;
using sweep_detail::opt_field;

const std::vector<std::string>& sweep_figures() {
  static const std::vector<std::string> f = {"packing_fraction",
                                             "contact_number",
                                             "contact_number_no_rattlers",
                                             "chi",
                                             "s2",
                                             "qzz",
                                             "settled",
                                             "sim_time",
                                             "wall_seconds",
                                             "n_particles",
                                             "n_in_slab"};
  return f;
}

MeanTable mean_over_seeds(const ResultsTable& table, std::string_view seed_key) {
  MeanTable m;
  std::vector<std::size_t> kept;  // indices of the grouping columns
  for (std::size_t k = 0; k < table.key_columns.size(); ++k) {
    if (table.key_columns[k] != seed_key) {
      kept.push_back(k);
      m.key_columns.push_back(table.key_columns[k]);
    }
  }
  const bool has_seed = kept.size() != table.key_columns.size();
  std::vector<std::vector<std::size_t>> groups;
  std::map<std::vector<std::string>, std::size_t> group_of;
  for (std::size_t r = 0; r < table.rows.size(); ++r) {
    std::vector<std::string> key;
    key.reserve(kept.size() + 1);
    for (const std::size_t k : kept) key.push_back(table.rows[r].keys.at(k));
    if (!has_seed) key.push_back(std::to_string(r));  // every row its own group
    const auto [it, inserted] = group_of.emplace(key, groups.size());
    if (inserted) groups.emplace_back();
    groups[it->second].push_back(r);
  }
  const std::size_t n_fig = sweep_figures().size();
  for (const auto& g : groups) {
    MeanRow row;
    for (const std::size_t k : kept) row.keys.push_back(table.rows[g.front()].keys.at(k));
    row.n_seeds = static_cast<std::int64_t>(g.size());
    for (std::size_t f = 0; f < n_fig; ++f) {
      std::vector<double> x;
      for (const std::size_t r : g) {
        const auto& v = table.rows[r].figures.at(f);
        if (v) x.push_back(*v);
      }
      if (x.empty()) {
        row.mean.emplace_back();
        row.sem.emplace_back();
        continue;
      }
      double sum = 0;
      for (const double v : x) sum += v;
      const double n = static_cast<double>(x.size());
      const double mean = sum / n;
      row.mean.emplace_back(mean);
      if (x.size() < 2) {
        row.sem.emplace_back();
        continue;
      }
      double ss = 0;  // two-pass: no cancellation for values with a large common offset
      for (const double v : x) ss += (v - mean) * (v - mean);
      row.sem.emplace_back(std::sqrt(ss / (n - 1.0)) / std::sqrt(n));
    }
    m.rows.push_back(std::move(row));
  }
  return m;
}

void write_results_csv(const ResultsTable& table, const fs::path& path) {
  write_file_atomically(path, [&](std::ostream& os) {
    std::string line;
    for (const auto& k : table.key_columns) line += csv_field(k) + ",";
    for (const auto& f : sweep_figures()) line += f + ",";
    os << line << "case\n";
    for (const auto& r : table.rows) {
      line.clear();
      for (const auto& v : r.keys) line += csv_field(v) + ",";
      for (const auto& v : r.figures) line += opt_field(v) + ",";
      os << line << csv_field(r.case_dir) << '\n';
    }
  });
}

void write_results_mean_csv(const MeanTable& table, const fs::path& path) {
  write_file_atomically(path, [&](std::ostream& os) {
    std::string line;
    for (const auto& k : table.key_columns) line += csv_field(k) + ",";
    line += "n_seeds";
    for (const auto& f : sweep_figures()) line += fmt::format(",{}_mean,{}_sem", f, f);
    os << line << '\n';
    for (const auto& r : table.rows) {
      line.clear();
      for (const auto& v : r.keys) line += csv_field(v) + ",";
      line += std::to_string(r.n_seeds);
      for (std::size_t f = 0; f < r.mean.size(); ++f) {
        line += fmt::format(",{},{}", opt_field(r.mean[f]), opt_field(r.sem[f]));
      }
      os << line << '\n';
    }
  });
}

}  // namespace sedpack
