// docs/FORMATS.md: particles.csv (bitwise round trip, input validation with file, line and
// column in every message), contacts.csv, series.csv resume, VTU frames + pvd, extended XYZ.
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Eigenvalues>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "sedpack/io/contacts_csv.hpp"
#include "sedpack/io/csv_text.hpp"
#include "sedpack/io/lammps_data.hpp"
#include "sedpack/io/particles_csv.hpp"
#include "sedpack/io/scripts.hpp"
#include "sedpack/io/series.hpp"
#include "sedpack/io/vtk.hpp"
#include "sedpack/io/xyz.hpp"

using namespace sedpack;
namespace fs = std::filesystem;

namespace {

// A fresh directory per test, removed at the end.
class IoTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           (std::string("sedpack_io_") + info->name() + "_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  fs::path dir_;
};

std::string slurp(const fs::path& p) {
  std::ifstream is(p, std::ios::binary);
  std::ostringstream ss;
  ss << is.rdbuf();
  return ss.str();
}

void spit(const fs::path& p, const std::string& s) {
  std::ofstream os(p, std::ios::binary);
  os << s;
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  for (auto l : csv::split_lines(text)) out.emplace_back(l);
  return out;
}

std::uint64_t bits(double v) {
  return std::bit_cast<std::uint64_t>(v);
}

// Random grains with awkward numbers: negative zero, subnormals, huge and tiny magnitudes.
Grains random_grains(std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> gauss;
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  Grains g;
  for (std::size_t i = 0; i < n; ++i) {
    const double alpha = 0.3 + 0.7 * uni(rng);
    const Spheroid s = Spheroid::from_equivalent_radius(2e-3 * (0.5 + uni(rng)), alpha);
    const Quat q = quaternion_from_gaussians(gauss(rng), gauss(rng), gauss(rng), gauss(rng));
    Vec3 x(0.1 * uni(rng), 0.1 * uni(rng), 0.8 * uni(rng));
    g.add(static_cast<std::int64_t>(1000 + 7 * i), s, 2700.0, x, q, uni(rng) < 0.2);
    g.v.back() = Vec3(gauss(rng), gauss(rng) * 1e-12, gauss(rng) * 1e3);
    g.w.back() = Vec3(gauss(rng) * 1e5, gauss(rng), gauss(rng) * 1e-300);
  }
  g.x[0].z() = -0.0;
  g.v[1].x() = std::numeric_limits<double>::denorm_min();
  g.w[2].y() = 1.0 / 3.0;
  g.v[3].y() = -std::numeric_limits<double>::max();
  return g;
}

// A minimal valid particles.csv row, for building the malformed cases.
const std::string kHeader = "id,x,y,z,qw,qx,qy,qz,vx,vy,vz,wx,wy,wz,a,b,fixed\n";
const std::string kRow1 = "1,0.01,0.02,0.03,1,0,0,0,0,0,0,0,0,0,0.001,0.002,0\n";
const std::string kRow2 = "2,0.05,0.02,0.03,0,1,0,0,0,0,0,0,0,0,0.001,0.002,1\n";

}  // namespace

// ----------------------------------------------------------------------------- particles.csv

TEST_F(IoTest, ParticlesCsvRoundTripIsBitwise) {
  const Grains g = random_grains(200, 42);
  const fs::path p = dir_ / "particles.csv";
  write_particles_csv(g, p);
  EXPECT_EQ(lines_of(slurp(p)).at(0) + "\n", kHeader);

  const Grains r = read_particles_csv(p, 2700.0);
  ASSERT_EQ(r.size(), g.size());
  for (std::size_t i = 0; i < g.size(); ++i) {
    SCOPED_TRACE(i);
    EXPECT_EQ(r.id[i], g.id[i]);
    EXPECT_EQ(r.fixed[i], g.fixed[i]);
    for (int k = 0; k < 3; ++k) {
      EXPECT_EQ(bits(r.x[i][k]), bits(g.x[i][k]));
      EXPECT_EQ(bits(r.v[i][k]), bits(g.v[i][k]));
      EXPECT_EQ(bits(r.w[i][k]), bits(g.w[i][k]));
    }
    for (int k = 0; k < 4; ++k) EXPECT_EQ(bits(r.q[i].coeffs()[k]), bits(g.q[i].coeffs()[k]));
    EXPECT_EQ(bits(r.shape[i].a), bits(g.shape[i].a));
    EXPECT_EQ(bits(r.shape[i].b), bits(g.shape[i].b));
    // Mass and inertia come from the density, exactly as Grains::add computes them.
    EXPECT_EQ(bits(r.mass[i]), bits(2700.0 * g.shape[i].volume()));
    EXPECT_EQ(r.inertia[i], g.shape[i].body_inertia(r.mass[i]));
    EXPECT_EQ(r.force[i], Vec3::Zero());
  }
  EXPECT_TRUE(std::signbit(r.x[0].z()));  // -0 survives
}

