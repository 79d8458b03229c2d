// Renderer checks: the PNG is valid and of the requested size, and the ray-cast silhouettes have
// the exact analytic areas and shapes (projected area of a spheroid pi a^2 b sqrt(n^T M n),
// disc pi r^2, side view of a lying spheroid 2b x 2a), periodic images appear on both sides.
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <png.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <string>

#include "sedpack/render/raster.hpp"
#include "sedpack/render/render.hpp"

using namespace sedpack;
namespace fs = std::filesystem;

namespace {

Grains one_grain(const Spheroid& s, const Vec3& x, const Quat& q, bool fixed = false) {
  Grains g;
  g.add(0, s, 2500.0, x, q, fixed);
  return g;
}

// Settings for measuring silhouettes: one ray per pixel centre, no legend.
RenderSettings measuring(RenderSettings::View view, int w = 400, int h = 400) {
  RenderSettings s;
  s.width = w;
  s.height = h;
  s.view = view;
  s.legend = false;
  s.samples_per_axis = 1;
  return s;
}

bool is_background(const RgbImage& img, int i, int j, const RenderSettings& s) {
  const auto c = img.at(i, j);
  return c[0] == s.background[0] && c[1] == s.background[1] && c[2] == s.background[2];
}

struct Coverage {
  long count = 0;
  int i_min = 1 << 30, i_max = -1, j_min = 1 << 30, j_max = -1;
  double ci = 0.0, cj = 0.0;  // centroid of the covered pixel centres
};

Coverage coverage(const RgbImage& img, const RenderSettings& s) {
  Coverage c;
  for (int j = 0; j < img.height; ++j) {
    for (int i = 0; i < img.width; ++i) {
      if (is_background(img, i, j, s)) continue;
      ++c.count;
      c.i_min = std::min(c.i_min, i);
      c.i_max = std::max(c.i_max, i);
      c.j_min = std::min(c.j_min, j);
      c.j_max = std::max(c.j_max, j);
      c.ci += i + 0.5;
      c.cj += j + 0.5;
    }
  }
  if (c.count > 0) {
    c.ci /= static_cast<double>(c.count);
    c.cj /= static_cast<double>(c.count);
  }
  return c;
}

std::uint32_t be32(const std::vector<std::uint8_t>& b, std::size_t at) {
  return (std::uint32_t{b[at]} << 24) | (std::uint32_t{b[at + 1]} << 16) |
         (std::uint32_t{b[at + 2]} << 8) | std::uint32_t{b[at + 3]};
}

// A loose simple-cubic stack of randomly oriented spheroids (no overlaps: spacing > 2b) on a
// fixed base layer.
Grains lattice_bed(int nx, int nz, double spacing, const Spheroid& s, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> gauss;
  Grains g;
  std::int64_t id = 0;
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < nx; ++j)
      g.add(id++, Spheroid{0.5 * spacing, 0.5 * spacing}, 2500.0,
            Vec3((i + 0.5) * spacing, (j + 0.5) * spacing, 0.5 * spacing), Quat::Identity(), true);
  for (int k = 0; k < nz; ++k)
    for (int i = 0; i < nx; ++i)
      for (int j = 0; j < nx; ++j) {
        const Quat q = quaternion_from_gaussians(gauss(rng), gauss(rng), gauss(rng), gauss(rng));
        g.add(id++, s, 2500.0, Vec3((i + 0.5) * spacing, (j + 0.5) * spacing, (k + 1.5) * spacing),
              q, false);
      }
  return g;
}

}  // namespace

