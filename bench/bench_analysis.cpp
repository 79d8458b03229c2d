// Cost of the packing analysis on 10^5 grains (target: analyze_packing < 1 s), and of rebuilding
// the contact network of a saved state with find_contacts.
//
// The state: 10^5 spheroids (r_v = 2 mm, alpha = 0.6, uniformly random orientations) on a jittered
// simple-cubic lattice of spacing 4 mm in the paper's 0.1 m box, 160 layers (0.64 m) above a
// fixed layer, so neighbours overlap a little and each grain has a few contacts.
#include <benchmark/benchmark.h>

#include <random>

#include "sedpack/analysis/packing.hpp"

namespace {

using namespace sedpack;

struct State {
  Grains g;
  PeriodicXY box{0.1, 0.1};
  ContactList contacts;
};

const State& state() {
  static const State s = [] {
    State st;
    std::mt19937_64 rng(42);
    std::normal_distribution<double> nd;
    std::uniform_real_distribution<double> jit(-0.2e-3, 0.2e-3);
    const Spheroid shape = Spheroid::from_equivalent_radius(2e-3, 0.6);
    const double d = 4e-3;
    const int side = 25, layers = 161;  // layer 0 is the fixed base: 625 * 160 = 10^5 mobile
    st.g.reserve(static_cast<std::size_t>(side * side * layers));
    std::int64_t id = 0;
    for (int k = 0; k < layers; ++k)
      for (int j = 0; j < side; ++j)
        for (int i = 0; i < side; ++i) {
          const Vec3 c((i + 0.5) * d + jit(rng), (j + 0.5) * d + jit(rng),
                       (k + 0.5) * d + jit(rng));
          st.g.add(id++, shape, 2700.0, st.box.wrap(c),
                   quaternion_from_gaussians(nd(rng), nd(rng), nd(rng), nd(rng)), k == 0);
        }
    st.contacts = find_contacts(st.g, st.box, 1e5);
    return st;
  }();
  return s;
}

void BM_AnalyzePacking(benchmark::State& bs) {
  const State& s = state();
  const AnalysisParams p;  // defaults: 1 cm slab, 0.25 mm profile bins
  for (auto _ : bs) {
    AnalysisResult r = analyze_packing(s.g, s.contacts, s.box, p);
    benchmark::DoNotOptimize(r);
  }
  bs.counters["grains"] = static_cast<double>(s.g.size());
  bs.counters["contacts"] = static_cast<double>(s.contacts.size());
}
BENCHMARK(BM_AnalyzePacking)->Unit(benchmark::kMillisecond);

void BM_FindContacts(benchmark::State& bs) {
  const State& s = state();
  for (auto _ : bs) {
    ContactList c = find_contacts(s.g, s.box, 1e5);
    benchmark::DoNotOptimize(c);
  }
  bs.counters["grains"] = static_cast<double>(s.g.size());
}
BENCHMARK(BM_FindContacts)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
