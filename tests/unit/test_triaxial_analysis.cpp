// The packing analysis of triaxial grains (Grains::c; docs/ANALYSIS.md, "Triaxial grains"):
// Phi from the ellipsoids' exact slab volumes, the order of each body axis, and the geometric
// contact network with the 3x3 contact function.
#include <gtest/gtest.h>

#include <cmath>

#include "sedpack/analysis/packing.hpp"

using namespace sedpack;

namespace {

constexpr double kRv = 2e-3;
const Ellipsoid kE = Ellipsoid::from_equivalent_radius(kRv, {1.0, 0.7, 0.5});

/// A 4 x 4 x 3 lattice of triaxial grains with orientation q, pitch 3 bounding radii, in a box
/// of 4 pitches, the lowest layer 2 pitches above the floor.
Grains lattice(const Quat& q, PeriodicXY& box) {
  const double pitch = 3.0 * kE.bounding_radius();
  box = {4.0 * pitch, 4.0 * pitch};
  Grains g;
  int id = 0;
  for (int iz = 0; iz < 3; ++iz) {
    for (int iy = 0; iy < 4; ++iy) {
      for (int ix = 0; ix < 4; ++ix) {
        g.add(id++, kE, 2500.0, Vec3((ix + 0.5) * pitch, (iy + 0.5) * pitch, (iz + 2.0) * pitch), q,
              false);
      }
    }
  }
  return g;
}

}  // namespace

// A slab that holds every grain whole gives Phi = N V / (A h); one that cuts each layer through
// the centres holds exactly half of each cut grain (an ellipsoid is symmetric about its centre).
TEST(TriaxialAnalysis, PhiIsTheEllipsoidsSlabVolume) {
  PeriodicXY box;
  const Quat q(Eigen::AngleAxisd(0.8, Vec3(1.0, 2.0, 3.0).normalized()));
  const Grains g = lattice(q, box);
  const double pitch = 3.0 * kE.bounding_radius();
  const double area = box.lx * box.ly;
  AnalysisParams p;
  p.slab = std::array<double, 2>{1.0 * pitch, 5.0 * pitch};
  const AnalysisResult whole = analyze_packing(g, {}, box, p);
  EXPECT_NEAR(whole.packing_fraction, 48.0 * kE.volume() / (area * 4.0 * pitch),
              1e-12 * whole.packing_fraction);
  // From the middle layer's centre plane to the top layer's: half the middle layer, half the
  // top one.
  p.slab = std::array<double, 2>{3.0 * pitch, 4.0 * pitch};
  const AnalysisResult cut = analyze_packing(g, {}, box, p);
  EXPECT_NEAR(cut.packing_fraction, 16.0 * kE.volume() / (area * pitch),
              1e-12 * cut.packing_fraction);
}

// Every grain with its body x axis along lab z and body z along lab x: chi of body x is -2
// (cos^2 = 1), of body y and z 1 (cos^2 = 0); S2 is 1 for each axis (all aligned), with the
// directors along z, y and x. The top-level chi is that of body z.
TEST(TriaxialAnalysis, EachBodyAxisHasItsOwnOrder) {
  PeriodicXY box;
  // Rotation by -90 degrees about y: body x -> lab z, body z -> lab x.
  const Quat q(Eigen::AngleAxisd(-kPi / 2.0, Vec3::UnitY()));
  const Grains g = lattice(q, box);
  const double pitch = 3.0 * kE.bounding_radius();
  AnalysisParams p;
  p.slab = std::array<double, 2>{1.0 * pitch, 5.0 * pitch};
  const AnalysisResult r = analyze_packing(g, {}, box, p);
  ASSERT_EQ(r.body_axes.size(), 3U);
  EXPECT_NEAR(r.body_axes[0].chi, -2.0, 1e-12);
  EXPECT_NEAR(r.body_axes[1].chi, 1.0, 1e-12);
  EXPECT_NEAR(r.body_axes[2].chi, 1.0, 1e-12);
  for (const AxisOrder& o : r.body_axes) EXPECT_NEAR(o.s2, 1.0, 1e-12);
  EXPECT_NEAR(std::fabs(r.body_axes[0].director.z()), 1.0, 1e-12);
  EXPECT_NEAR(std::fabs(r.body_axes[1].director.y()), 1.0, 1e-12);
  EXPECT_NEAR(std::fabs(r.body_axes[2].director.x()), 1.0, 1e-12);
  ASSERT_TRUE(r.chi.has_value());
  EXPECT_NEAR(*r.chi, 1.0, 1e-12);
  const nlohmann::json j = analysis_to_json(r);
  ASSERT_TRUE(j.contains("body_axes"));
  EXPECT_EQ(j["body_axes"][0]["axis"], "x");
  EXPECT_NEAR(j["body_axes"][0]["chi"].get<double>(), -2.0, 1e-12);
  // A spheroid state has no body_axes.
  Grains s;
  s.add(0, Spheroid::from_equivalent_radius(kRv, 0.6), 2500.0, Vec3(0.01, 0.01, 0.01), q, false);
  EXPECT_FALSE(analysis_to_json(analyze_packing(s, {}, box, p)).contains("body_axes"));
}

// Two triaxial grains side by side along x, their long axes (body x) on the line of centres,
// closer than 2 ax by delta: one contact of overlap delta; a grain lower than its half-height
// az above the floor touches it by the difference. Turned by 90 degrees about z (body y along
// the line of centres) the same pair is 2 (ax - ay) - delta apart: no contact.
TEST(TriaxialAnalysis, ContactsFollowTheTriaxialShape) {
  const PeriodicXY box{0.05, 0.05};
  const double delta = 1e-5;
  Grains g;
  g.add(0, kE, 2500.0, Vec3(0.01, 0.01, 0.01), Quat::Identity(), false);
  g.add(1, kE, 2500.0, Vec3(0.01 + 2.0 * kE.ax - delta, 0.01, 0.01), Quat::Identity(), false);
  g.add(2, kE, 2500.0, Vec3(0.03, 0.03, kE.az - 2e-6), Quat::Identity(), false);
  const ContactList c = find_contacts(g, box, 1e5);
  ASSERT_EQ(c.size(), 2U);
  EXPECT_EQ(c[0].i, 0);
  EXPECT_EQ(c[0].j, 1);
  EXPECT_NEAR(c[0].overlap, delta, 1e-3 * delta);
  EXPECT_NEAR(std::fabs(c[0].normal.x()), 1.0, 1e-9);
  EXPECT_EQ(c[1].i, 2);
  EXPECT_EQ(c[1].j, -1);
  EXPECT_NEAR(c[1].overlap, 2e-6, 1e-12);
  Grains turned = g;
  const Quat qz(Eigen::AngleAxisd(kPi / 2.0, Vec3::UnitZ()));
  turned.q[0] = turned.q[1] = qz;
  const ContactList none = find_contacts(turned, box, 1e5);
  ASSERT_EQ(none.size(), 1U);  // the floor contact only
  EXPECT_EQ(none[0].j, -1);
}
