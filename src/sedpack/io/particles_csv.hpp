// particles.csv (docs/FORMATS.md): the grain state, one grain a row, with the header
//   id,x,y,z,qw,qx,qy,qz,vx,vy,vz,wx,wy,wz,a,b,fixed
// Written by every run as its final state and read back as an initial state
// (`particles.initial = "file.csv"`) or by `sedpack analyze`.
#pragma once

#include <array>
#include <filesystem>
#include <string_view>

#include "sedpack/io/input_error.hpp"
#include "sedpack/state/grains.hpp"

namespace sedpack {

/// The columns of particles.csv, in the order they are written.
inline constexpr std::array<std::string_view, 17> kParticleColumns = {
    "id", "x",  "y",  "z",  "qw", "qx", "qy", "qz",   "vx",
    "vy", "vz", "wx", "wy", "wz", "a",  "b",  "fixed"};

/// The optional column after b: the body-y semi-axis c of triaxial grains (absent = a; a is
/// along body x, b along body z, the spheroid's symmetry axis). Written when the grains have it
/// (Grains::c), read when the header has it.
inline constexpr std::string_view kParticleColumnC = "c";

/// Writes every grain with 17 significant digits ("{:.17g}"), so that reading the file back
/// gives bit-identical doubles. Written atomically (write_file_atomically).
void write_particles_csv(const Grains& g, const std::filesystem::path& path);

/// Reads a particles.csv: the file's text, parsed by parse_particles_csv with the path as name.
/// A file that cannot be read is refused with InputError "FILE: cannot open ...".
[[nodiscard]] Grains read_particles_csv(const std::filesystem::path& path, double density);

/// Parses the text of a particles.csv; `name` stands for the file in every message. Columns are
/// found by header name, in any order; extra columns are ignored, so hand-written files work.
/// A UTF-8 byte order mark at the start of the text is skipped. Blank lines and lines starting
/// with '#' are skipped.
/// Mass and inertia follow from `density` (Grains::add); velocities come from the file; forces
/// and torques start at zero.
///
/// Rejected with InputError "FILE:LINE: column 'NAME': ..." (file, 1-based line, column):
/// an empty file or one without data rows, a missing or repeated header column, a row with a
/// different number of fields than the header, a non-numeric or non-finite value, a
/// non-integer id, duplicate ids, a or b <= 0, a > b (grains are prolate: a <= b), fixed not
/// 0 or 1, and an orientation quaternion whose norm differs from 1 by more than 1e-6.
/// A quaternion within that tolerance is normalised; one that is already unit to rounding
/// (|norm - 1| <= 4 ulp, as every file sedpack writes) is kept bit for bit, so a written
/// state reads back exactly. A density that is not positive and finite is a programming error
/// (the config refuses it): std::invalid_argument.
[[nodiscard]] Grains parse_particles_csv(std::string_view text, const std::string& name,
                                         double density);

}  // namespace sedpack