TEST(Render, WritesValidPngOfRequestedSizeThatIsNotAllBackground) {
  const Spheroid s = Spheroid::from_equivalent_radius(1e-3, 0.5);
  const Grains g = lattice_bed(4, 4, 2.2 * s.b, s, 11);
  const PeriodicXY box{4 * 2.2 * s.b, 4 * 2.2 * s.b};
  RenderSettings set;
  set.width = 320;
  set.height = 200;
  set.slab = std::array<double, 2>{3e-3, 6e-3};
  const fs::path dir = fs::temp_directory_path() / fmt::format("sedpack_render_{}", ::getpid());
  fs::create_directories(dir);
  const fs::path png = dir / "bed.png";
  for (const auto view :
       {RenderSettings::View::Side, RenderSettings::View::Oblique, RenderSettings::View::Top}) {
    set.view = view;
    render_packing(g, box, set, png);
    std::ifstream in(png, std::ios::binary);
    const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                                          std::istreambuf_iterator<char>());
    ASSERT_GT(bytes.size(), 33u);
    const std::uint8_t sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    EXPECT_EQ(std::memcmp(bytes.data(), sig, 8), 0) << "PNG signature";
    EXPECT_EQ(std::memcmp(bytes.data() + 12, "IHDR", 4), 0) << "first chunk must be IHDR";
    EXPECT_EQ(be32(bytes, 16), 320u) << "IHDR width";
    EXPECT_EQ(be32(bytes, 20), 200u) << "IHDR height";
    EXPECT_EQ(bytes[24], 8) << "bit depth";
    EXPECT_EQ(bytes[25], 2) << "colour type RGB";

    // Decode it back with libpng: it must be exactly the rendered image.
    png_image im;
    std::memset(&im, 0, sizeof im);
    im.version = PNG_IMAGE_VERSION;
    ASSERT_NE(png_image_begin_read_from_memory(&im, bytes.data(), bytes.size()), 0) << im.message;
    im.format = PNG_FORMAT_RGB;
    std::vector<std::uint8_t> pix(PNG_IMAGE_SIZE(im));
    ASSERT_NE(png_image_finish_read(&im, nullptr, pix.data(), 0, nullptr), 0) << im.message;
    EXPECT_EQ(im.width, 320u);
    EXPECT_EQ(im.height, 200u);
    const RgbImage mem = render_image(g, box, set);
    EXPECT_EQ(pix, mem.rgb) << "decoded PNG differs from the rendered image";
    long non_bg = 0;
    for (std::size_t k = 0; k + 2 < pix.size(); k += 3) {
      non_bg += (pix[k] != 255 || pix[k + 1] != 255 || pix[k + 2] != 255) ? 1 : 0;
    }
    // 80 grains fill a visible part of the picture.
    EXPECT_GT(non_bg, 320 * 200 / 20);
  }
  // Atomic write: only the image itself is left in the folder, no temporary.
  long files = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    ++files;
    EXPECT_EQ(e.path().filename(), "bed.png");
  }
  EXPECT_EQ(files, 1);
  fs::remove_all(dir);
}

// A sphere of radius r at the image centre covers pi (r ppm)^2 pixel centres (each view).
TEST(Render, SphereAtCentreIsDiscOfAreaPiRSquared) {
  const double r = 1e-3;
  const PeriodicXY box{4 * r, 4 * r};
  const Grains g = one_grain(Spheroid{r, r}, Vec3(2 * r, 2 * r, 5 * r), Quat::Identity());
  for (const auto view :
       {RenderSettings::View::Side, RenderSettings::View::Oblique, RenderSettings::View::Top}) {
    const RenderSettings s = measuring(view);
    const RenderCamera cam = frame_camera(g, box, s);
    const RgbImage img = render_image(g, box, s);
    const Coverage c = coverage(img, s);
    const double rp = r * cam.pixels_per_metre;
    ASSERT_GT(rp, 40.0);
    EXPECT_NEAR(static_cast<double>(c.count), kPi * rp * rp, 0.02 * kPi * rp * rp);
    const auto centre = cam.to_pixel(g.x[0]);
    EXPECT_NEAR(c.ci, centre[0], 0.5);
    EXPECT_NEAR(c.cj, centre[1], 0.5);
    if (view == RenderSettings::View::Side) {
      // Side view frames the grain's own height: the disc sits at the image centre.
      EXPECT_NEAR(c.ci, 200.0, 0.5);
      EXPECT_NEAR(c.cj, 200.0, 0.5);
    }
  }
}

