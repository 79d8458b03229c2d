// The drag closure of the grain-fluid coupling (docs/PHYSICS.md section 7, docs/FLUID.md): the
// coefficient beta of F_D = beta (u - v) of one grain, from its relative velocity, its shape and
// orientation, and the local fluid volume fraction. One function for the engine's gather (every
// mobile grain) and the Stokes model (the fixed grains, which the engine does not integrate), so
// both apply the same law with the same operations.
#pragma once

#include "sedpack/config/params.hpp"
#include "sedpack/forces/drag.hpp"
#include "sedpack/geometry/forced_inline.hpp"
#include "sedpack/geometry/spheroid.hpp"

namespace sedpack {

/// The fluid's part of the closure, fixed for a run.
struct DragClosure {
  double fluid_density = 0.0;  ///< [kg/m^3]
  double viscosity = 0.0;      ///< [Pa s]
  DragArea area = DragArea::Projected;

  /// beta for the relative velocity rel = u - v of a grain of shape `shape` (constants `ds`) with
  /// symmetry axis `axis`, at fluid volume fraction eps (below 1: the Di Felice correction; 1:
  /// the single-grain law). The projected area is taken normal to rel (+z when rel = 0).
  [[nodiscard]] SEDPACK_ALWAYS_INLINE double beta(const Vec3& rel, const Spheroid& shape,
                                                  const Vec3& axis, const DragShape& ds,
                                                  double eps) const {
    const double speed = rel.norm();
    const Vec3 dir = speed > 0.0 ? Vec3(rel / speed) : Vec3(Vec3::UnitZ());
    return beta_at(speed, shape.projected_area(axis, dir), ds, eps);
  }
  /// beta at relative speed `speed` for a grain whose projected area normal to the relative
  /// velocity is aperp (any shape; `beta` is this for a spheroid).
  [[nodiscard]] SEDPACK_ALWAYS_INLINE double beta_at(double speed, double aperp,
                                                     const DragShape& ds, double eps) const {
    const double ref = area == DragArea::Projected ? aperp : ds.ref_area;
    return eps < 1.0 ? di_felice_beta(fluid_density, viscosity, speed, aperp, ref, ds, eps)
                     : drag_beta(fluid_density, viscosity, speed, aperp, ref, ds);
  }
};

}  // namespace sedpack
