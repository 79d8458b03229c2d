#include "sedpack/analysis/structure.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>

namespace sedpack {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

}  // namespace

StructureResult analyze_structure(const Grains& g, const ContactList& contacts,
                                  const PeriodicXY& box, const AnalysisResult& packing,
                                  int rattler_contacts) {
  StructureResult s;
  const std::size_t n = g.size();
  const double lo = packing.slab[0], hi = packing.slab[1];
  const auto in_slab = [&](std::int64_t k) {
    const auto i = static_cast<std::size_t>(k);
    return g.fixed[i] == 0 && g.x[i].z() >= lo && g.x[i].z() < hi;
  };

  // --- fabric and normal forces: grain-grain contacts touching a mobile grain of the slab ---
  Mat3 nn = Mat3::Zero();
  std::vector<double> forces;
  for (const ContactRecord& c : contacts) {
    if (!(c.overlap > 0.0) || c.j < 0) continue;
    if (!in_slab(c.i) && !in_slab(c.j)) continue;
    nn += c.normal * c.normal.transpose();
    ++s.fabric_contacts;
    if (std::isfinite(c.fn)) forces.push_back(c.fn);
  }
  if (s.fabric_contacts > 0) {
    s.fabric = nn / static_cast<double>(s.fabric_contacts);
    const Eigen::SelfAdjointEigenSolver<Mat3> eig(s.fabric, Eigen::EigenvaluesOnly);
    for (int k = 0; k < 3; ++k)
      s.fabric_eigenvalues[static_cast<std::size_t>(k)] = eig.eigenvalues()[k];
    const Mat3 dev = s.fabric - Mat3::Identity() / 3.0;
    s.fabric_anisotropy = std::sqrt(1.5 * dev.cwiseProduct(dev).sum());
  } else {
    s.fabric_eigenvalues = {kNaN, kNaN, kNaN};
  }
  s.force_ratio.edges.resize(kForceBins + 1);
  for (int k = 0; k <= kForceBins; ++k) {
    s.force_ratio.edges[static_cast<std::size_t>(k)] = kForceRatioMax * k / kForceBins;
  }
  s.force_ratio.counts.assign(kForceBins, 0);
  if (!forces.empty()) {
    double sum = 0.0;
    for (double f : forces) sum += f;
    s.mean_normal_force = sum / static_cast<double>(forces.size());
    if (s.mean_normal_force > 0.0) {
      const double width = kForceRatioMax / kForceBins;
      for (double f : forces) {
        const double ratio = f / s.mean_normal_force;
        const auto k = static_cast<std::int64_t>(std::floor(ratio / width));
        if (k >= kForceBins) {
          ++s.force_overflow;
        } else {
          ++s.force_ratio.counts[static_cast<std::size_t>(std::max<std::int64_t>(k, 0))];
        }
      }
    }
  }

  // --- recursive rattler removal over the whole network ---
  std::vector<std::uint8_t> active(n, 1);
  std::vector<std::int64_t> count(n, 0);
  for (bool changed = true; changed;) {
    std::fill(count.begin(), count.end(), 0);
    for (const ContactRecord& c : contacts) {
      if (!(c.overlap > 0.0)) continue;
      const auto i = static_cast<std::size_t>(c.i);
      if (c.j < 0) {
        if (active[i]) ++count[i];
        continue;
      }
      const auto j = static_cast<std::size_t>(c.j);
      if (active[i] && active[j]) {
        ++count[i];
        ++count[j];
      }
    }
    changed = false;
    for (std::size_t i = 0; i < n; ++i) {
      if (active[i] && g.fixed[i] == 0 && count[i] < rattler_contacts) {
        active[i] = 0;
        changed = true;
      }
    }
  }
  std::int64_t solid = 0, solid_contacts = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!in_slab(static_cast<std::int64_t>(i))) continue;
    if (active[i]) {
      ++solid;
      solid_contacts += count[i];
    } else {
      ++s.rattlers;
    }
  }
  s.contact_number_no_rattlers =
      solid > 0 ? static_cast<double>(solid_contacts) / static_cast<double>(solid) : kNaN;

  // --- g(r) ---
  std::vector<double> diameters;
  for (std::size_t i = 0; i < n; ++i) {
    if (g.fixed[i] == 0) {
      const bool triaxial = g.is_triaxial(i);
      diameters.push_back(
          2.0 * (triaxial ? g.ellipsoid(i).equivalent_radius() : g.shape[i].equivalent_radius()));
    }
  }
  if (diameters.empty() || !std::isfinite(lo) || !std::isfinite(hi) || !(hi > lo)) return s;
  std::nth_element(diameters.begin(), diameters.begin() + diameters.size() / 2, diameters.end());
  s.diameter = diameters[diameters.size() / 2];
  const double r_max = std::min(kRdfRangeDiameters * s.diameter, 0.5 * std::min(box.lx, box.ly));
  const double zb = packing.bed_bottom, zt = packing.bed_top;
  if (!(r_max > 0.0) || !(zt > zb)) return s;
  // The bed is the layer zb <= z <= zt: neighbours are the centres in it, and each reference's
  // shells are cut to it (the volume of a spherical shell between two planes), so a reference
  // near the bed's bottom or top counts against the volume it can see.
  std::vector<std::size_t> refs, bed;
  std::int64_t in_slab_all = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double z = g.x[i].z();
    if (z >= lo && z < hi) ++in_slab_all;
    if (z >= zb && z <= zt) bed.push_back(i);
    if (in_slab(static_cast<std::int64_t>(i)) && z >= zb && z <= zt) refs.push_back(i);
  }
  s.rdf_references = static_cast<std::int64_t>(refs.size());
  if (refs.empty() || in_slab_all == 0) return s;
  const double rho = static_cast<double>(in_slab_all) / (box.lx * box.ly * (hi - lo));
  const double dr = r_max / kRdfBins;
  // Volume of the ball of radius R about height zc between the planes zb and zt.
  const auto cut_ball = [&](double R, double zc) {
    const double a = std::max(-R, zb - zc), b = std::min(R, zt - zc);
    if (!(b > a)) return 0.0;
    const auto prim = [R](double h) { return R * R * h - h * h * h / 3.0; };
    return kPi * (prim(b) - prim(a));
  };
  std::vector<std::int64_t> hist(kRdfBins, 0);
  std::vector<double> seen(kRdfBins, 0.0);  // sum over references of the shell volume in the bed
  std::sort(bed.begin(), bed.end(),
            [&](std::size_t a, std::size_t b) { return g.x[a].z() < g.x[b].z(); });
  for (const std::size_t i : refs) {
    const double zi = g.x[i].z();
    for (int k = 0; k < kRdfBins; ++k) {
      seen[static_cast<std::size_t>(k)] += cut_ball((k + 1) * dr, zi) - cut_ball(k * dr, zi);
    }
    // The bed's grains sorted by height: scan those within r_max in z (minimum image in x, y).
    auto it = std::lower_bound(bed.begin(), bed.end(), zi - r_max,
                               [&](std::size_t k, double z) { return g.x[k].z() < z; });
    for (; it != bed.end() && g.x[*it].z() <= zi + r_max; ++it) {
      if (*it == i) continue;
      const double r = box.minimum_image(g.x[*it] - g.x[i]).norm();
      if (r < r_max) ++hist[static_cast<std::size_t>(std::min<double>(r / dr, kRdfBins - 1))];
    }
  }
  s.rdf_r.resize(kRdfBins);
  s.rdf_g.resize(kRdfBins);
  double best = -1.0;
  for (int k = 0; k < kRdfBins; ++k) {
    const auto kk = static_cast<std::size_t>(k);
    s.rdf_r[kk] = (k + 0.5) * dr;
    s.rdf_g[kk] = seen[kk] > 0.0 ? static_cast<double>(hist[kk]) / (rho * seen[kk]) : kNaN;
    if (s.rdf_r[kk] <= kRdfPeakDiameters * s.diameter && s.rdf_g[kk] > best) {
      best = s.rdf_g[kk];
      s.rdf_peak = s.rdf_r[kk];
    }
  }
  return s;
}