// A state with triaxial grains (Grains::c) gets the column c after b, and reads back bitwise
// with its mass and inertia those of the ellipsoid; a row's bad c is named.
TEST_F(IoTest, ParticlesCsvWithTriaxialGrainsHasColumnCAndRoundTrips) {
  Grains g = random_grains(20, 43);
  g.add(999999, Ellipsoid::from_equivalent_radius(2e-3, {1.0, 0.7, 0.5}), 2700.0,
        Vec3(0.01, 0.02, 0.03), Quat(Eigen::AngleAxisd(0.4, Vec3::UnitX())), false);
  ASSERT_TRUE(g.has_triaxial());
  const fs::path p = dir_ / "particles.csv";
  write_particles_csv(g, p);
  const std::string header = lines_of(slurp(p)).at(0);
  EXPECT_NE(header.find(",a,b,c,fixed"), std::string::npos) << header;
  const Grains r = read_particles_csv(p, 2700.0);
  ASSERT_EQ(r.size(), g.size());
  ASSERT_EQ(r.c.size(), g.size());
  for (std::size_t i = 0; i < g.size(); ++i) {
    SCOPED_TRACE(i);
    EXPECT_EQ(bits(r.c[i]), bits(g.c[i]));
    EXPECT_EQ(bits(r.shape[i].a), bits(g.shape[i].a));
    EXPECT_EQ(bits(r.shape[i].b), bits(g.shape[i].b));
    EXPECT_EQ(bits(r.mass[i]), bits(g.mass[i]));
    EXPECT_EQ(r.inertia[i], g.inertia[i]);
  }
  EXPECT_EQ(r.c[0], r.shape[0].a);  // the spheroids: c = a
  // A spheroid state has no column c.
  write_particles_csv(random_grains(3, 44), p);
  EXPECT_EQ(lines_of(slurp(p)).at(0) + "\n", kHeader);
  // A bad c is named by file, line and column.
  std::string text = std::string(kHeader);
  text.replace(text.find(",fixed"), 6, ",c,fixed");
  text += "7,0,0,0.01,1,0,0,0,0,0,0,0,0,0,0.002,0.001,-0.5,0\n";
  try {
    (void)parse_particles_csv(text, "bad.csv", 2700.0);
    FAIL() << "a negative c was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.csv:2: column 'c'"), std::string::npos) << e.what();
  }
}

TEST_F(IoTest, ParticlesCsvColumnsFoundByNameInAnyOrderExtraIgnored) {
  const fs::path p = dir_ / "hand.csv";
  spit(p,
       "# hand-written initial state\n"
       "fixed, b, a, color, wz,wy,wx,vz,vy,vx,qz,qy,qx,qw,z,y,x,id\r\n"
       "\n"
       "0, 0.004, 0.002, red, 6,5,4,3,2,1, 0,0,0.6,0.8, 0.3,0.2,0.1, 17\r\n"
       "1, 0.003, 0.003, blue, 0,0,0,0,0,0, 0,0,0,1, 0.03,0.02,0.01, 4\r\n");
  const Grains g = read_particles_csv(p, 1000.0);
  ASSERT_EQ(g.size(), 2u);
  EXPECT_EQ(g.id[0], 17);
  EXPECT_EQ(g.x[0], Vec3(0.1, 0.2, 0.3));
  EXPECT_EQ(g.v[0], Vec3(1, 2, 3));
  EXPECT_EQ(g.w[0], Vec3(4, 5, 6));
  EXPECT_DOUBLE_EQ(g.q[0].w(), 0.8);
  EXPECT_DOUBLE_EQ(g.q[0].x(), 0.6);
  EXPECT_EQ(g.shape[0].a, 0.002);
  EXPECT_EQ(g.shape[0].b, 0.004);
  EXPECT_EQ(g.fixed[0], 0);
  EXPECT_EQ(g.fixed[1], 1);
  EXPECT_EQ(g.id[1], 4);
  EXPECT_DOUBLE_EQ(g.mass[1], 1000.0 * 4.0 / 3.0 * kPi * 0.003 * 0.003 * 0.003);
}

TEST_F(IoTest, ParticlesCsvNearlyUnitQuaternionIsNormalised) {
  const fs::path p = dir_ / "q.csv";
  // norm = 1 + 5e-7: inside the 1e-6 tolerance, so accepted and normalised.
  spit(p, kHeader + "1,0,0,0,0.6000003,0.8000004,0,0,0,0,0,0,0,0,0.001,0.002,0\n");
  const Grains g = read_particles_csv(p, 2700.0);
  EXPECT_NEAR(g.q[0].norm(), 1.0, 4e-16);
  EXPECT_NEAR(g.q[0].w(), 0.6, 1e-15);
  EXPECT_NEAR(g.q[0].x(), 0.8, 1e-15);
}

namespace {

// Writes `content`, reads it, and checks the InputError text starts with "FILE:LINE: column
// 'COL'" and contains `detail`.
void expect_input_error(const fs::path& p, const std::string& content, int line,
                        const std::string& column, const std::string& detail) {
  spit(p, content);
  try {
    (void)read_particles_csv(p, 2700.0);
    ADD_FAILURE() << "no InputError for: " << content;
  } catch (const InputError& e) {
    const std::string msg = e.what();
    const std::string prefix = p.string() + ":" + std::to_string(line) + ": ";
    EXPECT_EQ(msg.rfind(prefix, 0), 0u) << msg;
    if (!column.empty()) {
      EXPECT_NE(msg.find("column '" + column + "'"), std::string::npos) << msg;
    }
    EXPECT_NE(msg.find(detail), std::string::npos) << msg;
  }
}

}  // namespace

