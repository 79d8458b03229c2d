// The compaction window (src/sedpack/engine/compaction.hpp, docs/PHYSICS.md section 11,
// "Compaction"): its projection against the closed form of a creep steady in log t, the window's
// reach and its archive.
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>

#include "sedpack/engine/archive.hpp"
#include "sedpack/engine/compaction.hpp"

using namespace sedpack;

namespace {

// h = h0 - A ln t, sampled every `interval` from `interval` to `t_end`.
CompactionWindow log_creep(double h0, double a, double interval, double t_end) {
  CompactionWindow w;
  for (int k = 1; k * interval <= t_end + 1e-12; ++k) {
    const double t = k * interval;
    w.add(t, h0 - a * std::log(t));
  }
  return w;
}

}  // namespace

// For h = h0 - A ln t the projection is A ln 2 / h(t) whatever the rows: the fall over a doubling.
TEST(Compaction, ALogCreepProjectsItsFallOverADoubling) {
  const double h0 = 0.012, a = 4e-5, t = 10.0;
  for (const double interval : {1e-3, 8e-3, 0.25}) {
    const CompactionWindow w = log_creep(h0, a, interval, t);
    const auto p = w.per_doubling();
    ASSERT_TRUE(p.has_value()) << interval;
    const double h = h0 - a * std::log(t);
    EXPECT_NEAR(*p, a * std::log(2.0) / h, 1e-12) << interval;
    // The fall over the doubling itself, from the closed form, is the same number.
    EXPECT_NEAR(*p, (h - (h0 - a * std::log(2.0 * t))) / h, 1e-12);
  }
}

// A bed at rest projects no compaction; a rising bed (an expansion) counts like a fall.
TEST(Compaction, ARestingBedProjectsZeroAndARisingOneCounts) {
  CompactionWindow still;
  for (int k = 1; k <= 1000; ++k) still.add(k * 1e-2, 0.01);
  EXPECT_EQ(still.per_doubling().value(), 0.0);
  const CompactionWindow rising = log_creep(0.01, -2e-5, 1e-2, 10.0);
  const double h = 0.01 + 2e-5 * std::log(10.0);
  EXPECT_NEAR(rising.per_doubling().value(), 2e-5 * std::log(2.0) / h, 1e-12);
}

// The window keeps the latest row at or before t / 2 and the rows after it, no more: its size
// is bounded by the window, not by the run's length.
TEST(Compaction, TheWindowKeepsTheLastDoublingOfTheRun) {
  const CompactionWindow w = log_creep(0.01, 1e-5, 0.25, 20.0);
  // Rows from 10.0 s (20 / 2) to 20.0 s every 0.25 s: 41 rows.
  EXPECT_EQ(w.rows(), 41u);
  // Until the rows reach back to t / 2 there is no projection: one row, or a window resumed
  // late.
  CompactionWindow one;
  one.add(5.0, 0.01);
  EXPECT_FALSE(one.per_doubling().has_value());
  CompactionWindow late;
  late.add(5.0, 0.01);
  late.add(9.9, 0.0099);  // 9.9 / 2 = 4.95 < 5.0: the oldest row is too recent
  EXPECT_FALSE(late.per_doubling().has_value());
  late.add(10.1, 0.0098);  // 10.1 / 2 = 5.05 >= 5.0
  EXPECT_TRUE(late.per_doubling().has_value());
  // Rows at t <= 0 and rows not after the last are not kept.
  CompactionWindow w0;
  w0.add(0.0, 0.01);
  w0.add(1.0, 0.01);
  w0.add(1.0, 0.02);
  w0.add(0.5, 0.02);
  EXPECT_EQ(w0.rows(), 1u);
}

// The window is part of the checkpoint: archived and read back it projects the same bits, and a
// crafted one with times out of order is caught by consistent().
TEST(Compaction, TheWindowArchivesBitForBitAndACraftedOneIsRefused) {
  const CompactionWindow w = log_creep(0.01, 3e-5, 1e-3, 3.0);
  std::stringstream ss;
  ArchiveWriter out(ss);
  CompactionWindow copy = w;
  copy.archive(out);
  CompactionWindow back;
  ArchiveReader in(ss, out.bytes());
  back.archive(in);
  EXPECT_EQ(back.rows(), w.rows());
  EXPECT_EQ(back.per_doubling().value(), w.per_doubling().value());
  EXPECT_TRUE(back.consistent());

  std::vector<double> t = {1.0, 0.5}, h = {0.01, 0.01};
  std::stringstream bad;
  ArchiveWriter bw(bad);
  bw(t);
  bw(h);
  CompactionWindow crafted;
  ArchiveReader br(bad, bw.bytes());
  crafted.archive(br);
  EXPECT_FALSE(crafted.consistent());
}
