// Engine benchmarks (docs/PERFORMANCE.md, "Engine"). Run by scripts/bench.sh.
//
//   Bed/threads:T                 case (a): the settled bed of 1000 grains (alpha = 0.5,
//                                 r_v = 2 mm, width 12 b = 38.1 mm, mu = 1000, eta = 1 Pa s,
//                                 k_n = 1e5 N/m, floor base), a fixed number of steps from the
//                                 cached settled state, T OpenMP threads.
//   Scaling/grains:N/threads:T    the same bed tiled laterally (nx x ny copies in a box nx w by
//                                 ny w: 1x1, 5x2, 10x10 for 1e3, 1e4, 1e5 grains). The bed is
//                                 periodic, so every copy has the same contacts as the original.
//   BedEllipsoidShape/threads:T   the bed of Bed stepped by the engine of triaxial grains
//                                 (EllipsoidShape: 3x3 solver, no separation certificates).
//   Fall/threads:T                the random fill of case (a) falling (no contacts yet).
//   BedPairs/narrow_x2            the narrow phase as the engine runs it: two solves at a time
//                                 through the two-lane solver, the early exit on.
//   BedPairs/mid, BedPairs/narrow the pair loop of the settled bed split in two: the broad and
//                                 mid phase (bounding spheres, then capsules) over every
//                                 candidate pair, and PW (warm-started from the engine's stored
//                                 lambda) over the pairs that pass. Counters: items (pairs,
//                                 resp. PW solves), fraction (passing, resp. touching), items/s.
//
// Counters: grain_steps/s (rate), contacts and candidate pairs per grain, pair-list builds during
// the timed steps, resident memory per grain (growth of the resident set while the engine is
// built and run, /proc/self/statm: meaningful at 1e5 grains), and seconds per step of each phase
// (the engine's optional PhaseTimers, a template argument that compiles to nothing when off).
//
// The settled bed is made once and cached as a particles CSV (default: cache/ next to this
// binary; --cache_dir=DIR to change). Making it: random fill of a 80 mm column (floor base,
// seed 1), first with eta = 0.01 Pa s so that the grains fall fast (the fall at eta = 1 would
// take ~1e6 steps), then with eta = 1 Pa s until the static criterion of docs/PHYSICS.md,
// section 11, holds for 0.02 s (or 0.6 s of simulated time have passed). The velocities are
// zeroed in the cached file.
//
// BedFile/threads:T (only with --bed_file=particles.csv --bed_config=config.toml): the same
// timing from any settled packing and its config, e.g. a quick-sweep case at alpha = 0.3; a packing
// of triaxial grains (column c) is stepped by their engine (EllipsoidShape).
//
// --fingerprint prints a hash of the state after fixed steps (1 and 2 threads) from the cached
// bed and from a fresh random fill: the bitwise check used while optimising the engine.
#include <benchmark/benchmark.h>
#include <omp.h>
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include "sedpack/config/config.hpp"
#include "sedpack/contact/capsule.hpp"
#include "sedpack/contact/perram_wertheim_x2.hpp"
#include "sedpack/engine/factory.hpp"
#include "sedpack/io/particles_csv.hpp"
#include "sedpack/setup/initial_state.hpp"

using namespace sedpack;
namespace fs = std::filesystem;

