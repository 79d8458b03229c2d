// Helpers for tests that drive the engine directly on hand-built states.
#pragma once

#include <cmath>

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

}  // namespace sedpack::test
