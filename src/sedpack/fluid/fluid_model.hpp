// The interface between grains and a fluid model. A model provides, at a grain, the fluid
// velocity u, the pressure gradient grad p (total: hydrostatic included, so -V grad p is the
// buoyancy) and half the vorticity, and receives back the drag each grain feels (two-way
// coupling). Models are compile-time policies (the FluidModelPolicy concept): the engine is
// instantiated once per run for the chosen model. To add a model, write a class with these
// three members, give it an archive(ar) member for its state (Engine::archive calls it when it
// exists), and dispatch to it in engine/factory.cpp
// and engine/run.cpp (see ARCHITECTURE.md).
#pragma once

#include <concepts>
#include <cstddef>

#include "sedpack/state/grains.hpp"

namespace sedpack {

struct FluidSample {
  Vec3 u = Vec3::Zero();          ///< fluid velocity [m/s]
  Vec3 grad_p = Vec3::Zero();     ///< total pressure gradient [Pa/m]
  Vec3 half_curl = Vec3::Zero();  ///< (curl u) / 2 [1/s]
  /// Fluid volume fraction for the voidage correction of the drag (Di Felice, drag.hpp);
  /// 1 = no correction (the single-grain drag law).
  double eps = 1.0;
};

template <class F>
concept FluidModelPolicy = requires(F f, const F cf, const Grains& g, std::size_t k, const Vec3& v,
                                    double dt) {
  {f.begin_step(g, dt)};                             // update the fluid from the grains
  { cf.sample(k, v) } -> std::same_as<FluidSample>;  // fluid state at grain k, position v
  // drag beta (u - v) on grain k and its coefficient beta (the reaction goes to the fluid)
  {f.deposit(k, v, dt)};
};

/// Fluid at rest with hydrostatic pressure: u = 0, grad p = rho_f g (g the gravity vector,
/// (0, 0, -9.81) m/s^2 by default).
class QuiescentFluid {
 public:
  QuiescentFluid(double density, const Vec3& gravity) : grad_p_(density * gravity) {}
  /// begin_step does nothing: the engine may then run the drift and the forces of a step in one
  /// parallel region (a model that reads the grains in begin_step must not declare this).
  static constexpr bool kBeginStepIsNoop = true;
  void begin_step(const Grains& /*g*/, double /*dt*/) {}
  [[nodiscard]] FluidSample sample(std::size_t /*k*/, const Vec3& /*x*/) const {
    FluidSample s;
    s.grad_p = grad_p_;
    return s;
  }
  void deposit(std::size_t /*k*/, const Vec3& /*drag*/, double /*beta*/) {}

 private:
  Vec3 grad_p_;
};

static_assert(FluidModelPolicy<QuiescentFluid>);

}  // namespace sedpack