TEST_F(IoTest, ParticlesCsvMalformedInputNamesFileLineAndColumn) {
  const fs::path p = dir_ / "bad.csv";
  // Missing column: header line 1, named column.
  expect_input_error(p, "id,x,y,z,qw,qy,qz,vx,vy,vz,wx,wy,wz,a,b,fixed\n" + kRow1, 1, "qx",
                     "missing");
  // Non-numeric value on the third line.
  expect_input_error(p, kHeader + kRow1 + "2,abc,0,0,1,0,0,0,0,0,0,0,0,0,0.001,0.002,0\n", 3, "x",
                     "'abc' is not a number");
  // Trailing junk after a number is not a number either.
  expect_input_error(p, kHeader + "1,0.01,0.02,0.03x,1,0,0,0,0,0,0,0,0,0,0.001,0.002,0\n", 2, "z",
                     "not a number");
  // Non-finite values.
  expect_input_error(p, kHeader + "1,0,0,0,1,0,0,0,0,0,inf,0,0,0,0.001,0.002,0\n", 2, "vz",
                     "not finite");
  expect_input_error(p, kHeader + "1,0,0,0,1,0,0,0,0,0,0,0,0,0,0.001,nan,0\n", 2, "b",
                     "not finite");
  // Wrong field count: the first missing field is named.
  expect_input_error(p, kHeader + kRow1 + kRow2 + "3,0,0,0,1,0,0,0,0,0,0,0,0,0,0.001\n", 4, "b",
                     "row has 15 fields, header has 17");
  // Quaternion norm 1.1.
  expect_input_error(p, kHeader + "1,0,0,0,1.1,0,0,0,0,0,0,0,0,0,0.001,0.002,0\n", 2, "qw",
                     "differs from 1 by more than");
  // Just outside the tolerance (norm 1 + 2e-6) is still rejected.
  expect_input_error(p, kHeader + "1,0,0,0,1.000002,0,0,0,0,0,0,0,0,0,0.001,0.002,0\n", 2, "qw",
                     "norm");
  // Semi-axes.
  expect_input_error(p, kHeader + "1,0,0,0,1,0,0,0,0,0,0,0,0,0,0,0.002,0\n", 2, "a", "> 0");
  expect_input_error(p, kHeader + "1,0,0,0,1,0,0,0,0,0,0,0,0,0,-0.001,0.002,0\n", 2, "a", "> 0");
  expect_input_error(p, kHeader + "1,0,0,0,1,0,0,0,0,0,0,0,0,0,0.001,0,0\n", 2, "b", "> 0");
  // a > b is an oblate grain, not an error: it loads with its semi-axes as written.
  {
    spit(p, kHeader + "1,0,0,0,1,0,0,0,0,0,0,0,0,0,0.003,0.002,0\n");
    const Grains g = read_particles_csv(p, 2700.0);
    ASSERT_EQ(g.size(), 1U);
    EXPECT_EQ(g.shape[0].a, 0.003);
    EXPECT_EQ(g.shape[0].b, 0.002);
    EXPECT_TRUE(g.shape[0].is_oblate());
  }
  // fixed must be 0 or 1.
  expect_input_error(p, kHeader + "1,0,0,0,1,0,0,0,0,0,0,0,0,0,0.001,0.002,2\n", 2, "fixed",
                     "0 or 1");
  expect_input_error(p, kHeader + "1,0,0,0,1,0,0,0,0,0,0,0,0,0,0.001,0.002,0.5\n", 2, "fixed",
                     "0 or 1");
  // Ids: integers, unique.
  expect_input_error(p, kHeader + kRow1 + kRow1, 3, "id", "duplicate id 1 (first on line 2)");
  expect_input_error(p, kHeader + "1.5,0,0,0,1,0,0,0,0,0,0,0,0,0,0.001,0.002,0\n", 2, "id",
                     "not an integer");
  // Repeated header column.
  expect_input_error(p, "id,x,y,z,qw,qx,qy,qz,vx,vy,vz,wx,wy,wz,a,b,fixed,x\n" + kRow1, 1, "x",
                     "twice");
  // Empty file, blank-only file, header without rows.
  expect_input_error(p, "", 1, "", "empty file");
  expect_input_error(p, "\n\n", 1, "", "empty file");
  expect_input_error(p, kHeader, 1, "id", "no grain rows");
}

TEST_F(IoTest, ParticlesCsvMissingFileIsInputError) {
  EXPECT_THROW((void)read_particles_csv(dir_ / "nope.csv", 2700.0), InputError);
  EXPECT_THROW((void)read_particles_csv(dir_ / "nope.csv", 0.0), std::invalid_argument);
}

// ------------------------------------------------------------------------------ contacts.csv

TEST_F(IoTest, ContactsCsvWritesIdsFloorAndEmptyUnknownFt) {
  Grains g;
  const Spheroid s{1e-3, 2e-3};
  g.add(10, s, 2700, Vec3(0, 0, 1e-3), Quat::Identity(), false);
  g.add(20, s, 2700, Vec3(1e-3, 0, 1e-3), Quat::Identity(), false);
  g.add(30, s, 2700, Vec3(2e-3, 0, 1e-3), Quat::Identity(), true);
  ContactList c(2);
  c[0].i = 0;
  c[0].j = 2;
  c[0].point = Vec3(0.1, 1.0 / 3.0, -0.0);
  c[0].normal = Vec3(0.6, 0, 0.8);
  c[0].overlap = 1e-7;
  c[0].fn = 0.25;
  c[0].ft = 0.125;
  c[1].i = 1;
  c[1].j = -1;
  c[1].overlap = 2e-9;
  c[1].fn = 3.0;
  c[1].ft = std::numeric_limits<double>::quiet_NaN();
  const fs::path p = dir_ / "contacts.csv";
  write_contacts_csv(g, c, p);

  const auto lines = lines_of(slurp(p));
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_EQ(lines[0], "i,j,xc,yc,zc,nx,ny,nz,overlap,fn,ft");
  const auto f1 = csv::split(lines[1]);
  ASSERT_EQ(f1.size(), 11u);
  EXPECT_EQ(f1[0], "10");  // ids, not indices
  EXPECT_EQ(f1[1], "30");
  EXPECT_EQ(bits(*csv::parse_double(f1[3])), bits(1.0 / 3.0));
  EXPECT_TRUE(std::signbit(*csv::parse_double(f1[4])));
  EXPECT_EQ(*csv::parse_double(f1[8]), 1e-7);
  EXPECT_EQ(*csv::parse_double(f1[10]), 0.125);
  const auto f2 = csv::split(lines[2]);
  ASSERT_EQ(f2.size(), 11u);
  EXPECT_EQ(f2[0], "20");
  EXPECT_EQ(f2[1], "-1");                     // floor
  EXPECT_EQ(*csv::parse_double(f2[7]), 1.0);  // default normal +z
  EXPECT_EQ(*csv::parse_double(f2[9]), 3.0);
  EXPECT_EQ(f2[10], "");  // unknown tangential force
  EXPECT_EQ(lines[2].back(), ',');

  c[1].j = 3;  // not a grain index
  EXPECT_THROW(write_contacts_csv(g, c, p), std::out_of_range);
}

// -------------------------------------------------------------------------------- series.csv

