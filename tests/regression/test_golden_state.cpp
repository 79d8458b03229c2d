// Golden state hashes: two small deterministic states, stepped a fixed number of steps by the
// factory's engine with 1, 2 and 4 OpenMP threads. The three runs must end in the same bits
// (thread independence), and that hash must equal the value committed below for the machine
// class, which is keyed by a probe of the libm code path (glibc picks an implementation of exp,
// log, pow, sin, cos... by CPU features, and their last bits differ between implementations).
//
// A golden value holds for one machine class and one build (compiler, the project's flags); each
// table entry names both. When the probe is not in the table, only the thread equality is
// asserted; the test prints the probe and the hashes, and the line to add to kGolden.
#include <gnu/libc-version.h>
#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include "sedpack/config/params.hpp"
#include "sedpack/engine/factory.hpp"
#include "sedpack/setup/initial_state.hpp"
#include "sedpack/setup/rng.hpp"

using namespace sedpack;

namespace {

// ---- hashing ----

/// FNV-1a, 64 bits, over raw bytes.
std::uint64_t fnv1a(const void* data, std::size_t bytes, std::uint64_t h) {
  const auto* c = static_cast<const unsigned char*>(data);
  for (std::size_t k = 0; k < bytes; ++k) h = (h ^ c[k]) * 1099511628211ull;
  return h;
}

template <class V>
std::uint64_t fnv1a_vec(const V& v, std::uint64_t h) {
  return fnv1a(v.data(), v.size() * sizeof(v[0]), h);
}

/// Every bit of the dynamic state, in the order and with the hash of bench_engine --fingerprint:
/// positions, quaternions, velocities, angular momenta, and the forces and torques of the last
/// evaluation.
std::uint64_t state_hash(const Grains& g) {
  std::uint64_t h = 1469598103934665603ull;
  h = fnv1a_vec(g.x, h);
  h = fnv1a_vec(g.q, h);
  h = fnv1a_vec(g.v, h);
  h = fnv1a_vec(g.angmom, h);
  h = fnv1a_vec(g.force, h);
  h = fnv1a_vec(g.torque, h);
  return h;
}

std::string hex16(std::uint64_t h) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

// ---- the libm probe ----

/// Hash of the bits of the libm functions the engine calls (and atan2, tan, log1p), each at 4096
/// fixed pseudo-random arguments over ranges that reach their argument reductions, large ones
/// for sin and cos included. Two libm code paths that round any of these results differently
/// give different probes. The arguments come from a fixed integer sequence, not from libm.
std::string libm_probe() {
  std::uint64_t s = 0x9e3779b97f4a7c15ull;
  const auto unit = [&s] {  // splitmix64 -> [0, 1)
    std::uint64_t z = (s += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    z ^= z >> 31;
    return static_cast<double>(z >> 11) * 0x1.0p-53;
  };
  std::vector<double> r;
  r.reserve(4096 * 14);
  for (int k = 0; k < 4096; ++k) {
    const double u = unit(), t = unit();
    r.push_back(std::exp(-700.0 + 1400.0 * u));
    r.push_back(std::exp(-1.0 + 2.0 * t));
    r.push_back(std::expm1(-2.0 + 4.0 * u));
    r.push_back(std::log(std::ldexp(0.5 + u, static_cast<int>(200.0 * t) - 100)));
    r.push_back(std::log1p(-0.5 + u));
    r.push_back(std::pow(0.05 + 20.0 * u, -8.0 + 16.0 * t));
    r.push_back(std::pow(0.5 + u, 0.687));  // like the drag law's Re^0.687
    r.push_back(std::sin(-8.0 + 16.0 * u));
    r.push_back(std::cos(-8.0 + 16.0 * t));
    r.push_back(std::sin(1e6 * u));
    r.push_back(std::cos(1e22 * t));
    r.push_back(std::asin(-1.0 + 2.0 * u));
    r.push_back(std::cbrt(1e-9 + 10.0 * t));
    r.push_back(std::atan2(-1.0 + 2.0 * u, -1.0 + 2.0 * t) + std::tan(-1.5 + 3.0 * u) +
                std::hypot(u, t));
  }
  return hex16(fnv1a_vec(r, 1469598103934665603ull));
}

/// A line of /proc/cpuinfo ("vendor_id", "model name"), for the message; "?" when unreadable.
std::string cpuinfo(const std::string& key) {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(key, 0) == 0) {
      const auto colon = line.find(':');
      return colon == std::string::npos ? "?" : line.substr(colon + 2);
    }
  }
  return "?";
}

