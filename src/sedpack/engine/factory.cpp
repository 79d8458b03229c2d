#include "sedpack/engine/factory.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "sedpack/config/config.hpp"

namespace sedpack {

EngineSettings make_engine_settings(const Config& cfg, double dt) {
  EngineSettings s;
  s.box = PeriodicXY{cfg.domain.width, cfg.domain.width};
  s.dt = dt;
  s.gravity = Vec3(0.0, 0.0, -cfg.fluid.gravity);
  s.fluid_density = cfg.fluid.density;
  s.viscosity = cfg.fluid.viscosity;
  s.drag_area = cfg.fluid.drag_area;
  s.skin = cfg.run.skin * cfg.particles.equivalent_radius;
  // 100 columns: far beyond any grain of a valid state (an initial CSV may reach 10 columns,
  // setup/initial_state.cpp), so only a diverging grain meets it.
  s.z_limit = 100.0 * std::max(cfg.domain.height, cfg.fluid.column_height);
  s.sleep.enabled = cfg.run.sleep;
  s.sleep.speed = cfg.run.sleep_speed;
  s.sleep.force_ratio = cfg.run.sleep_force_ratio;
  s.sleep.wake_ratio = cfg.run.sleep_wake_ratio;
  // At most 2^31 - 1 steps (the engine counts them in 32 bits; ~1e3 s at a 1 us step).
  s.sleep.steps =
      std::clamp<std::int64_t>(std::llround(std::min(cfg.run.sleep_time / dt, 2e9)), 1, INT32_MAX);
  s.multirate.enabled = cfg.run.multirate;
  s.multirate.substeps = cfg.run.multirate_steps;
  return s;
}

LinearSpringDashpot make_contact_law(const Config& cfg) {
  return LinearSpringDashpot::make(cfg.contact.normal_stiffness,
                                   cfg.contact.tangential_stiffness_ratio, cfg.contact.restitution,
                                   cfg.contact.friction);
}

QuiescentEngine make_quiescent_engine(const Config& cfg, Grains g, double dt) {
  if (cfg.fluid.model != FluidModel::Quiescent) {
    throw ConfigError("make_quiescent_engine: fluid.model is not \"quiescent\"");
  }
  const EngineSettings s = make_engine_settings(cfg, dt);
  return QuiescentEngine(std::move(g), s, make_contact_law(cfg),
                         QuiescentFluid(cfg.fluid.density, s.gravity));
}

void require_triaxial_support(const Config& cfg) {
  if (cfg.fluid.model != FluidModel::Quiescent) {
    throw ConfigError(
        "triaxial grains (particles.shape = \"ellipsoid\", or a particles.initial file with "
        "column c) need fluid.model = \"quiescent\" (the Stokes model's solid volumes are the "
        "spheroids')");
  }
  if (cfg.run.multirate) {
    throw ConfigError(
        "run.multirate = true is for spheroids: triaxial grains (particles.shape = "
        "\"ellipsoid\", or a particles.initial file with column c) run without long steps");
  }
}

EllipsoidEngine make_ellipsoid_engine(const Config& cfg, Grains g, double dt) {
  require_triaxial_support(cfg);
  const EngineSettings s = make_engine_settings(cfg, dt);
  return EllipsoidEngine(std::move(g), s, make_contact_law(cfg),
                         QuiescentFluid(cfg.fluid.density, s.gravity));
}

StokesEngine make_stokes_engine(const Config& cfg, Grains g, double dt) {
  if (cfg.fluid.model != FluidModel::Stokes) {
    throw ConfigError("make_stokes_engine: fluid.model is not \"stokes\"");
  }
  StokesSettings fs;
  try {
    fs = make_stokes_settings(cfg);
  } catch (const std::invalid_argument& e) {
    throw ConfigError(e.what());
  }
  const EngineSettings s = make_engine_settings(cfg, dt);
  StokesFluid fluid(fs, g);
  return StokesEngine(std::move(g), s, make_contact_law(cfg), std::move(fluid));
}

}  // namespace sedpack