// A spheroid lying along x, seen from the side, is an ellipse 2b wide and 2a high.
TEST(Render, LyingSpheroidInSideViewHasWidthOverHeightBOverA) {
  const Spheroid sp{0.4e-3, 1e-3};
  const PeriodicXY box{3e-3, 3e-3};
  const Grains g = one_grain(sp, Vec3(1.5e-3, 1.5e-3, 2e-3), quaternion_with_axis(Vec3::UnitX()));
  const RenderSettings s = measuring(RenderSettings::View::Side, 500, 400);
  const RenderCamera cam = frame_camera(g, box, s);
  const Coverage c = coverage(render_image(g, box, s), s);
  const double w = c.i_max - c.i_min + 1, h = c.j_max - c.j_min + 1;
  EXPECT_NEAR(w / h, sp.b / sp.a, 0.03 * sp.b / sp.a);
  EXPECT_NEAR(w, 2 * sp.b * cam.pixels_per_metre, 2.0);
  EXPECT_NEAR(h, 2 * sp.a * cam.pixels_per_metre, 2.0);
  EXPECT_NEAR(static_cast<double>(c.count), kPi * sp.a * sp.b * std::pow(cam.pixels_per_metre, 2),
              0.02 * kPi * sp.a * sp.b * std::pow(cam.pixels_per_metre, 2));
}

// Exact silhouette of a tilted spheroid: its shadow along the view direction n has area
// pi a^2 b sqrt(n^T M n) (Spheroid::projected_area), checked for random orientations.
TEST(Render, ObliqueSilhouetteAreaMatchesAnalyticProjectedArea) {
  const Spheroid sp = Spheroid::from_equivalent_radius(1e-3, 0.35);
  const PeriodicXY box{6e-3, 6e-3};
  std::mt19937_64 rng(3);
  std::normal_distribution<double> gauss;
  for (int trial = 0; trial < 6; ++trial) {
    const Quat q = quaternion_from_gaussians(gauss(rng), gauss(rng), gauss(rng), gauss(rng));
    const Grains g = one_grain(sp, Vec3(3e-3, 3e-3, 4e-3), q);
    const RenderSettings s = measuring(RenderSettings::View::Oblique, 500, 500);
    const RenderCamera cam = frame_camera(g, box, s);
    const Coverage c = coverage(render_image(g, box, s), s);
    const double expect =
        sp.projected_area(long_axis(q), cam.view) * cam.pixels_per_metre * cam.pixels_per_metre;
    ASSERT_GT(expect, 2000.0);
    EXPECT_NEAR(static_cast<double>(c.count), expect, 0.03 * expect) << "trial " << trial;
  }
}

// A triaxial grain's silhouette is its exact shadow, area pi ax ay az sqrt(n^T M n)
// (Ellipsoid::projected_area), from the side, the top and obliquely for random orientations; the
// same numbers for a spheroid would be wrong by its third semi-axis (ay = 2 ax here).
TEST(Render, TriaxialSilhouetteAreaMatchesItsProjectedArea) {
  const Ellipsoid e = Ellipsoid::from_equivalent_radius(1e-3, {0.5, 1.0, 1.6});
  const PeriodicXY box{8e-3, 8e-3};
  std::mt19937_64 rng(5);
  std::normal_distribution<double> gauss;
  for (const auto view :
       {RenderSettings::View::Side, RenderSettings::View::Top, RenderSettings::View::Oblique}) {
    for (int trial = 0; trial < 3; ++trial) {
      const Quat q = quaternion_from_gaussians(gauss(rng), gauss(rng), gauss(rng), gauss(rng));
      Grains g;
      g.add(0, e, 2500.0, Vec3(4e-3, 4e-3, 4e-3), q, false);
      ASSERT_TRUE(g.is_triaxial(0));
      const RenderSettings s = measuring(view, 500, 500);
      const RenderCamera cam = frame_camera(g, box, s);
      const Coverage c = coverage(render_image(g, box, s), s);
      const double expect = e.projected_area(q.toRotationMatrix(), cam.view) *
                            cam.pixels_per_metre * cam.pixels_per_metre;
      ASSERT_GT(expect, 2000.0);
      EXPECT_NEAR(static_cast<double>(c.count), expect, 0.03 * expect) << "trial " << trial;
    }
  }
}

