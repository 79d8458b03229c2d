// How fast a bed still compacts (docs/PHYSICS.md section 11, "Compaction"): the run driver
// records the mean height of the mobile grains above the bed's bottom (the top of the fixed base
// layer, or the floor) at every series.csv row and
// projects, from the last tenth of the run's simulated time, how much that mean height would
// fall over a doubling of the time if the bed kept creeping as it does (a creep that is steady
// in log t, the slow densification of a frictionless bed; a creep that slows down falls by
// less). `run.settle_compaction` bounds that projection; summary.json reports it for every run.
//
//   p = |h(t_old) - h(t)| / h(t) * ln 2 / ln(t / t_old)
//
// with t_old the latest recorded row at or before 0.9 t. For h = h0 - A ln t, p = A ln 2 / h(t)
// exactly, whatever the rows. A bed compacting uniformly keeps the fraction Phi * h roughly
// constant, so p is the relative rise of Phi to expect when the run is continued for as long
// again.
#pragma once

#include <cmath>
#include <cstddef>
#include <optional>
#include <vector>

namespace sedpack {

class CompactionWindow {
 public:
  /// The window is the last `kWindow` of the run's simulated time.
  static constexpr double kWindow = 0.1;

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

  /// The projected relative fall of the mean height over a doubling of t, or nothing while the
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
