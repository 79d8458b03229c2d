// Time to a packing (docs/PERFORMANCE.md, "Time to a packing"): runs one case from its config to
// the static end state (or run.max_time) with the engine's phase timers, and prints the wall
// time of each stage of the run (engine/stages.hpp) split by phase, with the grain-steps per
// second of each stage, the share of grains asleep at its end and the mean share on long steps,
// and where the grains that cost a full step are: the mean share of the mobile grains in the bed
// (joined to the base through a chain of contacts) and in clusters that touch nothing below
// (grains in contact that fall together; neither method acts on them).
//
//   build/bench/time_to_packing CONFIG.toml [--set key=value ...] [--every SECONDS]
//
// The stage of each series interval is found exactly as `sedpack run` finds it (the same
// StageTimes, the same static criterion at the same rows), so the table splits the wall time
// that the run itself reports. Quiescent fluid only (the engine type carries the timers).
#include <fmt/format.h>
#include <omp.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "sedpack/config/config.hpp"
#include "sedpack/engine/factory.hpp"
#include "sedpack/engine/stages.hpp"
#include "sedpack/setup/initial_state.hpp"

using namespace sedpack;

namespace {

using TimedEngine = Engine<LinearSpringDashpot, QuiescentFluid, PhaseTimers>;
constexpr int kPhases = static_cast<int>(Phase::Count);
constexpr int kStages = static_cast<int>(Stage::Count);

/// Mobile grains in the bed (joined to the floor or a fixed grain through a chain of contacts)
/// and in contact but not in the bed (clusters falling together), by a union-find over the
/// contact network; node n stands for the floor and every fixed grain.
struct Where {
  std::int64_t bed = 0;
  std::int64_t clusters = 0;
};
Where where_grains(const Grains& g, const ContactList& contacts) {
  const auto n = static_cast<std::int64_t>(g.size());
  std::vector<std::int64_t> parent(static_cast<std::size_t>(n + 1));
  std::vector<char> touching(static_cast<std::size_t>(n), 0);
  for (std::int64_t k = 0; k <= n; ++k) parent[k] = k < n && g.fixed[k] ? n : k;
  const auto find = [&](std::int64_t k) {
    while (parent[k] != k) k = parent[k] = parent[parent[k]];
    return k;
  };
  for (const ContactRecord& c : contacts) {
    touching[c.i] = 1;
    if (c.j >= 0) touching[c.j] = 1;
    const std::int64_t a = find(c.i), b = find(c.j < 0 ? n : c.j);
    if (a != b) parent[std::min(a, b)] = std::max(a, b);  // n, the largest, stays a root
  }
  Where w;
  for (std::int64_t k = 0; k < n; ++k) {
    if (g.fixed[k]) continue;
    if (find(k) == n) {
      ++w.bed;
    } else if (touching[k]) {
      ++w.clusters;
    }
  }
  return w;
}

double mean_of(double sum, std::int64_t rows) {
  return rows > 0 ? 100.0 * sum / static_cast<double>(rows) : 0.0;
}

int usage() {
  std::fprintf(stderr,
               "usage: time_to_packing CONFIG.toml [--set key=value ...] [--every SECONDS]\n");
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) return usage();
  std::vector<std::string> sets;
  double every = 0.0;  // > 0: a line per `every` seconds of simulated time as well
  for (int k = 2; k < argc; ++k) {
    if (std::strcmp(argv[k], "--set") == 0 && k + 1 < argc) {
      sets.emplace_back(argv[++k]);
    } else if (std::strcmp(argv[k], "--every") == 0 && k + 1 < argc) {
      every = std::atof(argv[++k]);
      if (!(every > 0.0)) return usage();
    } else {
      return usage();
    }
  }
  try {
    const Config cfg = load_config(argv[1], sets);
    if (cfg.fluid.model != FluidModel::Quiescent) {
      std::fprintf(stderr, "time_to_packing: quiescent fluid only\n");
      return 2;
    }
    omp_set_num_threads(cfg.run.threads > 0 ? cfg.run.threads : omp_get_num_procs());
    Grains g = make_initial_state(cfg);
    const TimeStepInfo ts = auto_time_step(g, cfg.contact, cfg.run.steps_per_collision);
    const double dt = cfg.run.time_step > 0 ? cfg.run.time_step : ts.dt;
    const EngineSettings s = make_engine_settings(cfg, dt);
    std::int64_t n_mobile = 0;
    for (std::size_t k = 0; k < g.size(); ++k) n_mobile += g.fixed[k] ? 0 : 1;
    TimedEngine e(std::move(g), s, make_contact_law(cfg),
                  QuiescentFluid(cfg.fluid.density, s.gravity));
    const SettleCriterion crit{cfg.run.settle_force_ratio, cfg.run.settle_torque_ratio,
                               cfg.run.settle_speed};
    const auto n_series = std::max<std::int64_t>(1, std::llround(cfg.output.series_interval / dt));
    StageTimes st;
    double phase[kStages][kPhases] = {};
    double asleep_end[kStages] = {};
    double long_sum[kStages] = {};
    double bed_sum[kStages] = {};
    double cluster_sum[kStages] = {};
    double iv_long = 0.0, iv_bed = 0.0, iv_cluster = 0.0, iv_wall = 0.0, iv_start = 0.0;
    std::int64_t iv_rows = 0;
    if (every > 0.0) {
      std::printf("%9s %9s %8s %8s %8s\n", "t [s]", "wall [s]", "long", "bed", "cluster");
    }
    std::int64_t rows[kStages] = {};
    double settle_since = -1.0;
    using Clock = std::chrono::steady_clock;
    e.refresh_forces();
    auto row_wall = Clock::now();
    double row_time = 0.0;
    std::int64_t row_steps = 0;
    double last_phase[kPhases] = {};
    bool settled = false;
    while (e.time() < cfg.run.max_time - 0.5 * dt) {
      e.step();
      if (e.steps() % n_series != 0) continue;
      e.synchronize();
      const StepDiagnostics d = e.diagnostics(crit);
      const auto now = Clock::now();
      const Stage stage = st.classify(d, n_mobile);
      const auto i = static_cast<int>(stage);
      st.add(stage, e.time() - row_time, std::chrono::duration<double>(now - row_wall).count(),
             e.steps() - row_steps);
      for (int p = 0; p < kPhases; ++p) {
        const double sec = e.phase_timers().seconds[p];
        phase[i][p] += sec - last_phase[p];
        last_phase[p] = sec;
      }
      const auto share = [n_mobile](std::int64_t count) {
        return static_cast<double>(count) / static_cast<double>(n_mobile);
      };
      const Where w = where_grains(e.grains(), e.contact_network());
      asleep_end[i] = share(d.asleep);
      long_sum[i] += share(d.long_steps);
      bed_sum[i] += share(w.bed);
      cluster_sum[i] += share(w.clusters);
      if (every > 0.0) {
        iv_long += share(d.long_steps);
        iv_bed += share(w.bed);
        iv_cluster += share(w.clusters);
        iv_wall += std::chrono::duration<double>(now - row_wall).count();
        ++iv_rows;
        if (e.time() - iv_start >= every - 0.5 * dt) {
          std::printf("%9.4g %9.4g %7.0f%% %7.0f%% %7.0f%%\n", e.time(), iv_wall,
                      mean_of(iv_long, iv_rows), mean_of(iv_bed, iv_rows),
                      mean_of(iv_cluster, iv_rows));
          std::fflush(stdout);
          iv_long = iv_bed = iv_cluster = iv_wall = 0.0;
          iv_rows = 0;
          iv_start = e.time();
        }
      }
      ++rows[i];
      row_wall = Clock::now();  // the classification above is the bench's, not the run's, time
      row_time = e.time();
      row_steps = e.steps();
      if (d.settled == n_mobile) {
        if (settle_since < 0.0) settle_since = e.time();
        if (e.time() - settle_since >= cfg.run.settle_time - 0.5 * dt) {
          settled = true;
          break;
        }
      } else {
        settle_since = -1.0;
      }
    }
    std::printf(
        "%s: %lld mobile grains, dt = %.3g s, %d threads, sleep %s, long steps %s; %s after "
        "%.4g s\n",
        argv[1], static_cast<long long>(n_mobile), dt, omp_get_max_threads(),
        cfg.run.sleep ? "on" : "off",
        cfg.run.multirate ? fmt::format("{} steps", cfg.run.multirate_steps).c_str() : "off",
        settled ? "settled" : "stopped", e.time());
    std::printf("%-14s %9s %9s %12s %9s %9s %9s %9s %9s %8s %8s %8s %8s\n", "stage", "sim [s]",
                "wall [s]", "grain-st/s", "neighb", "pairs", "gather", "integr", "other", "asleep",
                "long", "bed", "cluster");
    double total_wall = 0.0;
    for (int i = 0; i < kStages; ++i) {
      total_wall += st.wall[i];
      double timed = 0.0;
      for (int p = 0; p < kPhases; ++p) timed += phase[i][p];
      const double rate = st.wall[i] > 0 ? static_cast<double>(st.steps[i]) *
                                               static_cast<double>(n_mobile) / st.wall[i]
                                         : 0.0;
      std::printf(
          "%-14s %9.4g %9.4g %12.3g %9.3g %9.3g %9.3g %9.3g %9.3g %7.0f%% %7.0f%% %7.0f%% "
          "%7.0f%%\n",
          std::string(kStageNames[i]).c_str(), st.sim[i], st.wall[i], rate,
          phase[i][static_cast<int>(Phase::Neighbour)], phase[i][static_cast<int>(Phase::PairLoop)],
          phase[i][static_cast<int>(Phase::Gather)],
          phase[i][static_cast<int>(Phase::Integrate)] + phase[i][static_cast<int>(Phase::Shapes)],
          st.wall[i] - timed, 100.0 * asleep_end[i], mean_of(long_sum[i], rows[i]),
          mean_of(bed_sum[i], rows[i]), mean_of(cluster_sum[i], rows[i]));
    }
    std::printf("total wall %.4g s\n", total_wall);
  } catch (const std::exception& ex) {
    std::fprintf(stderr, "time_to_packing: %s\n", ex.what());
    return 2;
  }
  return 0;
}
