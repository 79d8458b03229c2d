// Measurements of a static packing (docs/ANALYSIS.md): bed extent from the solid-fraction profile,
// packing fraction Phi from exact slab volumes, contact number Z (with and without rattlers),
// orientational order chi, nematic order S2 with its director, and Q_zz; the profile Phi(z) with
// per-bin Z and chi; histograms of |cos theta| and of contacts per grain.
//
// Every definition and decision (how "bulk" is estimated, which grains count, what an empty
// packing returns) is written down in docs/ANALYSIS.md.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <vector>

#include "sedpack/config/params.hpp"
#include "sedpack/contact/periodic.hpp"
#include "sedpack/state/contact_record.hpp"
#include "sedpack/state/grains.hpp"

namespace sedpack {

/// One height bin [z_lo, z_hi) of the profile.
struct ProfileBin {
  double z_lo = 0.0;
  double z_hi = 0.0;
  double phi = 0.0;             ///< exact solid fraction of all grains (fixed included) in the bin
  std::int64_t n_centres = 0;   ///< mobile grains whose centres lie in the bin
  double contact_number = 0.0;  ///< mean contacts of those grains (NaN if none)
  double chi = 0.0;             ///< 1 - 3<cos^2 theta> of those grains (NaN if none or spheres)
};

/// counts[k] = number of values in [edges[k], edges[k+1]) (the last bin also takes its upper edge).
struct Histogram {
  std::vector<double> edges;
  std::vector<std::int64_t> counts;
};

/// The order of one body axis over the triaxial grains of the slab (docs/ANALYSIS.md).
struct AxisOrder {
  double chi = 0.0, s2 = 0.0, qzz = 0.0;
  Vec3 director = Vec3::Zero();  ///< z >= 0
};

struct AnalysisResult {
  double bed_bottom = 0.0;               ///< [m] top of the fixed base layer
  double bed_top = 0.0;                  ///< [m] where Phi(z) falls below half its bulk value
  std::array<double, 2> slab{0.0, 0.0};  ///< [m] [z_lo, z_hi] of the measuring slab
  double packing_fraction = 0.0;
  double contact_number = 0.0;
  double contact_number_no_rattlers = 0.0;
  std::optional<double> chi, s2, qzz;  ///< nullopt for spheres (every grain has a == b)
  std::optional<Vec3> director;        ///< eigenvector of S2, z >= 0; nullopt for spheres
  std::int64_t n_particles = 0;        ///< mobile grains
  std::int64_t n_in_slab = 0;          ///< mobile grains whose centres lie in the slab
  std::vector<ProfileBin> profile;
  Histogram cos_theta;      ///< |cos theta| of the (non-spherical) mobile grains in the slab
  Histogram contact_count;  ///< contacts per mobile grain in the slab, unit bins 0..max
  /// Body x, y and z axes of the triaxial mobile grains in the slab; empty without triaxial
  /// grains. (chi, s2, qzz and director above are of the tracked axis, body z, of every
  /// non-spherical grain.)
  std::vector<AxisOrder> body_axes;
};

/// Top of the fixed base layer: max over fixed grains of z + H, or floor_z when there are none.
[[nodiscard]] double base_layer_top(const Grains& g, double floor_z = 0.0);

/// The analysis of docs/ANALYSIS.md. `contacts` may hold non-touching records (overlap <= 0):
/// they are ignored. Throws std::invalid_argument on a contact index out of range or bad params.
[[nodiscard]] AnalysisResult analyze_packing(const Grains& g, const ContactList& contacts,
                                             const PeriodicXY& box, const AnalysisParams& p);

/// Geometric contact network of a saved state: every pair with Perram-Wertheim overlap > 0 (cell
/// list in x, y, z with minimum image, O(N)) plus floor contacts at floor_z (j = -1), leaving out
/// pairs of two fixed grains and floor contacts of fixed grains (no force acts there).
/// fn = normal_stiffness * overlap (the elastic part), ft = NaN. Records have i < j (floor: j =
/// -1), sorted by (i, j); the contact point is wrapped into the box.
[[nodiscard]] ContactList find_contacts(const Grains& g, const PeriodicXY& box,
                                        double normal_stiffness, double floor_z = 0.0);

/// A warning when the slab holds no grain centre (an explicit analysis.slab off the bed: its
/// Phi = 0 is not a measurement); empty otherwise. Written to stderr and to summary.json's
/// "warnings".
[[nodiscard]] std::string empty_slab_warning(const AnalysisResult& r);

/// summary.json fields (named as in docs/FORMATS.md); NaN and nullopt become null.
[[nodiscard]] nlohmann::json analysis_to_json(const AnalysisResult& r);

/// profile.csv: header z_lo,z_hi,phi,n_centres,contact_number,chi; NaN written as "nan".
void write_profile_csv(const AnalysisResult& r, const std::filesystem::path& path);

}  // namespace sedpack