TEST_F(IoTest, SeriesWriterResumeTruncatesRowsAfterResumeTime) {
  const fs::path p = dir_ / "series.csv";
  const std::vector<std::string> cols = {"t", "kinetic_energy", "contacts"};
  {
    SeriesWriter w(p, cols, false, 0.0);
    for (int k = 0; k <= 5; ++k) {
      const double row[] = {0.1 * k, 1.0 / (k + 1), static_cast<double>(10 * k)};
      w.row(row);
    }
    // Flushed after every row: the file is complete while the writer is still open.
    EXPECT_EQ(lines_of(slurp(p)).size(), 7u);
  }
  // A torn, incomplete row as a killed run could leave.
  {
    std::ofstream os(p, std::ios::app);
    os << "0.6,0.14";
  }
  {
    // Resume from a checkpoint at t = 0.3: rows 0, 0.1, 0.2, 0.3 survive (0.1*3 is
    // 0.30000000000000004 > 0.3, so use the exact written value as the checkpoint time).
    SeriesWriter w(p, cols, true, 0.1 * 3);
    const auto kept = lines_of(slurp(p));
    ASSERT_EQ(kept.size(), 5u);
    EXPECT_EQ(kept[0], "t,kinetic_energy,contacts");
    EXPECT_EQ(kept[4], "0.30000000000000004,0.25,30");
    const double row[] = {0.35, std::numeric_limits<double>::quiet_NaN(), 31};
    w.row(row);
  }
  const auto lines = lines_of(slurp(p));
  ASSERT_EQ(lines.size(), 6u);
  EXPECT_EQ(lines[5], "0.34999999999999998,,31");  // NaN as an empty field
  EXPECT_EQ(*csv::parse_double(csv::split(lines[5])[0]), 0.35);

  // Resume with other columns is refused; a fresh writer truncates.
  EXPECT_THROW(SeriesWriter(p, {"t", "other"}, true, 1.0), InputError);
  {
    SeriesWriter w(p, cols, false, 0.0);
    const double row[] = {1, 2};
    EXPECT_THROW(w.row(row), std::invalid_argument);
  }
  EXPECT_EQ(lines_of(slurp(p)).size(), 1u);
  // Resume without an existing file starts a fresh one.
  { SeriesWriter w(dir_ / "new.csv", cols, true, 5.0); }
  EXPECT_EQ(slurp(dir_ / "new.csv"), "t,kinetic_energy,contacts\n");
}

// ------------------------------------------------------------------------------ VTU / PVD

namespace {

struct XmlElement {
  std::string name;
  std::map<std::string, std::string> attr;
  std::string text;  ///< character data directly inside (for DataArray)
  std::string parent;
};

// Crude XML check: every tag is balanced and properly nested; returns all elements. Stops at
// <AppendedData> (raw bytes follow) and returns the offset of the first byte after its '_'.
std::vector<XmlElement> parse_xml(const std::string& s, std::size_t* appended = nullptr) {
  std::vector<XmlElement> out;
  std::vector<std::size_t> stack;
  std::size_t pos = s.find("<VTKFile");
  EXPECT_NE(pos, std::string::npos);
  EXPECT_EQ(s.rfind("<?xml version=\"1.0\"?>", 0), 0u);
  while (pos != std::string::npos && pos < s.size()) {
    const std::size_t end = s.find('>', pos);
    EXPECT_NE(end, std::string::npos);
    std::string tag = s.substr(pos + 1, end - pos - 1);
    if (tag[0] == '/') {
      EXPECT_FALSE(stack.empty()) << tag;
      if (stack.empty()) return out;
      EXPECT_EQ(out[stack.back()].name, tag.substr(1));
      stack.pop_back();
    } else {
      const bool self_close = tag.back() == '/';
      if (self_close) tag.pop_back();
      XmlElement e;
      std::istringstream is(tag);
      is >> e.name;
      std::string rest;
      std::getline(is, rest);
      for (std::size_t q = 0; (q = rest.find('=', q)) != std::string::npos;) {
        std::size_t k0 = rest.rfind(' ', q);
        const std::string key = rest.substr(k0 + 1, q - k0 - 1);
        EXPECT_EQ(rest[q + 1], '"') << tag;
        const std::size_t v1 = rest.find('"', q + 2);
        e.attr[key] = rest.substr(q + 2, v1 - q - 2);
        q = v1;
      }
      e.parent = stack.empty() ? "" : out[stack.back()].name;
      out.push_back(e);
      if (e.name == "AppendedData") {
        const std::size_t us = s.find('_', end);
        if (appended) *appended = us + 1;
        return out;
      }
      if (!self_close) stack.push_back(out.size() - 1);
    }
    const std::size_t next = s.find('<', end);
    if (!stack.empty() && next != std::string::npos) {
      out[stack.back()].text += s.substr(end + 1, next - end - 1);
    }
    pos = next;
  }
  EXPECT_TRUE(stack.empty());
  return out;
}

std::vector<double> numbers(const std::string& text) {
  std::vector<double> v;
  std::istringstream is(text);
  std::string tok;
  while (is >> tok) v.push_back(*csv::parse_double(tok));
  return v;
}

// Text of a Float32 array read as floats (the shortest float text is exact only as a float).
std::vector<double> float_numbers(const std::string& text) {
  std::vector<double> v;
  std::istringstream is(text);
  std::string tok;
  while (is >> tok) {
    float x = 0;
    const auto r = std::from_chars(tok.data(), tok.data() + tok.size(), x);
    EXPECT_EQ(r.ptr, tok.data() + tok.size()) << tok;
    v.push_back(x);
  }
  return v;
}

// Values of an appended raw block (UInt64 byte count, then the values) as doubles.
std::vector<double> raw_block(const std::string& s, std::size_t base, const XmlElement& e) {
  const std::size_t off = base + std::stoull(e.attr.at("offset"));
  std::uint64_t nbytes = 0;
  std::memcpy(&nbytes, s.data() + off, 8);
  const char* d = s.data() + off + 8;
  const std::string& type = e.attr.at("type");
  std::vector<double> v;
  const auto take = [&](auto zero) {
    for (std::size_t k = 0; k < nbytes / sizeof(zero); ++k) {
      decltype(zero) x;
      std::memcpy(&x, d + k * sizeof(zero), sizeof(zero));
      v.push_back(static_cast<double>(x));
    }
  };
  if (type == "Float64") take(double{});
  if (type == "Float32") take(float{});
  if (type == "Int64") take(std::int64_t{});
  if (type == "UInt8") take(std::uint8_t{});
  return v;
}

}  // namespace

