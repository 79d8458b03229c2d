// How fast a bed still compacts (docs/PHYSICS.md section 11, "Compaction"): the run driver
// records the mean height h of the mobile grains above the bed's bottom (the top of the fixed
// base layer, or the floor) at every series.csv row and measures how much h fell over the last
// doubling of the run's simulated time:
//
//   p = |h(t_old) - h(t)| / h(t) * ln 2 / ln(t / t_old)
//
// with t_old the latest recorded row at or before t / 2 (the factor makes up for t_old a row
// short of t / 2; for h = h0 - A ln t, p = A ln 2 / h(t) exactly, whatever the rows). A window of
// a whole doubling spans the intermittent rearrangements of a creeping bed, and it is the time
// reversed of the continuation check (a run continued for as long again). A bed compacting
// uniformly keeps Phi * h about constant, so p is the relative rise of Phi it went through.
// `run.settle_compaction` bounds p; summary.json reports it for every run.
#pragma once

#include <cmath>
#include <cstddef>
#include <optional>
#include <vector>

namespace sedpack {

class CompactionWindow {
 public:
  /// The window is the last `kWindow` of the run's simulated time: its last doubling.
  static constexpr double kWindow = 0.5;

  /// Records the mean height `h` [m] at simulated time `t` [s]. Rows at t <= 0 (the initial
  /// state, where ln(t / t_old) has no meaning) and rows not later than the last are not kept.
  void add(double t, double h) {
    if (!(t > 0.0) || (!t_.empty() && !(t > t_.back()))) return;
    t_.push_back(t);
    h_.push_back(h);
    // Keep the latest row at or before (1 - kWindow) t and every row after it.
    const double start = (1.0 - kWindow) * t;
    std::size_t first = 0;
    while (first + 1 < t_.size() && t_[first + 1] <= start) ++first;
    if (first > 0) {
      t_.erase(t_.begin(), t_.begin() + static_cast<std::ptrdiff_t>(first));
      h_.erase(h_.begin(), h_.begin() + static_cast<std::ptrdiff_t>(first));
    }
  }

  /// The relative fall of the mean height over the last doubling of t, or nothing while the
  /// rows do not yet reach back to (1 - kWindow) t or the mean height is not positive.
  [[nodiscard]] std::optional<double> per_doubling() const {
    if (t_.size() < 2) return std::nullopt;
    const double t = t_.back(), h = h_.back();
    const double t_old = t_.front(), h_old = h_.front();
    if (t_old > (1.0 - kWindow) * t || !(h > 0.0)) return std::nullopt;
    return std::abs(h_old - h) / h * std::log(2.0) / std::log(t / t_old);
  }

  /// Whether the rows are well formed (a crafted checkpoint may hold anything).
  [[nodiscard]] bool consistent() const {
    if (t_.size() != h_.size()) return false;
    for (std::size_t k = 0; k < t_.size(); ++k) {
      if (!std::isfinite(t_[k]) || !std::isfinite(h_[k]) || !(t_[k] > 0.0)) return false;
      if (k > 0 && !(t_[k] > t_[k - 1])) return false;
    }
    return true;
  }

  [[nodiscard]] std::size_t rows() const { return t_.size(); }

  template <class Ar>
  void archive(Ar& ar) {
    ar(t_);
    ar(h_);
  }

 private:
  std::vector<double> t_;  ///< [s] simulated time of each kept row, increasing
  std::vector<double> h_;  ///< [m] mean height of the mobile grains above the bed's bottom there
};

}  // namespace sedpack