namespace {

using TimedEngine = Engine<LinearSpringDashpot, QuiescentFluid, PhaseTimers>;
/// The engine of triaxial grains (EllipsoidShape), timed the same way.
using TimedEllipsoidEngine =
    Engine<LinearSpringDashpot, QuiescentFluid, PhaseTimers, EllipsoidShape>;

fs::path g_cache_dir = "cache";
fs::path g_bed_file, g_bed_config;  // --bed_file / --bed_config (the BedFile benchmark)

/// Case (a) of docs/PERFORMANCE.md, "Engine".
Config bed_config() {
  Config c;
  c.particles.count = 1000;
  c.particles.equivalent_radius = 2e-3;
  c.particles.aspect_ratio = 0.5;
  c.particles.density = 2700.0;
  const Spheroid s = Spheroid::from_equivalent_radius(2e-3, 0.5);
  c.domain.width = 12.0 * s.b;  // 38.1 mm
  c.domain.height = 0.08;
  c.domain.base = BaseKind::Floor;
  c.contact.normal_stiffness = 1e5;
  c.contact.friction = 1000.0;
  c.fluid.density = 1000.0;
  c.fluid.viscosity = 1.0;
  c.run.seed = 1;
  return c;
}

double bed_dt(const Grains& g, const Config& c) {
  return auto_time_step(g, c.contact, c.run.steps_per_collision).dt;
}

/// Runs until the static criterion holds for `hold` seconds or `t_max` passes.
void settle(QuiescentEngine& e, double hold, double t_max, const char* label) {
  const SettleCriterion crit;
  std::int64_t mobile = 0;
  for (auto f : e.grains().fixed) mobile += f ? 0 : 1;
  double since = -1.0;
  const auto every = static_cast<std::int64_t>(1e-3 / e.settings().dt) + 1;
  while (e.time() < t_max) {
    for (std::int64_t s = 0; s < every; ++s) e.step();
    const StepDiagnostics d = e.diagnostics(crit);
    if (e.steps() % (every * 50) < every) {
      std::fprintf(stderr, "  [%s] t = %.3f s, max speed %.3g m/s, settled %lld / %lld\n", label,
                   e.time(), d.max_speed, static_cast<long long>(d.settled),
                   static_cast<long long>(mobile));
    }
    if (d.settled == mobile) {
      if (since < 0.0) since = e.time();
      if (e.time() - since >= hold) return;
    } else {
      since = -1.0;
    }
  }
}

/// The settled bed of case (a), made once and cached.
const Grains& settled_bed() {
  static Grains bed = [] {
    const Config c = bed_config();
    // The name changes with the setup that makes the bed (v2: the fill numbered bottom up).
    const fs::path file = g_cache_dir / "bed1000_alpha0.5_eta1_v2.csv";
    if (fs::exists(file)) return read_particles_csv(file, c.particles.density);
    std::fprintf(stderr, "bench_engine: making the settled bed (once) -> %s\n", file.c_str());
    Grains g = make_initial_state(c);
    const double dt = bed_dt(g, c);
    Config fast = c;
    fast.fluid.viscosity = 0.01;
    QuiescentEngine fall = make_quiescent_engine(fast, std::move(g), dt);
    fall.refresh_forces();
    const SettleCriterion crit;
    while (fall.time() < 0.5) {  // until the fall is over (grains slow, most in contact)
      for (int s = 0; s < 2000; ++s) fall.step();
      const StepDiagnostics d = fall.diagnostics(crit);
      std::fprintf(stderr, "  [fall, eta 0.01] t = %.3f s, max speed %.3g m/s, contacts %lld\n",
                   fall.time(), d.max_speed, static_cast<long long>(d.contacts));
      if (fall.time() > 0.05 && d.max_speed < 0.05) break;
    }
    QuiescentEngine rest = make_quiescent_engine(c, std::move(fall.grains()), dt);
    rest.refresh_forces();
    settle(rest, 0.02, 0.6, "rest, eta 1");
    Grains out = rest.grains();
    for (std::size_t k = 0; k < out.size(); ++k) {
      out.v[k].setZero();
      out.w[k].setZero();
    }
    fs::create_directories(g_cache_dir);
    write_particles_csv(out, file);
    return read_particles_csv(file, c.particles.density);  // exactly what later runs load
  }();
  return bed;
}

/// nx x ny lateral copies of the periodic bed of width w.
Grains tile(const Grains& bed, int nx, int ny, double w) {
  Grains g;
  g.reserve(bed.size() * nx * ny);
  std::int64_t id = 0;
  for (int iy = 0; iy < ny; ++iy) {
    for (int ix = 0; ix < nx; ++ix) {
      for (std::size_t k = 0; k < bed.size(); ++k) {
        g.add(id++, bed.shape[k], 2700.0, bed.x[k] + Vec3(ix * w, iy * w, 0.0), bed.q[k],
              bed.fixed[k] != 0);
        g.q.back() = bed.q[k];  // bit for bit
        g.v.back() = bed.v[k];
        g.w.back() = bed.w[k];
      }
    }
  }
  g.sync_angmom_from_w();
  return g;
}

long resident_bytes() {
  std::ifstream f("/proc/self/statm");
  long pages = 0, resident = 0;
  f >> pages >> resident;
  return resident * sysconf(_SC_PAGESIZE);
}

constexpr int kWarmupSteps = 500;  // loads the tangential springs and warms PW (not timed)

/// The untimed warm-up, then the timed steps; returns the neighbour-list builds in the timed steps.
template <class E>
std::int64_t warm_up_and_time(benchmark::State& state, E& e, int warmup) {
  e.refresh_forces();
  for (int k = 0; k < warmup; ++k) e.step();
  e.reset_phase_timers();
  const std::int64_t builds0 = e.pairs().builds;
  for (auto _ : state) {
    e.step();
  }
  return e.pairs().builds - builds0;
}

/// The counters of every engine benchmark: throughput, candidate pairs and the time per step of
/// each phase; with `bed`, also the grain count and the contacts per grain.
template <class E>
void report(benchmark::State& state, E& e, double n, bool bed) {
  const double steps = static_cast<double>(state.iterations());
  state.counters["grain_steps/s"] =
      benchmark::Counter(n, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["pairs/grain"] = static_cast<double>(e.pairs().size()) / n;
  if (bed) {
    const StepDiagnostics d = e.diagnostics(SettleCriterion{});
    state.counters["grains"] = n;
    state.counters["contacts/grain"] = static_cast<double>(d.contacts) / n;
  }
  const char* names[] = {"t_neighbour", "t_shapes", "t_pairs", "t_gather", "t_integrate"};
  for (int p = 0; p < static_cast<int>(Phase::Count); ++p) {
    state.counters[names[p]] = e.phase_timers().seconds[p] / steps;  // s per step
  }
}

template <class E = TimedEngine>
void run_bed(benchmark::State& state, int nx, int ny, int warmup = kWarmupSteps) {
  const int threads = static_cast<int>(state.range(1));
  omp_set_num_threads(threads);
  const Config c = bed_config();
  const Grains& bed = settled_bed();
  const long rss0 = resident_bytes();
  Grains g = tile(bed, nx, ny, c.domain.width);
  const auto n = static_cast<double>(g.size());
  const double dt = bed_dt(g, c);
  EngineSettings s = make_engine_settings(c, dt);
  s.box = PeriodicXY{nx * c.domain.width, ny * c.domain.width};
  E e(std::move(g), s, make_contact_law(c), QuiescentFluid(c.fluid.density, s.gravity));
  const std::int64_t builds = warm_up_and_time(state, e, warmup);
  const long rss1 = resident_bytes();
  report(state, e, n, true);
  state.counters["builds"] = static_cast<double>(builds);
  state.counters["rss_B/grain"] = static_cast<double>(rss1 - rss0) / n;
}

void BM_Bed(benchmark::State& state) {
  run_bed(state, 1, 1);
}

/// The same bed stepped by the engine of triaxial grains (its spheroids through the 3x3 solver,
/// the floor by the support point, no separation certificates): what the general shape path
/// costs against the spheroids' on one and the same state.
void BM_BedEllipsoidShape(benchmark::State& state) {
  run_bed<TimedEllipsoidEngine>(state, 1, 1);
}

void BM_Scaling(benchmark::State& state) {
  const auto n = state.range(0);
  // Shorter warm-up than Bed (the springs of the cached state load within a few contact times).
  if (n == 1000) run_bed(state, 1, 1, 100);
  if (n == 10000) run_bed(state, 5, 2, 100);
  if (n == 100000) run_bed(state, 10, 10, 100);
}

/// Free fall: the random fill of case (a) (grains at rest, apart, 80 mm column) falling, the
/// other end of a sedimentation run (few candidate pairs, no contacts).
void BM_Fall(benchmark::State& state) {
  omp_set_num_threads(static_cast<int>(state.range(1)));
  const Config c = bed_config();
  static const Grains fill = make_initial_state(c);
  Grains g = fill;
  const auto n = static_cast<double>(g.size());
  TimedEngine e(g, make_engine_settings(c, bed_dt(g, c)), make_contact_law(c),
                QuiescentFluid(c.fluid.density, Vec3(0.0, 0.0, -c.fluid.gravity)));
  warm_up_and_time(state, e, kWarmupSteps);
  report(state, e, n, false);
}

/// The pair loop's phases on the settled bed, one thread, separately.
struct BedPairs {
  std::vector<OrientedSpheroid> os;
  std::vector<std::int32_t> i, j;
  std::vector<double> lambda, radius;
  std::vector<double> h, rad;
  PeriodicXY box;
  MinimumImage image;  // the engine's minimum image
  std::vector<std::uint8_t> pass;
};

const BedPairs& bed_pairs() {
  static BedPairs bp = [] {
    omp_set_num_threads(1);
    const Config c = bed_config();
    Grains g = settled_bed();
    const EngineSettings s = make_engine_settings(c, bed_dt(g, c));
    QuiescentEngine e = make_quiescent_engine(c, std::move(g), s.dt);
    e.refresh_forces();
    for (int k = 0; k < kWarmupSteps; ++k) e.step();
    BedPairs out;
    const Grains& gr = e.grains();
    out.box = s.box;
    out.image = MinimumImage(s.box);
    for (std::size_t k = 0; k < gr.size(); ++k) {
      out.os.emplace_back(gr.shape[k], gr.x[k], long_axis(gr.q[k]));
      out.radius.push_back(gr.shape[k].bounding_radius());
      out.h.push_back(gr.shape[k].capsule_half_length());
      out.rad.push_back(gr.shape[k].capsule_radius());
    }
    out.i = e.pairs().i;
    out.j = e.pairs().j;
    out.lambda = e.pairs().lambda;
    return out;
  }();
  return bp;
}

/// The same tests as the engine's pair loop, in the same order.
bool mid_pass(const BedPairs& bp, std::size_t p, Vec3& d) {
  const auto a = bp.i[p], b = bp.j[p];
  d = bp.image(bp.os[b].c - bp.os[a].c);
  const double rr = bp.radius[a] + bp.radius[b];
  return d.squaredNorm() < rr * rr && capsules_overlap(Vec3::Zero(), bp.os[a].u, bp.h[a], bp.rad[a],
                                                       d, bp.os[b].u, bp.h[b], bp.rad[b]);
}

void BM_BedPairsMid(benchmark::State& state) {
  const BedPairs& bp = bed_pairs();
  std::int64_t passed = 0;
  for (auto _ : state) {
    for (std::size_t p = 0; p < bp.i.size(); ++p) {
      Vec3 d;
      const bool ok = mid_pass(bp, p, d);
      benchmark::DoNotOptimize(ok);
      passed += ok;
    }
  }
  const double np = static_cast<double>(bp.i.size());
  state.counters["items"] = np;  // candidate pairs
  state.counters["fraction"] =
      static_cast<double>(passed) / (np * static_cast<double>(state.iterations()));
  state.counters["items/s"] = benchmark::Counter(np, benchmark::Counter::kIsIterationInvariantRate);
}

/// The pairs that pass mid_pass: the narrow phase's solves.
std::vector<std::size_t> mid_survivors(const BedPairs& bp) {
  std::vector<std::size_t> out;
  for (std::size_t p = 0; p < bp.i.size(); ++p) {
    Vec3 d;
    if (mid_pass(bp, p, d)) out.push_back(p);
  }
  return out;
}

void BM_BedPairsNarrow(benchmark::State& state) {
  const BedPairs& bp = bed_pairs();
  const std::vector<std::size_t> survivors = mid_survivors(bp);
  std::int64_t touching = 0;
  for (auto _ : state) {
    for (const std::size_t p : survivors) {
      const auto a = bp.i[p], b = bp.j[p];
      OrientedSpheroid B = bp.os[b];
      B.c = bp.os[a].c + bp.image(bp.os[b].c - bp.os[a].c);
      const PWContact pw = perram_wertheim(bp.os[a], B, bp.lambda[p]);
      benchmark::DoNotOptimize(pw);
      touching += pw.touching;
    }
  }
  const double ns = static_cast<double>(survivors.size());
  state.counters["items"] = ns;  // PW solves
  state.counters["fraction"] =
      static_cast<double>(touching) / (ns * static_cast<double>(state.iterations()));
  state.counters["items/s"] = benchmark::Counter(ns, benchmark::Counter::kIsIterationInvariantRate);
}

/// The same PW solves as BedPairs/narrow with the engine's settings (the early exit for pairs
/// proven apart), two at a time through perram_wertheim_x2 as the engine's pair loop runs them
/// (a lane it does not finish takes the scalar solver). Counter `two_lane`: the fraction of
/// solves the two-lane solver finished.
void BM_BedPairsNarrowX2(benchmark::State& state) {
  const BedPairs& bp = bed_pairs();
  const std::vector<std::size_t> survivors = mid_survivors(bp);
  const PWSettings settings{.exit_when_separated = true};
  const auto other = [&bp](std::size_t p) {
    OrientedSpheroid B = bp.os[bp.j[p]];
    B.c = bp.os[bp.i[p]].c + bp.image(bp.os[bp.j[p]].c - bp.os[bp.i[p]].c);
    return B;
  };
  std::int64_t finished = 0;
  for (auto _ : state) {
    std::size_t m = 0;
    for (; m + 1 < survivors.size(); m += 2) {
      const std::size_t p0 = survivors[m], p1 = survivors[m + 1];
      const OrientedSpheroid B0 = other(p0), B1 = other(p1);
      const PWPair two = perram_wertheim_x2(bp.os[bp.i[p0]], B0, bp.lambda[p0], bp.os[bp.i[p1]], B1,
                                            bp.lambda[p1]);
      for (int l = 0; l < 2; ++l) {
        finished += two.done[l];
        if (!two.done[l]) {
          const std::size_t p = l == 0 ? p0 : p1;
          const PWContact pw =
              perram_wertheim(bp.os[bp.i[p]], l == 0 ? B0 : B1, bp.lambda[p], settings);
          benchmark::DoNotOptimize(pw);
        }
      }
      benchmark::DoNotOptimize(two);
    }
    if (m < survivors.size()) {
      const PWContact pw = perram_wertheim(bp.os[bp.i[survivors[m]]], other(survivors[m]),
                                           bp.lambda[survivors[m]], settings);
      benchmark::DoNotOptimize(pw);
    }
  }
  const double ns = static_cast<double>(survivors.size());
  state.counters["items"] = ns;  // PW solves
  state.counters["two_lane"] =
      static_cast<double>(finished) / (ns * static_cast<double>(state.iterations()));
  state.counters["items/s"] = benchmark::Counter(ns, benchmark::Counter::kIsIterationInvariantRate);
}

/// Any settled packing: --bed_file=particles.csv of a finished run and --bed_config=its
/// config.toml (e.g. a quick-sweep case at alpha = 0.3), same warm-up and timing as Bed.
void BM_BedFile(benchmark::State& state) {
  omp_set_num_threads(static_cast<int>(state.range(0)));
  const Config c = load_config(g_bed_config);
  Grains g = read_particles_csv(g_bed_file, c.particles.density);
  for (std::size_t k = 0; k < g.size(); ++k) {  // from rest, as the cached bed
    g.v[k].setZero();
    g.w[k].setZero();
  }
  g.sync_angmom_from_w();
  const auto n = static_cast<double>(g.size());
  const double dt = bed_dt(g, c);
  const auto time_it = [&](auto e) {
    warm_up_and_time(state, e, kWarmupSteps);
    report(state, e, n, true);
  };
  const QuiescentFluid fluid(c.fluid.density, Vec3(0.0, 0.0, -c.fluid.gravity));
  if (g.has_triaxial()) {  // a packing of triaxial grains: their engine
    time_it(TimedEllipsoidEngine(std::move(g), make_engine_settings(c, dt), make_contact_law(c),
                                 fluid));
  } else {
    time_it(TimedEngine(std::move(g), make_engine_settings(c, dt), make_contact_law(c), fluid));
  }
}

BENCHMARK(BM_Bed)
    ->Name("Bed")
    ->ArgsProduct({{1000}, {1, 2}})
    ->ArgNames({"grains", "threads"})
    ->Iterations(4000)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_BedEllipsoidShape)
    ->Name("BedEllipsoidShape")
    ->ArgsProduct({{1000}, {1, 2}})
    ->ArgNames({"grains", "threads"})
    ->Iterations(4000)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_Scaling)
    ->Name("Scaling")
    ->ArgsProduct({{1000}, {1, 2}})
    ->ArgNames({"grains", "threads"})
    ->Iterations(1000)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_Scaling)
    ->Name("Scaling")
    ->ArgsProduct({{10000}, {1, 2}})
    ->ArgNames({"grains", "threads"})
    ->Iterations(100)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_Scaling)
    ->Name("Scaling")
    ->ArgsProduct({{100000}, {1, 2}})
    ->ArgNames({"grains", "threads"})
    ->Iterations(20)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_Fall)
    ->Name("Fall")
    ->ArgsProduct({{1000}, {1, 2}})
    ->ArgNames({"grains", "threads"})
    ->Iterations(4000)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_BedPairsMid)->Name("BedPairs/mid")->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_BedPairsNarrow)->Name("BedPairs/narrow")->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_BedPairsNarrowX2)->Name("BedPairs/narrow_x2")->Unit(benchmark::kMicrosecond);