TEST_F(IoTest, VtuAsciiIsWellFormedWithExpectedArraysAndTrueEllipsoidTensor) {
  const Grains g = random_grains(25, 7);
  const fs::path p = dir_ / "f.vtu";
  write_vtu(g, p, VtuEncoding::Ascii, 0.5);
  const auto els = parse_xml(slurp(p));

  std::map<std::string, const XmlElement*> arrays;  // PointData arrays by name
  const XmlElement* points = nullptr;
  int npieces = 0;
  for (const auto& e : els) {
    if (e.name == "Piece") {
      ++npieces;
      EXPECT_EQ(e.attr.at("NumberOfPoints"), "25");
      EXPECT_EQ(e.attr.at("NumberOfCells"), "25");
    }
    if (e.name == "DataArray" && e.parent == "PointData") arrays[e.attr.at("Name")] = &e;
    if (e.name == "DataArray" && e.parent == "Points") points = &e;
    if (e.name == "PointData") {
      EXPECT_EQ(e.attr.at("Tensors"), "shape_tensor");
    }
    if (e.name == "DataArray" && e.attr.count("Name") && e.attr.at("Name") == "TimeValue") {
      EXPECT_EQ(numbers(e.text), std::vector<double>{0.5});
    }
  }
  EXPECT_EQ(npieces, 1);
  const std::map<std::string, int> expect = {
      {"id", 1},          {"fixed", 1},     {"velocity", 3},  {"angular_velocity", 3},
      {"orientation", 4}, {"semi_axes", 3}, {"long_axis", 3}, {"shape_tensor", 9},
      {"cos_theta", 1}};
  ASSERT_EQ(arrays.size(), expect.size());
  for (const auto& [name, comps] : expect) {
    ASSERT_TRUE(arrays.count(name)) << name;
    EXPECT_EQ(arrays[name]->attr.at("NumberOfComponents"), std::to_string(comps)) << name;
    EXPECT_EQ(numbers(arrays[name]->text).size(), 25u * comps) << name;
  }
  ASSERT_NE(points, nullptr);
  const auto pos = numbers(points->text);
  ASSERT_EQ(pos.size(), 75u);
  for (std::size_t i = 0; i < 25; ++i) {
    for (int k = 0; k < 3; ++k) EXPECT_EQ(bits(pos[3 * i + k]), bits(g.x[i][k]));
  }

  // The tensor maps the unit sphere onto the grain: T u = b u, T e = a e for e perpendicular.
  const auto t = numbers(arrays["shape_tensor"]->text);
  const auto ids = numbers(arrays["id"]->text);
  const auto cos_theta = numbers(arrays["cos_theta"]->text);
  for (std::size_t i = 0; i < 25; ++i) {
    SCOPED_TRACE(i);
    Mat3 T;
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) T(r, c) = t[9 * i + 3 * r + c];
    }
    const Vec3 u = g.q[i].toRotationMatrix().col(2);  // body z axis, independently of long_axis
    const Vec3 e = u.unitOrthogonal();
    const double a = g.shape[i].a, b = g.shape[i].b;
    EXPECT_NEAR((T * u).norm(), b, 1e-6 * b);
    EXPECT_NEAR((T * u - b * u).norm(), 0.0, 1e-6 * b);
    EXPECT_NEAR((T * e).norm(), a, 1e-6 * b);
    EXPECT_NEAR((T - T.transpose()).norm(), 0.0, 1e-9 * b);
    EXPECT_EQ(ids[i], static_cast<double>(g.id[i]));
    EXPECT_NEAR(cos_theta[i], std::abs(u.z()), 1e-6);
  }
}

TEST_F(IoTest, VtuAppendedRawMatchesAscii) {
  const Grains g = random_grains(13, 9);
  write_vtu(g, dir_ / "a.vtu", VtuEncoding::Ascii);
  write_vtu(g, dir_ / "r.vtu", VtuEncoding::AppendedRaw);
  const std::string ascii_text = slurp(dir_ / "a.vtu");
  const std::string raw_text = slurp(dir_ / "r.vtu");
  std::size_t base = 0;
  const auto a_els = parse_xml(ascii_text);
  const auto r_els = parse_xml(raw_text, &base);
  ASSERT_GT(base, 0u);
  std::vector<const XmlElement*> a_arr, r_arr;
  for (const auto& e : a_els)
    if (e.name == "DataArray") a_arr.push_back(&e);
  for (const auto& e : r_els)
    if (e.name == "DataArray") r_arr.push_back(&e);
  ASSERT_EQ(a_arr.size(), r_arr.size());
  ASSERT_EQ(a_arr.size(), 13u);  // 9 point data, points, 3 cell arrays
  for (std::size_t k = 0; k < a_arr.size(); ++k) {
    SCOPED_TRACE(a_arr[k]->attr.at("Name"));
    EXPECT_EQ(r_arr[k]->attr.at("format"), "appended");
    const bool f32 = a_arr[k]->attr.at("type") == "Float32";
    EXPECT_EQ(raw_block(raw_text, base, *r_arr[k]),
              f32 ? float_numbers(a_arr[k]->text) : numbers(a_arr[k]->text));
  }
  EXPECT_NE(raw_text.find("</AppendedData>\n</VTKFile>"), std::string::npos);
}