// ---- golden values ----

struct Golden {
  const char* probe;  ///< libm_probe() of the machine class
  const char* fill;   ///< GoldenState.FillWithBaseLayer
  const char* bed;    ///< GoldenState.RestingStack
  const char* where;  ///< the machine class, for the reader
};

// Add a machine class with the line the test prints where its probe is not listed.
constexpr Golden kGolden[] = {
    {"6754b8b286e1ad02", "93eb9db574ecb1b3", "62a0eba56d572afb",
     "AMD EPYC (AuthenticAMD; fma, avx2, avx512f), glibc 2.36, GCC 12.2, Release"},
};

const Golden* golden_for(const std::string& probe) {
  for (const Golden& g : kGolden) {
    if (probe == g.probe) return &g;
  }
  return nullptr;
}

// ---- the states ----

/// 400 grains of alpha = 0.6 (r_v = 2 mm) by random sequential addition (seed 7) above a fixed
/// random base layer in a 30 mm box, a fluid of 1000 kg/m^3 and 0.1 Pa s, then random
/// velocities (~0.3 m/s) and spins (~40 rad/s): in 1500 steps the grains collide with each
/// other and with the base layer some hundreds of times, and the list is rebuilt about 20 times.
Config fill_config() {
  Config c;
  c.particles.count = 400;
  c.particles.equivalent_radius = 2e-3;
  c.particles.aspect_ratio = 0.6;
  c.particles.density = 2700.0;
  c.domain.width = 0.03;
  c.domain.height = 0.06;
  c.domain.base = BaseKind::RandomLayer;
  c.fluid.density = 1000.0;
  c.fluid.viscosity = 0.1;
  c.run.seed = 7;
  return c;
}

Grains fill_state(const Config& c) {
  Grains g = make_initial_state(c);
  Rng rng(11);
  for (std::size_t k = 0; k < g.size(); ++k) {
    if (g.fixed[k]) continue;
    g.v[k] = 0.3 * Vec3(rng.normal(), rng.normal(), rng.normal());
    g.w[k] = 40.0 * Vec3(rng.normal(), rng.normal(), rng.normal());
  }
  g.sync_angmom_from_w();
  return g;
}

/// A resting stack, the settled-bed-like case: 10 layers of 5 x 8 grains of alpha = 0.6 lying
/// along x on the floor (30 mm box), each tilted by ~0.01 rad and shifted by up to 0.05 mm at
/// random (seed 5), stacked in columns with 0.1 um between the height extents of a grain and the
/// one below it; viscous fluid (1 Pa s). Gravity closes the gaps, and the contacts between the
/// layers last, with their tangential springs.
Config bed_config() {
  Config c = fill_config();
  c.domain.base = BaseKind::Floor;
  c.domain.height = 0.05;
  c.fluid.viscosity = 1.0;
  return c;
}

Grains bed_state(const Config& c) {
  const Spheroid s =
      Spheroid::from_equivalent_radius(c.particles.equivalent_radius, c.particles.aspect_ratio);
  const double w = c.domain.width, sx = w / 5.0, sy = w / 8.0, gap = 1e-7;
  Rng rng(5);
  Grains g;
  std::vector<double> top(5 * 8, 0.0);  // highest point of each column so far
  for (int iz = 0; iz < 10; ++iz) {
    for (int iy = 0; iy < 8; ++iy) {
      for (int ix = 0; ix < 5; ++ix) {
        const Vec3 axis = Vec3(1.0, 0.01 * rng.normal(), 0.01 * rng.normal()).normalized();
        const double h = s.half_height(axis);
        double& column_top = top[iy * 5 + ix];
        const Vec3 x((ix + 0.5) * sx + rng.uniform(-5e-5, 5e-5),
                     (iy + 0.5) * sy + rng.uniform(-5e-5, 5e-5), column_top + gap + h);
        column_top = x.z() + h;
        g.add(static_cast<std::int64_t>(g.size()), s, c.particles.density, x,
              quaternion_with_axis(axis), false);
      }
    }
  }
  g.sync_angmom_from_w();
  return g;
}

