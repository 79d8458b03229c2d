// The stages of a sedimentation run and the time spent in each (docs/PERFORMANCE.md, "Time to a
// packing"): the run driver and bench/time_to_packing classify every series interval by the
// state at its end and add its simulated time, wall time and steps to that stage.
//
//   fall           no mobile grain has touched anything yet
//   arrival        some have, not yet all of them at once
//   consolidation  every mobile grain has been in contact at one series row, but not every
//                  one meets the static criterion
//   settle_wait    every mobile grain meets the static criterion (the run stops once that has
//                  held for run.settle_time, with run.settle_compaction once the compaction
//                  bound holds too)
//
// Fall and arrival are entered once (a stage is never re-entered from a later one, except that a
// packing that stops meeting the criterion goes back from settle_wait to consolidation).
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <string_view>

#include "sedpack/engine/engine.hpp"

namespace sedpack {

enum class Stage : int { Fall = 0, Arrival, Consolidation, SettleWait, Count };

inline constexpr std::array<std::string_view, 4> kStageNames = {"fall", "arrival", "consolidation",
                                                                "settle_wait"};

/// Time per stage; trivially copyable (archived raw in the checkpoint's driver state).
struct StageTimes {
  double sim[4] = {};   ///< [s] simulated time
  double wall[4] = {};  ///< [s] wall time
  std::int64_t steps[4] = {};
  std::int32_t reached = 0;  ///< the furthest of fall, arrival, consolidation reached so far

  /// The stage of a state with diagnostics d (n_mobile mobile grains), given the stages reached.
  [[nodiscard]] Stage classify(const StepDiagnostics& d, std::int64_t n_mobile) {
    if (n_mobile > 0 && d.settled == n_mobile) return Stage::SettleWait;
    int s = reached;
    if (d.in_contact > 0) s = std::max(s, static_cast<int>(Stage::Arrival));
    if (n_mobile > 0 && d.in_contact == n_mobile) {
      s = std::max(s, static_cast<int>(Stage::Consolidation));
    }
    reached = s;
    return static_cast<Stage>(s);
  }
  /// Adds an interval that ended in stage s.
  void add(Stage s, double sim_seconds, double wall_seconds, std::int64_t n_steps) {
    const auto i = static_cast<int>(s);
    sim[i] += sim_seconds;
    wall[i] += wall_seconds;
    steps[i] += n_steps;
  }
};

}  // namespace sedpack
