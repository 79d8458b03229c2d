// Extended XYZ for OVITO: one frame, one grain a line, with the per-particle properties OVITO
// draws ellipsoids from ("Aspherical Shape" = semi-axes a,a,b; "Orientation" = quaternion in
// OVITO's order qx,qy,qz,qw) and the periodic cell in the Lattice= header.
#pragma once

#include <filesystem>
#include <limits>

#include "sedpack/contact/periodic.hpp"
#include "sedpack/state/grains.hpp"

namespace sedpack {

/// The Properties= specification written in the comment line.
inline constexpr const char* kXyzProperties =
    "species:S:1:id:I:1:pos:R:3:velo:R:3:aspherical_shape:R:3:orientation:R:4:fixed:I:1:"
    "cos_theta:R:1";

/// Writes g atomically. The cell is [0, lx) x [0, ly) (periodic, pbc="T T F") and in z runs
/// from min(0, lowest grain bottom) to the highest grain top plus a margin of one grain
/// length (2 max b), so the whole bed and the grains above it sit inside the cell. A finite
/// `time` is written as Time= in the header.
void write_extended_xyz(const Grains& g, const PeriodicXY& box, const std::filesystem::path& path,
                        double time = std::numeric_limits<double>::quiet_NaN());

}  // namespace sedpack