struct RunResult {
  std::uint64_t hash = 0;
  std::int64_t builds = 0;    ///< pair-list builds
  std::int64_t contacts = 0;  ///< grain-grain contacts summed over every 20th step
  double seconds = 0.0;       ///< wall time of the steps
};

/// `steps` steps of make_quiescent_engine's engine from `g` with `threads` OpenMP threads.
RunResult run(const Config& c, const Grains& g, int steps, int threads) {
  const int before = omp_get_max_threads();
  omp_set_num_threads(threads);
  const double dt = auto_time_step(g, c.contact, c.run.steps_per_collision).dt;
  QuiescentEngine e = make_quiescent_engine(c, g, dt);
  RunResult r;
  const double t0 = omp_get_wtime();
  e.refresh_forces();
  for (int k = 1; k <= steps; ++k) {
    e.step();
    if (k % 20 == 0) r.contacts += e.diagnostics(SettleCriterion{}).contacts;  // const: no effect
  }
  r.seconds = omp_get_wtime() - t0;
  r.hash = state_hash(e.grains());
  r.builds = e.pairs().builds;
  omp_set_num_threads(before);
  return r;
}

/// Runs with 1, 2 and 4 threads; asserts equal hashes, then the golden value when the machine
/// class is known. `which` picks the table's column.
void check(const char* name, const Config& c, const Grains& g, int steps,
           const char* Golden::*which, std::int64_t min_builds, std::int64_t min_contacts) {
  ASSERT_GE(g.size(), 256u) << "below the engine's threshold for threads";
  std::vector<RunResult> r;
  for (const int threads : {1, 2, 4}) r.push_back(run(c, g, steps, threads));
  const std::string hash = hex16(r[0].hash);
  EXPECT_EQ(hex16(r[1].hash), hash) << name << ": 2 threads differ from 1";
  EXPECT_EQ(hex16(r[2].hash), hash) << name << ": 4 threads differ from 1";
  // The run must exercise what the hash is meant to guard: contacts and list rebuilds.
  EXPECT_GE(r[0].builds, min_builds) << name;
  EXPECT_GE(r[0].contacts, min_contacts) << name;

  const std::string probe = libm_probe();
  ::testing::Test::RecordProperty("libm_probe", probe);
  ::testing::Test::RecordProperty("state_hash", hash);
  std::cout << name << ": hash " << hash << " after " << steps << " steps (builds " << r[0].builds
            << ", contacts summed over every 20th step " << r[0].contacts
            << "; seconds with 1, 2, 4 threads " << r[0].seconds << ", " << r[1].seconds << ", "
            << r[2].seconds << "), libm probe " << probe << "\n";
  const Golden* known = golden_for(probe);
  if (known == nullptr) {
    std::cout << "  libm probe " << probe << " is not in kGolden (" << cpuinfo("model name") << ", "
              << cpuinfo("vendor_id") << ", glibc " << gnu_get_libc_version()
              << "): only the thread equality was checked. To add this machine class, run "
                 "both GoldenState tests and add {\""
              << probe
              << "\", FILL_HASH, BED_HASH, \"CPU, glibc, compiler\"} to kGolden in "
                 "tests/regression/test_golden_state.cpp.\n";
    return;
  }
  EXPECT_EQ(hash, known->*which) << name << " on " << known->where << " (libm probe " << probe
                                 << "): the state after " << steps
                                 << " steps changed. A change meant to be bitwise identical "
                                    "is not; a change meant to alter results updates kGolden.";
}

}  // namespace

TEST(GoldenState, FillWithBaseLayer) {
  const Config c = fill_config();
  const Grains g = fill_state(c);
  check("fill", c, g, 1500, &Golden::fill, 10, 200);
}

TEST(GoldenState, RestingStack) {
  const Config c = bed_config();
  const Grains g = bed_state(c);
  check("bed", c, g, 1500, &Golden::bed, 1, 10000);
}
