// From a resolved Config to an engine: the one place where the run's policies (contact law,
// fluid model) are chosen.
#pragma once

#include "sedpack/config/params.hpp"
#include "sedpack/engine/engine.hpp"

namespace sedpack {

using QuiescentEngine = Engine<LinearSpringDashpot, QuiescentFluid>;

/// Engine settings from the config (box, gravity, fluid, skin) and the chosen time step.
EngineSettings make_engine_settings(const Config& cfg, double dt);
/// The contact law of the config (SPEC section 2 parameters).
LinearSpringDashpot make_contact_law(const Config& cfg);
/// The engine for fluid.model = "quiescent". Throws ConfigError for a model not available.
QuiescentEngine make_quiescent_engine(const Config& cfg, Grains g, double dt);

}  // namespace sedpack