TEST_F(IoTest, PvdListsFramesInOrderAndResumeDropsLaterFrames) {
  const Grains g = random_grains(5, 3);
  const auto pvd_entries = [&] {
    std::vector<std::pair<double, std::string>> v;
    for (const auto& e : parse_xml(slurp(dir_ / "frames.pvd"))) {
      if (e.name == "DataSet") {
        EXPECT_EQ(e.parent, "Collection");
        v.emplace_back(*csv::parse_double(e.attr.at("timestep")), e.attr.at("file"));
      }
    }
    return v;
  };
  {
    FrameWriter w(dir_, false);
    for (int k = 0; k < 4; ++k) w.write(g, 0.25 * k);
  }
  auto v = pvd_entries();
  ASSERT_EQ(v.size(), 4u);
  for (int k = 0; k < 4; ++k) {
    EXPECT_EQ(v[k].first, 0.25 * k);
    EXPECT_EQ(v[k].second, "frames/frame_00000" + std::to_string(k) + ".vtu");
    EXPECT_TRUE(fs::exists(dir_ / v[k].second));
  }
  {
    // Resume from a checkpoint at t = 0.3: frames at 0.5 and 0.75 are dropped and deleted,
    // numbering continues at 2.
    FrameWriter w(dir_, true, 0.3);
    EXPECT_EQ(w.entries().size(), 2u);
    EXPECT_FALSE(fs::exists(dir_ / "frames/frame_000003.vtu"));
    w.write(g, 0.4);
  }
  v = pvd_entries();
  ASSERT_EQ(v.size(), 3u);
  EXPECT_EQ(v[2].first, 0.4);
  EXPECT_EQ(v[2].second, "frames/frame_000002.vtu");
  EXPECT_TRUE(fs::exists(dir_ / "frames/frame_000002.vtu"));
  EXPECT_FALSE(fs::exists(dir_ / "frames/frame_000003.vtu"));
  // A frame at an earlier time than listed ones replaces them.
  {
    FrameWriter w(dir_, true);
    w.write(g, 0.25);
    EXPECT_EQ(w.entries().size(), 2u);
  }
  v = pvd_entries();
  ASSERT_EQ(v.size(), 2u);
  EXPECT_EQ(v[1].first, 0.25);
  EXPECT_EQ(v[1].second, "frames/frame_000003.vtu");
}

// --------------------------------------------------------------------------------------- XYZ

// A triaxial grain is drawn with its own semi-axes: XYZ's aspherical_shape is (a, c, b), the VTU's
// semi_axes are named a, c, b and its shape tensor R diag(a, c, b) R^T maps the unit sphere onto
// the grain (its eigenvalues are the semi-axes).
TEST_F(IoTest, XyzAndVtuDrawTriaxialGrainsWithTheirThreeSemiAxes) {
  Grains g;
  const Ellipsoid e = Ellipsoid::from_equivalent_radius(2e-3, {1.0, 0.7, 0.5});
  const Quat q(Eigen::AngleAxisd(0.9, Vec3(1.0, -2.0, 0.5).normalized()));
  g.add(0, e, 2700.0, Vec3(0.01, 0.02, 0.03), q, false);
  const fs::path xyz = dir_ / "t.xyz";
  write_extended_xyz(g, PeriodicXY{0.05, 0.05}, xyz);
  std::istringstream is(lines_of(slurp(xyz)).at(2));
  std::string species;
  double id = 0, v[3 + 3 + 3];
  is >> species >> id;
  for (double& x : v) is >> x;
  EXPECT_EQ(v[6], e.ax);
  EXPECT_EQ(v[7], e.ay);
  EXPECT_EQ(v[8], e.az);
  const fs::path vtu = dir_ / "t.vtu";
  write_vtu(g, vtu, VtuEncoding::Ascii, 0.0);
  const std::string text = slurp(vtu);
  EXPECT_NE(text.find("Name=\"semi_axes\" NumberOfComponents=\"3\" ComponentName0=\"a\" "
                      "ComponentName1=\"c\" ComponentName2=\"b\""),
            std::string::npos);
  const auto els = parse_xml(text);
  for (const auto& el : els) {
    if (el.name != "DataArray" || el.attr.count("Name") == 0 ||
        el.attr.at("Name") != "shape_tensor") {
      continue;
    }
    const auto t = numbers(el.text);
    ASSERT_EQ(t.size(), 9U);
    Mat3 S;
    for (int k = 0; k < 9; ++k) S(k / 3, k % 3) = t[static_cast<std::size_t>(k)];
    const Eigen::SelfAdjointEigenSolver<Mat3> es(0.5 * (S + S.transpose()));
    EXPECT_NEAR(es.eigenvalues()(0), e.az, 1e-6 * e.ax);  // Float32
    EXPECT_NEAR(es.eigenvalues()(1), e.ay, 1e-6 * e.ax);
    EXPECT_NEAR(es.eigenvalues()(2), e.ax, 1e-6 * e.ax);
    // The body x axis (the longest) is the eigenvector of the largest eigenvalue.
    EXPECT_NEAR(std::fabs(es.eigenvectors().col(2).dot(q * Vec3::UnitX())), 1.0, 1e-5);
    return;
  }
  FAIL() << "no shape_tensor array";
}

