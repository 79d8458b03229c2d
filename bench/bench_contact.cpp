// Contact-geometry micro-benchmarks (docs/PERFORMANCE.md, "Contact geometry"):
//   PW/<start>/<kind>/alpha:<a>   Perram-Wertheim narrow phase, time per pair;
//                                 start = warm (lambda from the same pair one small step earlier)
//                                 or cold; kind = touching (overlap up to ~2 % of the contact
//                                 distance) or near_miss (gap up to ~5 %).
//   Capsule/reject/alpha:<a>      bounding-capsule filter on pairs it rejects (bounding spheres
//                                 within 1.1 x 2b, grains apart), time per pair.
// Each benchmark cycles through a pool of 512 precomputed random pairs so that the branch
// predictor cannot learn one pair's path.
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "sedpack/contact/capsule.hpp"
#include "sedpack/contact/perram_wertheim.hpp"

using namespace sedpack;

namespace {

constexpr double kRv = 2e-3;
constexpr std::size_t kPool = 512;  // power of two: the index wraps with a mask

Vec3 random_unit(std::mt19937_64& rng) {
  std::normal_distribution<double> g;
  for (;;) {
    const Vec3 v(g(rng), g(rng), g(rng));
    if (v.norm() > 1e-6) return v.normalized();
  }
}

struct Pair {
  OrientedSpheroid A, B;
  double lambda_prev;  ///< lambda* of the pair one small step earlier (the warm start)
};

std::vector<Pair> make_pairs(double alpha, bool touching, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const Spheroid s = Spheroid::from_equivalent_radius(kRv, alpha);
  std::vector<Pair> pool;
  while (pool.size() < kPool) {
    const Vec3 uA = random_unit(rng), uB = random_unit(rng), e = random_unit(rng);
    const double tc =
        1.0 /
        std::sqrt(
            perram_wertheim(OrientedSpheroid(s, Vec3::Zero(), uA), OrientedSpheroid(s, e, uB)).F);
    const double t = tc * (touching ? 1.0 - 0.02 * U(rng) : 1.0 + 0.05 * U(rng));
    // One earlier "time step": the pair 1e-3 a further apart and turned by 1e-3 rad.
    const Vec3 uA0 = Eigen::AngleAxisd(1e-3, random_unit(rng)) * uA;
    const OrientedSpheroid A0(s, Vec3::Zero(), uA0), B0(s, (t + 1e-3 * s.a) * e, uB);
    const OrientedSpheroid A(s, Vec3::Zero(), uA), B(s, t * e, uB);
    if (perram_wertheim(A, B).touching != touching) continue;
    pool.push_back({A, B, perram_wertheim(A0, B0).lambda});
  }
  return pool;
}

void bm_pw(benchmark::State& state, double alpha, bool warm, bool touching) {
  const std::vector<Pair> pool = make_pairs(alpha, touching, 1234);
  std::size_t i = 0;
  long iterations = 0;
  for (auto _ : state) {
    const Pair& p = pool[i++ & (kPool - 1)];
    const PWContact c = perram_wertheim(p.A, p.B, warm ? p.lambda_prev : -1.0);
    iterations += c.iterations;
    benchmark::DoNotOptimize(c);
  }
  state.counters["newton_its"] =
      benchmark::Counter(static_cast<double>(iterations), benchmark::Counter::kAvgIterations);
}

void bm_capsule(benchmark::State& state, double alpha) {
  std::mt19937_64 rng(99);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const Spheroid s = Spheroid::from_equivalent_radius(kRv, alpha);
  const double h = s.capsule_half_length(), rad = s.capsule_radius();
  std::vector<std::pair<OrientedSpheroid, OrientedSpheroid>> pool;
  while (pool.size() < kPool) {
    const Vec3 uA = random_unit(rng), uB = random_unit(rng), e = random_unit(rng);
    const OrientedSpheroid A(s, Vec3::Zero(), uA), B(s, 2.0 * s.b * (0.5 + 0.6 * U(rng)) * e, uB);
    if (!capsules_overlap(A.c, A.u, h, rad, B.c, B.u, h, rad)) pool.emplace_back(A, B);
  }
  std::size_t i = 0;
  long passed = 0;
  for (auto _ : state) {
    const auto& [A, B] = pool[i++ & (kPool - 1)];
    const bool overlap = capsules_overlap(A.c, A.u, h, rad, B.c, B.u, h, rad);
    passed += overlap;
    benchmark::DoNotOptimize(overlap);
  }
  if (passed != 0) state.SkipWithError("capsule verdict changed between setup and timing");
}

const bool registered = [] {
  for (const double alpha : {1.0, 0.6, 0.3}) {
    const std::string a = "alpha:" + std::to_string(alpha).substr(0, 3);
    for (const bool warm : {true, false}) {
      for (const bool touching : {true, false}) {
        const std::string name = std::string("PW/") + (warm ? "warm/" : "cold/") +
                                 (touching ? "touching/" : "near_miss/") + a;
        benchmark::RegisterBenchmark(name.c_str(), bm_pw, alpha, warm, touching);
      }
    }
    benchmark::RegisterBenchmark(("Capsule/reject/" + a).c_str(), bm_capsule, alpha);
  }
  return true;
}();

}  // namespace

BENCHMARK_MAIN();
