// Helpers for tests that drive the engine directly on hand-built states.
#pragma once

#include <cmath>
#include <cstdint>
#include <string>

#include "sedpack/config/params.hpp"
#include "sedpack/engine/factory.hpp"

namespace sedpack::test {

/// A dry, gravity-free config in a wide box (no grain meets its periodic image).
inline Config isolated_config() {
  Config c;
  c.domain.width = 0.2;
  c.domain.base = BaseKind::Floor;
  c.fluid.density = 0.0;
  c.fluid.viscosity = 0.0;
  c.fluid.gravity = 0.0;
  return c;
}

/// The sphere or spheroid of the paper's volume (r_v = 2 mm) with aspect ratio alpha.
inline Spheroid paper_grain(double alpha) {
  return Spheroid::from_equivalent_radius(2e-3, alpha);
}

inline double auto_dt(const Grains& g, const Config& c) {
  return auto_time_step(g, c.contact, c.run.steps_per_collision).dt;
}

/// The quiescent-fluid engine of config c over grains g with settings st.
inline QuiescentEngine make_engine(const Config& c, const Grains& g, const EngineSettings& st) {
  return QuiescentEngine(g, st, make_contact_law(c), QuiescentFluid(c.fluid.density, st.gravity));
}

/// A small LCG: a test's own fixed sequence of numbers in [0, 1).
class TestLcg {
 public:
  explicit TestLcg(std::uint64_t seed) : state_(seed) {}
  double uniform() {
    state_ = state_ * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<double>(state_ >> 11) * 0x1p-53;
  }

 private:
  std::uint64_t state_;
};

/// An n x n square layer of spheres s at rest on the floor z = 0, `pitch` apart, ids from `id`
/// on (advanced past the layer).
inline void add_sphere_layer(Grains& g, const Spheroid& s, int n, double pitch, std::int64_t& id) {
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      g.add(id++, s, 2700.0, Vec3((i + 0.5) * pitch, (j + 0.5) * pitch, s.a), Quat::Identity(),
            false);
    }
  }
}

/// The bytes of every grain's position, orientation, velocity and angular momentum: equal
/// strings are the same state bit for bit.
inline std::string state_bytes(const Grains& g) {
  std::string out;
  const auto put = [&out](const void* p, std::size_t n) {
    out.append(static_cast<const char*>(p), n);
  };
  for (std::size_t k = 0; k < g.size(); ++k) {
    put(g.x[k].data(), sizeof(Vec3));
    put(g.q[k].coeffs().data(), 4 * sizeof(double));
    put(g.v[k].data(), sizeof(Vec3));
    put(g.angmom[k].data(), sizeof(Vec3));
  }
  return out;
}

}  // namespace sedpack::test