TEST_F(IoTest, ExtendedXyzHeaderAndColumns) {
  const Grains g = random_grains(12, 5);
  const PeriodicXY box{0.1, 0.08};
  const fs::path p = dir_ / "state.xyz";
  write_extended_xyz(g, box, p, 2.5);
  const auto lines = lines_of(slurp(p));
  ASSERT_EQ(lines.size(), 14u);
  EXPECT_EQ(lines[0], "12");
  const std::string& h = lines[1];
  EXPECT_NE(h.find(std::string("Properties=") + kXyzProperties), std::string::npos);
  EXPECT_NE(h.find("aspherical_shape:R:3"), std::string::npos);
  EXPECT_NE(h.find("orientation:R:4"), std::string::npos);
  EXPECT_NE(h.find("pbc=\"T T F\""), std::string::npos);
  EXPECT_NE(h.find("Time=2.5"), std::string::npos);
  // Lattice="lx 0 0 0 ly 0 0 0 lz" with lz above the highest grain top.
  const std::size_t l0 = h.find("Lattice=\"") + 9;
  const auto lat = numbers(h.substr(l0, h.find('"', l0) - l0));
  ASSERT_EQ(lat.size(), 9u);
  EXPECT_EQ(lat[0], 0.1);
  EXPECT_EQ(lat[4], 0.08);
  double top = 0;
  for (std::size_t i = 0; i < g.size(); ++i) {
    top = std::max(top, g.x[i].z() + g.shape[i].half_height(long_axis(g.q[i])));
  }
  EXPECT_GT(lat[8], top);
  EXPECT_LT(lat[8], top + 0.05);
  for (std::size_t i = 0; i < g.size(); ++i) {
    std::istringstream is(lines[2 + i]);
    std::string species;
    is >> species;
    EXPECT_EQ(species, "G");
    std::vector<double> v;
    std::string tok;
    while (is >> tok) v.push_back(*csv::parse_double(tok));
    ASSERT_EQ(v.size(), 16u);  // id, pos 3, velo 3, shape 3, orientation 4, fixed, cos_theta
    EXPECT_EQ(v[0], static_cast<double>(g.id[i]));
    EXPECT_EQ(v[3], g.x[i].z());
    EXPECT_EQ(v[7], g.shape[i].a);
    EXPECT_EQ(v[8], g.shape[i].a);
    EXPECT_EQ(v[9], g.shape[i].b);
    // OVITO's quaternion order: x, y, z, w.
    EXPECT_EQ(v[10], g.q[i].x());
    EXPECT_EQ(v[11], g.q[i].y());
    EXPECT_EQ(v[12], g.q[i].z());
    EXPECT_EQ(v[13], g.q[i].w());
    EXPECT_EQ(v[14], g.fixed[i]);
  }
}

// ----------------------------------------------------------------------------- find_script

// The plot scripts are found beside a build in the source tree, beside an installed binary
// (PREFIX/share/sedpack) and, for any other binary, in the source tree the library was built from.
TEST_F(IoTest, FindScriptLooksBesideTheBinaryThenInShareThenInTheSourceTree) {
  const auto touch = [](const fs::path& p) {
    fs::create_directories(p.parent_path());
    std::ofstream(p) << "#\n";
  };
  // An installed layout: PREFIX/bin/sedpack, PREFIX/share/sedpack/plot_run.py.
  touch(dir_ / "prefix" / "bin" / "sedpack");
  touch(dir_ / "prefix" / "share" / "sedpack" / "plot_run.py");
  EXPECT_EQ(find_script(dir_ / "prefix" / "bin" / "sedpack", "plot_run.py"),
            fs::canonical(dir_ / "prefix" / "share" / "sedpack" / "plot_run.py"));
  // A build inside a source tree: SRC/build/bin/sedpack, SRC/scripts/plot_run.py wins.
  touch(dir_ / "src" / "build" / "bin" / "sedpack");
  touch(dir_ / "src" / "scripts" / "plot_run.py");
  EXPECT_EQ(find_script(dir_ / "src" / "build" / "bin" / "sedpack", "plot_run.py"),
            fs::canonical(dir_ / "src" / "scripts" / "plot_run.py"));
  // Anywhere else: the scripts of the source tree this library was built from.
  touch(dir_ / "elsewhere" / "bin" / "sedpack");
  EXPECT_EQ(find_script(dir_ / "elsewhere" / "bin" / "sedpack", "plot_sweep.py"),
            fs::canonical(fs::path(SEDPACK_SOURCE_DIR) / "scripts" / "plot_sweep.py"));
  EXPECT_EQ(find_script(dir_ / "elsewhere" / "bin" / "sedpack", "no_such_script.py"), std::nullopt);
}

// ----------------------------------------------------------------------------- LAMMPS data

// particles state -> LAMMPS data file -> state: ids, positions, orientations, shapes (spheroids
// and triaxial grains, whose shapey is 2c), fixed flags and velocities bit for bit; the angular
// velocity travels as the angular momentum L = R I R^T w (LAMMPS's Velocities of an ellipsoid),
// so it comes back to rounding.
TEST_F(IoTest, LammpsDataRoundTripIsExactButForTheAngularVelocitysRounding) {
  Grains g;
  std::mt19937_64 rng(7);
  std::normal_distribution<double> gauss;
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  for (int k = 0; k < 40; ++k) {
    const Vec3 x(0.03 * uni(rng), 0.03 * uni(rng), 0.05 * uni(rng));
    const Quat q = quaternion_from_gaussians(gauss(rng), gauss(rng), gauss(rng), gauss(rng));
    if (k % 4 == 3) {
      g.add(k, Ellipsoid::from_equivalent_radius(2e-3, {0.5 + uni(rng), 1.0, 0.5 + uni(rng)}),
            2700.0, x, q, k < 5);
    } else {
      g.add(k, Spheroid::from_equivalent_radius(2e-3, 0.3 + 0.7 * uni(rng)), 2700.0, x, q, k < 5);
    }
    g.v.back() = Vec3(gauss(rng), gauss(rng), gauss(rng)) * 0.1;
    g.w.back() = Vec3(gauss(rng), gauss(rng), gauss(rng)) * 10.0;
  }
  const PeriodicXY box{0.03, 0.03};
  write_lammps_data(g, box, dir_ / "s.data");
  LammpsBox lb;
  const Grains r = read_lammps_data(dir_ / "s.data", 2700.0, &lb);
  EXPECT_EQ(lb.xhi - lb.xlo, 0.03);
  EXPECT_EQ(lb.yhi - lb.ylo, 0.03);
  ASSERT_EQ(r.size(), g.size());
  for (std::size_t k = 0; k < g.size(); ++k) {
    EXPECT_EQ(r.id[k], g.id[k]);
    EXPECT_EQ(r.fixed[k], g.fixed[k]);
    EXPECT_EQ(bits(r.shape[k].a), bits(g.shape[k].a));
    EXPECT_EQ(bits(r.shape[k].b), bits(g.shape[k].b));
    EXPECT_EQ(bits(r.semi_axis_y(k)), bits(g.semi_axis_y(k)));
    EXPECT_EQ(r.is_triaxial(k), k % 4 == 3);
    EXPECT_EQ(bits(r.mass[k]), bits(g.mass[k]));
    for (int c = 0; c < 3; ++c) {
      EXPECT_EQ(bits(r.x[k][c]), bits(g.x[k][c]));
      EXPECT_EQ(bits(r.v[k][c]), bits(g.v[k][c]));
      EXPECT_NEAR(r.w[k][c], g.w[k][c], 1e-13 * g.w[k].norm());
    }
    EXPECT_EQ(r.q[k].coeffs(), g.q[k].coeffs());
  }
}

