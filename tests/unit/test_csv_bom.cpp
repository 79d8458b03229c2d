// particles.csv with a UTF-8 byte order mark (as some editors and spreadsheet programs save it):
// the mark is skipped, the file reads as without it; a mark anywhere else is not skipped.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "sedpack/io/csv_text.hpp"
#include "sedpack/io/particles_csv.hpp"

using namespace sedpack;
namespace fs = std::filesystem;

namespace {

constexpr const char* kBom = "\xEF\xBB\xBF";
constexpr const char* kCsv =
    "id,x,y,z,qw,qx,qy,qz,vx,vy,vz,wx,wy,wz,a,b,fixed\n"
    "1,0.1,0.2,0.3,1,0,0,0,0,0,-0.5,0,0,0,0.001,0.002,0\n"
    "2,0.4,0.5,0.6,0,1,0,0,0,0,0,0,0.25,0,0.001,0.001,1\n";

void expect_same(const Grains& a, const Grains& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a.id[i], b.id[i]);
    EXPECT_EQ(a.x[i], b.x[i]);
    EXPECT_EQ(a.q[i].coeffs(), b.q[i].coeffs());
    EXPECT_EQ(a.v[i], b.v[i]);
    EXPECT_EQ(a.w[i], b.w[i]);
    EXPECT_EQ(a.shape[i].a, b.shape[i].a);
    EXPECT_EQ(a.shape[i].b, b.shape[i].b);
    EXPECT_EQ(a.fixed[i], b.fixed[i]);
  }
}

}  // namespace

TEST(CsvBom, StripBomRemovesOnlyALeadingMark) {
  EXPECT_EQ(csv::strip_bom(std::string(kBom) + "id,x"), "id,x");
  EXPECT_EQ(csv::strip_bom("id,x"), "id,x");
  EXPECT_EQ(csv::strip_bom(""), "");
  EXPECT_EQ(csv::strip_bom(kBom), "");
  // An incomplete mark is not a mark.
  EXPECT_EQ(csv::strip_bom("\xEF\xBB"), "\xEF\xBB");
  // Only one mark is removed.
  const std::string twice = std::string(kBom) + kBom + "id";
  EXPECT_EQ(csv::strip_bom(twice), std::string(kBom) + "id");
}

TEST(CsvBom, ParticlesTextWithBomReadsAsWithout) {
  const Grains plain = parse_particles_csv(kCsv, "plain.csv", 2500.0);
  const Grains marked = parse_particles_csv(std::string(kBom) + kCsv, "bom.csv", 2500.0);
  ASSERT_EQ(plain.size(), 2u);
  expect_same(plain, marked);
}

TEST(CsvBom, ParticlesFileWithBomAndCrlfReads) {
  const fs::path path =
      fs::temp_directory_path() / ("sedpack_csv_bom_" + std::to_string(::getpid()) + ".csv");
  std::string text = std::string(kBom) + "# hand-written\r\n";
  for (const char c : std::string(kCsv)) {
    if (c == '\n') text += '\r';
    text += c;
  }
  {
    std::ofstream os(path, std::ios::binary);
    os << text;
  }
  const Grains g = read_particles_csv(path, 2500.0);
  fs::remove(path);
  expect_same(parse_particles_csv(kCsv, "plain.csv", 2500.0), g);
}

TEST(CsvBom, MarkAfterTheStartIsNotSkipped) {
  // A mark in front of the header of a file that starts with a comment is part of the line.
  const std::string text = std::string("# comment\n") + kBom + kCsv;
  try {
    (void)parse_particles_csv(text, "late.csv", 2500.0);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("late.csv:2: column 'id': missing"), std::string::npos)
        << e.what();
  }
}

TEST(CsvBom, BomOnlyIsAnEmptyFile) {
  try {
    (void)parse_particles_csv(kBom, "bom_only.csv", 2500.0);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bom_only.csv:1: empty file"), std::string::npos)
        << e.what();
  }
}
