#include "sedpack/engine/factory.hpp"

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
  return s;
}

LinearSpringDashpot make_contact_law(const Config& cfg) {
  return LinearSpringDashpot::make(cfg.contact.normal_stiffness,
                                   cfg.contact.tangential_stiffness_ratio, cfg.contact.restitution,
                                   cfg.contact.friction);
}

QuiescentEngine make_quiescent_engine(const Config& cfg, Grains g, double dt) {
  if (cfg.fluid.model != FluidModel::Quiescent) {
    throw ConfigError(
        "fluid.model = \"stokes\" is not available in this version (use \"quiescent\")");
  }
  const EngineSettings s = make_engine_settings(cfg, dt);
  return QuiescentEngine(std::move(g), s, make_contact_law(cfg),
                         QuiescentFluid(cfg.fluid.density, s.gravity));
}

}  // namespace sedpack
