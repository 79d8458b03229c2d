// From a resolved Config to an engine: the one place where the run's policies (contact law,
// fluid model) are chosen.
#pragma once

#include "sedpack/config/params.hpp"
#include "sedpack/engine/engine.hpp"
#include "sedpack/fluid/stokes.hpp"

namespace sedpack {

using QuiescentEngine = Engine<LinearSpringDashpot, QuiescentFluid>;
using StokesEngine = Engine<LinearSpringDashpot, StokesFluid>;
/// Triaxial grains (a state with Grains::has_triaxial()) in the quiescent fluid.
using EllipsoidEngine = Engine<LinearSpringDashpot, QuiescentFluid, NoPhaseTimers, EllipsoidShape>;

/// Engine settings from the config (box, gravity, fluid, skin) and the chosen time step.
EngineSettings make_engine_settings(const Config& cfg, double dt);
/// The contact law of the config (docs/PHYSICS.md sections 5 and 6).
LinearSpringDashpot make_contact_law(const Config& cfg);
/// The engine for fluid.model = "quiescent". Throws ConfigError for another model.
QuiescentEngine make_quiescent_engine(const Config& cfg, Grains g, double dt);
/// Throws ConfigError when the config asks for what the engine of triaxial grains does not
/// have (a fluid model other than "quiescent", run.multirate).
void require_triaxial_support(const Config& cfg);
/// The engine for triaxial grains; throws as require_triaxial_support.
EllipsoidEngine make_ellipsoid_engine(const Config& cfg, Grains g, double dt);
/// The engine for fluid.model = "stokes" (the grid from the [fluid] keys, docs/FLUID.md). Throws
/// ConfigError for another model or a grid that cannot work.
StokesEngine make_stokes_engine(const Config& cfg, Grains g, double dt);

}  // namespace sedpack