// A file as LAMMPS's write_data lays it out (title, comments, a Masses section, image flags, a
// box that does not start at 0): read with the shift to the origin; the angular momentum of a
// grain turning about its symmetry axis is I_par w.
TEST_F(IoTest, LammpsDataInLammpsOwnLayoutIsReadWithTheBoxShifted) {
  const Spheroid s{1e-3, 2e-3};
  const double i_par = s.body_inertia(2000.0 * s.volume()).z();
  spit(dir_ / "l.data",
       "LAMMPS data file via write_data, version 2Aug2023, timestep = 100, units = si\n\n"
       "2 atoms\n2 atom types\n2 ellipsoids\n0 bonds\n\n"
       "-0.01 0.01 xlo xhi\n-0.01 0.01 ylo yhi\n0 0.05 zlo zhi\n\n"
       "Masses\n\n1 1\n2 1\n\n"
       "Atoms # ellipsoid\n\n"
       "1 1 1 2000 0.005 -0.005 0.01 0 0 0\n"
       "2 2 1 2000 -0.002 0.003 0.002 1 0 0\n\n"
       "Velocities\n\n1 0 0 -0.5 0 0 " +
           fmt::format("{:.17g}", 3.0 * i_par) +
           "\n2 0 0 0 0 0 0\n\n"
           "Ellipsoids\n\n1 0.002 0.002 0.004 1 0 0 0\n"
           "2 0.002 0.002 0.004 0.70710678118654757 0.70710678118654757 0 0\n");
  const Grains g = read_lammps_data(dir_ / "l.data", 2000.0);
  ASSERT_EQ(g.size(), 2u);
  EXPECT_EQ(g.id[0], 0);
  EXPECT_EQ(g.id[1], 1);
  EXPECT_EQ(g.fixed[0], 0);
  EXPECT_EQ(g.fixed[1], 1);
  EXPECT_DOUBLE_EQ(g.x[0].x(), 0.015);
  EXPECT_DOUBLE_EQ(g.x[0].y(), 0.005);
  EXPECT_DOUBLE_EQ(g.x[1].x(), 0.008);
  EXPECT_EQ(g.shape[0].a, 1e-3);
  EXPECT_EQ(g.shape[0].b, 2e-3);
  EXPECT_EQ(g.v[0].z(), -0.5);
  EXPECT_NEAR(g.w[0].z(), 3.0, 1e-12);
  EXPECT_NEAR(g.w[0].head<2>().norm(), 0.0, 1e-12);
}

TEST_F(IoTest, LammpsDataProblemsAreNamedWithFileAndLine) {
  const std::string head =
      "title\n\n1 atoms\n1 ellipsoids\n1 atom types\n0 1 xlo xhi\n0 1 ylo yhi\n0 1 zlo "
      "zhi\n\nAtoms # ellipsoid\n\n";
  const std::string atom = "1 1 1 2700 0.5 0.5 0.5\n";
  const std::string ell = "\nEllipsoids\n\n1 0.002 0.002 0.004 1 0 0 0\n";
  const struct {
    const char* what;
    std::string text;
    std::string expect;
  } cases[] = {
      {"density", head + "1 1 1 1000 0.5 0.5 0.5\n" + ell, ":12: density 1000 differs"},
      {"flat", head + atom + "\nEllipsoids\n\n1 0.004 0.004 0 1 0 0 0\n",
       ":16: shape (0.004, 0.004, 0)"},
      {"negative", head + atom + "\nEllipsoids\n\n1 0.002 -0.003 0.004 1 0 0 0\n",
       ":16: shape (0.002, -0.003, 0.004): the three diameters along body x, y and z must be > 0"},
      {"no shape", head + atom, ":12: atom-ID 1 has no Ellipsoids line"},
      {"quaternion", head + atom + "\nEllipsoids\n\n1 0.002 0.002 0.004 2 0 0 0\n",
       ":16: quaternion norm 2"},
      {"type", head + "1 3 1 2700 0.5 0.5 0.5\n" + ell, ":12: atom-type 3"},
      {"sphere style", head + "1 1 0 2700 0.5 0.5 0.5\n" + ell, "ellipsoidflag must be 1"},
      {"style hint",
       "t\n\n1 atoms\n1 ellipsoids\n1 atom types\n0 1 xlo xhi\n0 1 ylo yhi\n0 "
       "1 zlo zhi\n\nAtoms # sphere\n\n" +
           atom + ell,
       ":10: Atoms section of style 'sphere'"},
      {"short section", head, ":10: section Atoms ends after 0 of 1 lines"},
      {"no ellipsoids", "t\n\n1 atoms\n1 atom types\n0 1 xlo xhi\n0 1 ylo yhi\n0 1 zlo zhi\n",
       "0 ellipsoids for 1 atoms"},
      {"triclinic",
       "t\n\n1 atoms\n1 ellipsoids\n0 1 xlo xhi\n0 1 ylo yhi\n0 1 zlo zhi\n0 0 0 "
       "xy xz yz\n",
       ":8: a triclinic box"},
  };
  for (const auto& c : cases) {
    spit(dir_ / "bad.data", c.text);
    try {
      (void)read_lammps_data(dir_ / "bad.data", 2700.0);
      ADD_FAILURE() << c.what << ": accepted";
    } catch (const InputError& e) {
      const std::string msg = e.what();
      EXPECT_EQ(msg.rfind((dir_ / "bad.data").string() + ":", 0), 0u) << c.what << ": " << msg;
      EXPECT_NE(msg.find(c.expect), std::string::npos) << c.what << ": " << msg;
    }
  }
}