// Many grains binned into screen tiles: from the top, grains side by side on a grid whose
// shadows do not overlap cover exactly the sum of their projected areas (nothing is lost at
// tile borders).
TEST(Render, TopViewOfGrainGridCoversSumOfProjectedAreas) {
  const Spheroid sp = Spheroid::from_equivalent_radius(0.5e-3, 0.5);
  const int n = 7;
  const double spacing = 2.05 * sp.b;
  const PeriodicXY box{n * spacing, n * spacing};
  std::mt19937_64 rng(5);
  std::normal_distribution<double> gauss;
  Grains g;
  double sum_area = 0.0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const Quat q = quaternion_from_gaussians(gauss(rng), gauss(rng), gauss(rng), gauss(rng));
      g.add(i * n + j, sp, 2500.0, Vec3((i + 0.5) * spacing, (j + 0.5) * spacing, 2e-3), q, false);
      sum_area += sp.projected_area(long_axis(q), Vec3::UnitZ());
    }
  const RenderSettings s = measuring(RenderSettings::View::Top, 600, 600);
  const RenderCamera cam = frame_camera(g, box, s);
  const Coverage c = coverage(render_image(g, box, s), s);
  const double expect = sum_area * cam.pixels_per_metre * cam.pixels_per_metre;
  EXPECT_NEAR(static_cast<double>(c.count), expect, 0.02 * expect);
}

// A grain crossing the periodic side x = 0 shows on both sides of the cell, clipped to it: the
// two pieces together have the area of the whole disc, and nothing is drawn outside the cell.
TEST(Render, GrainCrossingPeriodicSideShowsOnBothSides) {
  const double r = 0.15e-2, L = 1e-2;
  const PeriodicXY box{L, L};
  for (int axis = 0; axis < 2; ++axis) {
    Vec3 x(0.5 * L, 0.5 * L, 1e-3);
    x[axis] = 0.05 * L;  // crosses the wall at 0 on this axis
    const Grains g = one_grain(Spheroid{r, r}, x, Quat::Identity());
    const RenderSettings s = measuring(RenderSettings::View::Top, 400, 400);
    const RenderCamera cam = frame_camera(g, box, s);
    const RgbImage img = render_image(g, box, s);
    const auto covered = [&](double along) {
      Vec3 p(0.5 * L, 0.5 * L, 0.0);
      p[axis] = along;
      const auto px = cam.to_pixel(p);
      return !is_background(img, static_cast<int>(px[0]), static_cast<int>(px[1]), s);
    };
    EXPECT_TRUE(covered(0.02 * L)) << "the grain itself, axis " << axis;
    EXPECT_TRUE(covered(0.95 * L)) << "its periodic image on the far side, axis " << axis;
    EXPECT_FALSE(covered(0.5 * L)) << "middle of the cell is empty, axis " << axis;
    EXPECT_FALSE(covered(0.85 * L)) << "beyond the image, axis " << axis;
    EXPECT_FALSE(covered(-0.03 * L)) << "outside the cell (clipped), axis " << axis;
    const double rp = r * cam.pixels_per_metre;
    EXPECT_NEAR(static_cast<double>(coverage(img, s).count), kPi * rp * rp, 0.02 * kPi * rp * rp);
  }
}