nlohmann::json structure_to_json(const StructureResult& s) {
  using nlohmann::json;
  const auto num = [](double v) { return std::isfinite(v) ? json(v) : json(nullptr); };
  json f = json::array();
  for (int r = 0; r < 3; ++r) {
    f.push_back(json::array({num(s.fabric(r, 0)), num(s.fabric(r, 1)), num(s.fabric(r, 2))}));
  }
  json e = json::array(), c = json::array(), rr = json::array(), gg = json::array();
  for (double x : s.force_ratio.edges) e.push_back(num(x));
  for (std::int64_t k : s.force_ratio.counts) c.push_back(k);
  for (double x : s.rdf_r) rr.push_back(num(x));
  for (double x : s.rdf_g) gg.push_back(num(x));
  json j;
  j["fabric"] = f;
  j["fabric_eigenvalues"] = json::array(
      {num(s.fabric_eigenvalues[0]), num(s.fabric_eigenvalues[1]), num(s.fabric_eigenvalues[2])});
  j["fabric_anisotropy"] = num(s.fabric_anisotropy);
  j["fabric_contacts"] = s.fabric_contacts;
  j["rattlers"] = s.rattlers;
  j["contact_number_no_rattlers"] = num(s.contact_number_no_rattlers);
  j["mean_normal_force"] = num(s.mean_normal_force);
  j["force_ratio"] = json{{"edges", e}, {"counts", c}, {"overflow", s.force_overflow}};
  j["diameter"] = num(s.diameter);
  j["rdf"] = json{{"r", rr}, {"g", gg}, {"references", s.rdf_references}};
  j["rdf_peak"] = num(s.rdf_peak);
  return j;
}

}  // namespace sedpack
