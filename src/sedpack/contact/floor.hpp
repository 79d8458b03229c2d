// Ellipsoid-plane contact with a horizontal floor at z = z_floor (docs/PHYSICS.md section 4):
// half-height H = sqrt(e_z^T Q e_z), overlap H - (c_z - z_floor), contact point c - Q e_z / H.
#pragma once

#include <cmath>

#include "sedpack/contact/oriented.hpp"
#include "sedpack/geometry/forced_inline.hpp"

namespace sedpack {

struct FloorContact {
  bool touching = false;
  double overlap = 0.0;       ///< [m], > 0 when touching
  Vec3 point = Vec3::Zero();  ///< the grain's lowest point
};

[[nodiscard]] SEDPACK_ALWAYS_INLINE inline FloorContact floor_contact(const OrientedSpheroid& g,
                                                                      double z_floor) {
  FloorContact out;
  const Vec3 Qez = g.Q(Vec3::UnitZ());
  const double H = std::sqrt(Qez.z());
  out.overlap = H - (g.c.z() - z_floor);
  out.touching = out.overlap > 0.0;
  out.point = g.c - Qez / H;
  return out;
}

}  // namespace sedpack