TEST(Render, MissingOutputFolderIsAnErrorNamingThePath) {
  const Grains g = one_grain(Spheroid{1e-3, 1e-3}, Vec3(1e-3, 1e-3, 1e-3), Quat::Identity());
  const fs::path bad = fs::temp_directory_path() / "sedpack_no_such_dir_render" / "x" / "a.png";
  RenderSettings s;
  s.width = 64;
  s.height = 64;
  try {
    render_packing(g, PeriodicXY{2e-3, 2e-3}, s, bad);
    FAIL() << "expected an exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(bad.string()), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(bad.parent_path()));
}

TEST(Render, InvalidSettingsAreRejected) {
  const Grains g = one_grain(Spheroid{1e-3, 1e-3}, Vec3(1e-3, 1e-3, 1e-3), Quat::Identity());
  RenderSettings s;
  s.width = 0;
  EXPECT_THROW((void)render_image(g, PeriodicXY{2e-3, 2e-3}, s), std::invalid_argument);
  s = RenderSettings{};
  s.slab = std::array<double, 2>{2e-3, 1e-3};
  EXPECT_THROW((void)render_image(g, PeriodicXY{2e-3, 2e-3}, s), std::invalid_argument);
  s = RenderSettings{};
  EXPECT_THROW((void)render_image(g, PeriodicXY{0.0, 2e-3}, s), std::invalid_argument);
}

// Colours: flat grains at the violet end, upright at the yellow end, fixed grains grey; the map
// is monotone in luminance (readable in greyscale).
TEST(Render, ColoursFollowOrientationAndFixedGrainsAreGrey) {
  const Spheroid sp{0.5e-3, 1e-3};
  const PeriodicXY box{3e-3, 3e-3};
  const Vec3 c(1.5e-3, 1.5e-3, 1e-3);
  const auto centre_colour = [&](const Quat& q, bool fixed) {
    const Grains g = one_grain(sp, c, q, fixed);
    const RenderSettings s = measuring(RenderSettings::View::Top, 200, 200);
    const auto px = frame_camera(g, box, s).to_pixel(c);
    return render_image(g, box, s).at(static_cast<int>(px[0]), static_cast<int>(px[1]));
  };
  const auto flat = centre_colour(quaternion_with_axis(Vec3::UnitX()), false);
  const auto up = centre_colour(Quat::Identity(), false);
  const auto grey = centre_colour(Quat::Identity(), true);
  EXPECT_GT(flat[2], flat[1]) << "flat grain: violet, blue above green";
  EXPECT_GT(up[0], up[2]) << "upright grain: yellow, red above blue";
  EXPECT_GT(up[1], up[2]) << "upright grain: yellow, green above blue";
  EXPECT_LE(std::abs(grey[0] - grey[1]) + std::abs(grey[1] - grey[2]), 2) << "fixed: grey";
  double prev = -1.0;
  for (int k = 0; k <= 100; ++k) {
    const auto rgb = render_detail::colour_map(k / 100.0);
    const double lum = 0.2126 * rgb[0] + 0.7152 * rgb[1] + 0.0722 * rgb[2];
    EXPECT_GT(lum, prev) << "luminance must rise along the map, t = " << k / 100.0;
    prev = lum;
  }
}

// The slab band tints the gaps between its two heights in the side view, and nothing outside.
TEST(Render, SideViewMarksTheSlab) {
  const double r = 0.5e-3, L = 4e-3;
  Grains g;
  g.add(0, Spheroid{r, r}, 2500.0, Vec3(0.6e-3, 1e-3, r), Quat::Identity(), false);
  g.add(1, Spheroid{r, r}, 2500.0, Vec3(3.4e-3, 1e-3, 6e-3 - r), Quat::Identity(), false);
  RenderSettings s = measuring(RenderSettings::View::Side, 300, 400);
  s.slab = std::array<double, 2>{2e-3, 4e-3};
  const PeriodicXY box{L, L};
  const RenderCamera cam = frame_camera(g, box, s);
  const RgbImage img = render_image(g, box, s);
  const auto at = [&](double x, double z) {
    const auto p = cam.to_pixel(Vec3(x, 0.0, z));
    return img.at(static_cast<int>(p[0]), static_cast<int>(p[1]));
  };
  const auto inside = at(2e-3, 3e-3);
  EXPECT_TRUE(inside[0] > inside[2] && inside[2] < 255) << "warm tint inside the slab";
  const auto above = at(2e-3, 5e-3), below = at(2e-3, 1e-3);
  EXPECT_EQ(above, s.background);
  EXPECT_EQ(below, s.background);
}

// Screen-space binning keeps a 10^4-grain picture fast (a brute-force ray-caster would test
// every grain for each of the ~10^6 rays: minutes). Generous bound for a loaded 2-core machine.
TEST(Render, TenThousandGrainsRenderInSeconds) {
  const Spheroid sp = Spheroid::from_equivalent_radius(0.5e-3, 0.5);
  const double spacing = 2.1 * sp.b;
  const Grains g = lattice_bed(20, 25, spacing, sp, 9);
  ASSERT_GE(g.size(), 10000u);
  const PeriodicXY box{20 * spacing, 20 * spacing};
  RenderSettings s;  // full default quality: 1200 x 900, 2 x 2 samples
  s.view = RenderSettings::View::Oblique;
  const auto t0 = std::chrono::steady_clock::now();
  const RgbImage img = render_image(g, box, s);
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_LT(secs, 20.0);
  EXPECT_EQ(img.rgb.size(), 3u * 1200u * 900u);
}

// The run's picture set: four PNGs; with automatic height a bed taller than wide gets a
// portrait side view and the square cell a near-square top view.
TEST(Render, RunPicturesFitTheirHeightToTheBed) {
  const Spheroid s = Spheroid::from_equivalent_radius(1e-3, 0.5);
  const double spacing = 2.2 * s.b;
  const Grains g = lattice_bed(3, 8, spacing, s, 4);  // 3 x 3 columns, 9 layers tall
  const PeriodicXY box{3 * spacing, 3 * spacing};
  const fs::path dir = fs::temp_directory_path() / fmt::format("sedpack_runpics_{}", ::getpid());
  fs::create_directories(dir);
  const auto files = render_run_pictures(g, box, std::array<double, 2>{5e-3, 9e-3}, dir, 300);
  ASSERT_EQ(files.size(), 4u);
  const auto size_of = [](const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::vector<std::uint8_t> b(24);
    in.read(reinterpret_cast<char*>(b.data()), 24);
    return std::array<std::uint32_t, 2>{be32(b, 16), be32(b, 20)};
  };
  for (const auto& f : files) EXPECT_TRUE(fs::exists(f)) << f;
  const auto side = size_of(dir / "packing_side.png");
  const auto top = size_of(dir / "packing_top.png");
  EXPECT_EQ(side[0], 300u);
  // Side view: drawing area (width minus the 130-pixel legend) over the bed's aspect z/lx.
  RenderSettings side_set;
  side_set.view = RenderSettings::View::Side;
  const RenderCamera cam = frame_camera(g, box, side_set);
  const double aspect = (cam.z_max - cam.z_min) / box.lx;
  ASSERT_GT(aspect, 1.0);
  EXPECT_NEAR(static_cast<double>(side[1]), (300.0 - 130.0) * aspect, 1.0) << "portrait side view";
  EXPECT_EQ(top[0], 300u);
  // Top view of a square cell: the drawing area left of the legend is square.
  EXPECT_NEAR(static_cast<double>(top[1]), 300.0 - 130.0, 1.0);
  fs::remove_all(dir);
}

// The scale bar is a round length (1, 2 or 5 x 10^k m) near a fifth of the drawing's width, and
// its ink run is that length at the camera's pixels per metre; the caption is drawn at the
// bottom left and changes nothing else.
TEST(Render, ScaleBarHasTheLengthItSaysAndTheCaptionStaysAtTheBottom) {
  const Grains g = one_grain(Spheroid{1e-3, 2e-3}, Vec3(0.01, 0.01, 0.005), Quat::Identity());
  const PeriodicXY box{0.02, 0.02};
  RenderSettings s = measuring(RenderSettings::View::Side, 600, 400);
  const RgbImage plain = render_image(g, box, s);
  s.scale_bar = true;
  const RgbImage bar = render_image(g, box, s);
  const RenderCamera cam = frame_camera(g, box, s);
  const double target = 0.2 * s.width / cam.pixels_per_metre;
  const double p10 = std::pow(10.0, std::floor(std::log10(target)));
  double len = p10;
  for (const double m : {2.0, 5.0}) {
    if (m * p10 <= target) len = m * p10;
  }
  ASSERT_GE(len, 0.4 * target);  // a round length near the target
  const int expect = static_cast<int>(std::lround(len * cam.pixels_per_metre));
  // The longest run of dark pixels on one row among the pixels the bar changed.
  int longest = 0;
  for (int j = 0; j < s.height; ++j) {
    int run = 0;
    for (int i = 0; i < s.width; ++i) {
      const auto c = bar.at(i, j);
      const bool changed = c != plain.at(i, j);
      const bool dark = c[0] == 30 && c[1] == 30 && c[2] == 30;
      run = changed && dark ? run + 1 : 0;
      longest = std::max(longest, run);
      if (changed) {
        EXPECT_LT(i, s.width / 2) << "the bar and its label stay at the lower left";
        EXPECT_GT(j, s.height / 2);
      }
    }
  }
  EXPECT_EQ(longest, expect);
  s.scale_bar = false;
  s.caption = "Phi 0.5";
  const RgbImage cap = render_image(g, box, s);
  long changed = 0;
  for (int j = 0; j < s.height; ++j) {
    for (int i = 0; i < s.width; ++i) {
      if (cap.at(i, j) == plain.at(i, j)) continue;
      ++changed;
      EXPECT_GT(j, s.height - 30) << "caption rows only";
    }
  }
  EXPECT_GT(changed, 0);
}
