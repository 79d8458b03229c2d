// One contact of the final contact network (contacts.csv), in grain indices.
#pragma once

#include <cstdint>
#include <vector>

#include "sedpack/geometry/types.hpp"

namespace sedpack {

struct ContactRecord {
  std::int64_t i = 0;           ///< index of the first grain
  std::int64_t j = -1;          ///< index of the second grain, -1 for the floor
  Vec3 point = Vec3::Zero();    ///< contact point [m]
  Vec3 normal = Vec3::UnitZ();  ///< unit normal from i to j
  double overlap = 0.0;         ///< linear overlap xi_n [m]
  double fn = 0.0;              ///< normal force magnitude [N]
  double ft = 0.0;              ///< tangential force magnitude [N] (NaN when not known)
};

using ContactList = std::vector<ContactRecord>;

}  // namespace sedpack