// ---- --fingerprint: bitwise state check ----

std::uint64_t fnv(const void* data, std::size_t bytes, std::uint64_t h) {
  const auto* c = static_cast<const unsigned char*>(data);
  for (std::size_t k = 0; k < bytes; ++k) h = (h ^ c[k]) * 1099511628211ull;
  return h;
}

template <class V>
std::uint64_t fnv_vec(const V& v, std::uint64_t h) {
  return fnv(v.data(), v.size() * sizeof(v[0]), h);
}

std::uint64_t state_hash(const Grains& g) {
  std::uint64_t h = 1469598103934665603ull;
  h = fnv_vec(g.x, h);
  h = fnv_vec(g.q, h);
  h = fnv_vec(g.v, h);
  h = fnv_vec(g.angmom, h);
  h = fnv_vec(g.force, h);
  h = fnv_vec(g.torque, h);
  return h;
}

int fingerprint() {
  const Config c = bed_config();
  for (const int threads : {1, 2}) {
    omp_set_num_threads(threads);
    Grains g = settled_bed();
    const double dt = bed_dt(g, c);
    QuiescentEngine e = make_quiescent_engine(c, std::move(g), dt);
    e.refresh_forces();
    for (int k = 0; k < 3000; ++k) e.step();
    std::printf("bed   threads %d: %016llx (builds %lld)\n", threads,
                static_cast<unsigned long long>(state_hash(e.grains())),
                static_cast<long long>(e.pairs().builds));
    Grains f = make_initial_state(c);  // free fall from the random fill, many rebuilds
    QuiescentEngine e2 = make_quiescent_engine(c, std::move(f), dt);
    e2.refresh_forces();
    for (int k = 0; k < 3000; ++k) e2.step();
    std::printf("fill  threads %d: %016llx (builds %lld)\n", threads,
                static_cast<unsigned long long>(state_hash(e2.grains())),
                static_cast<long long>(e2.pairs().builds));
  }
  return 0;
}

}  // namespace

