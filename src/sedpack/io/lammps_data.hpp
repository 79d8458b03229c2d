// A grain state as a LAMMPS data file (`atom_style ellipsoid`, `units si`), so that a packing can
// be continued or compressed in LAMMPS and a LAMMPS state can start a sedpack run
// (`particles.initial = "state.data"`). docs/FORMATS.md, "LAMMPS data files", has the layout:
//   Atoms # ellipsoid      atom-ID atom-type ellipsoidflag density x y z
//   Ellipsoids             atom-ID shapex shapey shapez quatw quati quatj quatk
//   Velocities             atom-ID vx vy vz lx ly lz   (l: angular momentum, lab frame)
// with LAMMPS ID = sedpack id + 1 (LAMMPS ids start at 1), atom type 1 = mobile, 2 = fixed, and
// the shape as the three diameters (2a, 2c, 2b) along the body axes (b along body z, as in
// sedpack, c = a for a spheroid; the quaternion maps body to lab in both codes).
#pragma once

#include <filesystem>

#include "sedpack/contact/periodic.hpp"
#include "sedpack/io/input_error.hpp"
#include "sedpack/state/grains.hpp"

namespace sedpack {

/// Writes g (atomically, numbers with 17 significant digits). The box is [0, lx) x [0, ly) (the
/// periodic sides) and in z from min(0, lowest grain bottom) to the highest grain top plus
/// one grain length.
void write_lammps_data(const Grains& g, const PeriodicXY& box, const std::filesystem::path& path);

/// What read_lammps_data found besides the grains.
struct LammpsBox {
  double xlo = 0, xhi = 0, ylo = 0, yhi = 0, zlo = 0, zhi = 0;
};

/// Reads a LAMMPS data file written by write_lammps_data or by LAMMPS (`write_data`) for
/// atom_style ellipsoid: every atom must be an ellipsoid (flag 1) with an Ellipsoids line of three
/// positive diameters (shapex = shapey: a spheroid about body z; otherwise a triaxial grain with
/// Grains::c = shapey / 2), of atom type 1 or 2, and of
/// `density` (sedpack has one density for all grains: particles.density; 0: the first atom's,
/// and every other atom must have the same). Positions are shifted
/// by (-xlo, -ylo, 0) so that the box starts at the origin. Velocities are optional (zero when
/// absent). Refused with InputError "FILE:LINE: ..." naming the problem.
[[nodiscard]] Grains read_lammps_data(const std::filesystem::path& path, double density,
                                      LammpsBox* box = nullptr);

/// Whether `path` names a LAMMPS data file by its extension (.data, .lmp, .lammps).
[[nodiscard]] bool is_lammps_data_path(const std::filesystem::path& path);

}  // namespace sedpack