static int run_main(int argc, char** argv) {
  g_cache_dir = fs::path(argv[0]).parent_path() / "cache";
  bool fp = false;
  std::vector<char*> rest;
  for (int k = 0; k < argc; ++k) {
    const std::string a = argv[k];
    if (a.rfind("--cache_dir=", 0) == 0) {
      g_cache_dir = a.substr(12);
    } else if (a.rfind("--bed_file=", 0) == 0) {
      g_bed_file = a.substr(11);
    } else if (a.rfind("--bed_config=", 0) == 0) {
      g_bed_config = a.substr(13);
    } else if (a == "--fingerprint") {
      fp = true;
    } else {
      rest.push_back(argv[k]);
    }
  }
  if (fp) return fingerprint();
  if (!g_bed_file.empty() && !g_bed_config.empty()) {
    benchmark::RegisterBenchmark("BedFile", BM_BedFile)
        ->ArgsProduct({{1, 2}})
        ->ArgNames({"threads"})
        ->Iterations(4000)
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
  }
  int n = static_cast<int>(rest.size());
  benchmark::Initialize(&n, rest.data());
  if (benchmark::ReportUnrecognizedArguments(n, rest.data())) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}

// Bad arguments or an unreadable bed file end the benchmark with the reason, not std::terminate.
int main(int argc, char** argv) {
  try {
    return run_main(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_engine: %s\n", e.what());
    return 1;
  }
}
