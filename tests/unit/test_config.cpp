// Configuration layer: defaults, every kind of validation error (message text and line), --set
// overrides, exact TOML round trip, CSV path resolution, JSON output and the key list.
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <toml++/toml.h>
#include <unistd.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "sedpack/config/config.hpp"
#include "sedpack/config/key_table.hpp"

using namespace sedpack;
namespace fs = std::filesystem;

namespace {

// Bitwise double equality: distinguishes -0.0 from 0.0 and needs no tolerance.
::testing::AssertionResult same_bits(const char* expr_a, const char* expr_b, double a, double b) {
  if (std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b)) {
    return ::testing::AssertionSuccess();
  }
  return ::testing::AssertionFailure() << expr_a << " = " << fmt::format("{}", a) << " but "
                                       << expr_b << " = " << fmt::format("{}", b);
}
#define EXPECT_BITS(a, b) EXPECT_PRED_FORMAT2(same_bits, a, b)

// Every field of params.hpp, compared exactly.
void expect_identical(const Config& x, const Config& y) {
  EXPECT_BITS(x.domain.width, y.domain.width);
  EXPECT_BITS(x.domain.height, y.domain.height);
  EXPECT_EQ(x.domain.base, y.domain.base);
  EXPECT_EQ(x.particles.count, y.particles.count);
  EXPECT_BITS(x.particles.equivalent_radius, y.particles.equivalent_radius);
  EXPECT_BITS(x.particles.aspect_ratio, y.particles.aspect_ratio);
  EXPECT_EQ(x.particles.shape, y.particles.shape);
  ASSERT_EQ(x.particles.axis_ratios.size(), y.particles.axis_ratios.size());
  for (std::size_t k = 0; k < x.particles.axis_ratios.size(); ++k) {
    EXPECT_BITS(x.particles.axis_ratios[k], y.particles.axis_ratios[k]);
  }
  EXPECT_BITS(x.particles.density, y.particles.density);
  EXPECT_EQ(x.particles.initial, y.particles.initial);
  EXPECT_EQ(x.particles.size_distribution, y.particles.size_distribution);
  EXPECT_BITS(x.particles.mixture_fraction, y.particles.mixture_fraction);
  EXPECT_BITS(x.particles.mixture_aspect_ratio, y.particles.mixture_aspect_ratio);
  EXPECT_BITS(x.particles.size_spread, y.particles.size_spread);
  ASSERT_EQ(x.particles.sizes.size(), y.particles.sizes.size());
  for (std::size_t k = 0; k < x.particles.sizes.size(); ++k) {
    EXPECT_BITS(x.particles.sizes[k], y.particles.sizes[k]);
  }
  ASSERT_EQ(x.particles.size_fractions.size(), y.particles.size_fractions.size());
  for (std::size_t k = 0; k < x.particles.size_fractions.size(); ++k) {
    EXPECT_BITS(x.particles.size_fractions[k], y.particles.size_fractions[k]);
  }
  EXPECT_BITS(x.contact.normal_stiffness, y.contact.normal_stiffness);
  EXPECT_BITS(x.contact.restitution, y.contact.restitution);
  EXPECT_BITS(x.contact.friction, y.contact.friction);
  EXPECT_BITS(x.contact.tangential_stiffness_ratio, y.contact.tangential_stiffness_ratio);
  EXPECT_EQ(x.fluid.model, y.fluid.model);
  EXPECT_BITS(x.fluid.density, y.fluid.density);
  EXPECT_BITS(x.fluid.viscosity, y.fluid.viscosity);
  EXPECT_BITS(x.fluid.gravity, y.fluid.gravity);
  EXPECT_EQ(x.fluid.drag_area, y.fluid.drag_area);
  EXPECT_BITS(x.fluid.cell_size, y.fluid.cell_size);
  EXPECT_BITS(x.fluid.column_height, y.fluid.column_height);
  EXPECT_EQ(x.fluid.top, y.fluid.top);
  EXPECT_EQ(x.fluid.voidage, y.fluid.voidage);
  EXPECT_EQ(x.fluid.coupling_interval, y.fluid.coupling_interval);
  EXPECT_BITS(x.fluid.solver_tolerance, y.fluid.solver_tolerance);
  EXPECT_EQ(x.fluid.solver_max_iterations, y.fluid.solver_max_iterations);
  EXPECT_EQ(x.fluid.smoothing, y.fluid.smoothing);
  EXPECT_EQ(x.run.seed, y.run.seed);
  EXPECT_BITS(x.run.max_time, y.run.max_time);
  EXPECT_EQ(x.run.max_steps, y.run.max_steps);
  EXPECT_BITS(x.run.time_step, y.run.time_step);
  EXPECT_EQ(x.run.steps_per_collision, y.run.steps_per_collision);
  EXPECT_EQ(x.run.threads, y.run.threads);
  EXPECT_BITS(x.run.skin, y.run.skin);
  EXPECT_BITS(x.run.settle_force_ratio, y.run.settle_force_ratio);
  EXPECT_BITS(x.run.settle_torque_ratio, y.run.settle_torque_ratio);
  EXPECT_BITS(x.run.settle_speed, y.run.settle_speed);
  EXPECT_BITS(x.run.settle_time, y.run.settle_time);
  EXPECT_BITS(x.run.checkpoint_interval, y.run.checkpoint_interval);
  EXPECT_BITS(x.analysis.slab_thickness, y.analysis.slab_thickness);
  ASSERT_EQ(x.analysis.slab.has_value(), y.analysis.slab.has_value());
  if (x.analysis.slab) {
    EXPECT_BITS((*x.analysis.slab)[0], (*y.analysis.slab)[0]);
    EXPECT_BITS((*x.analysis.slab)[1], (*y.analysis.slab)[1]);
  }
  EXPECT_BITS(x.analysis.profile_bin, y.analysis.profile_bin);
  EXPECT_EQ(x.analysis.rattler_contacts, y.analysis.rattler_contacts);
  EXPECT_BITS(x.output.frame_interval, y.output.frame_interval);
  EXPECT_BITS(x.output.series_interval, y.output.series_interval);
}

// The message of the ConfigError that parsing `text` throws ("" if none is thrown).
std::string error_of(const std::string& text, const std::vector<std::string>& overrides = {}) {
  try {
    (void)parse_config(text, "t.toml", fs::temp_directory_path(), overrides);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

// A fresh directory, removed at the end of the test.
struct TempDir {
  fs::path path;
  explicit TempDir(const std::string& name) {
    path = fs::temp_directory_path() / fmt::format("sedpack_test_config_{}_{}", name, ::getpid());
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
};

void write(const fs::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary);
  out << text;
}

}  // namespace

TEST(Config, EmptyFileGivesParamsDefaults) {
  const Config c = parse_config("", "empty.toml", {});
  expect_identical(c, Config{});
  // And a file of comments and empty sections is the same.
  expect_identical(parse_config("# nothing\n[domain]\n[run]\n", "e.toml", {}), Config{});
}

TEST(Config, ExampleMessageForRestitutionOutOfRange) {
  const std::string text =
      "# a comment\n[domain]\nwidth = 0.1\n\n[contact]\nfriction = 0\nrestitution = 1.5\n";
  EXPECT_EQ(error_of(text), "t.toml:7: contact.restitution = 1.5 is out of range (0, 1]");
}

// Each range bound of docs/CONFIG.md: the value just outside fails with the key, the value as
// written, the allowed range and the line (4: after a comment, the header and a blank line).
TEST(Config, OutOfRangeValuesNameKeyValueRangeAndLine) {
  struct Case {
    const char* key;
    const char* value;
    const char* shown;
    const char* range;
  };
  const Case cases[] = {
      {"domain.width", "0", "0", "(0, inf)"},
      {"domain.height", "-0.5", "-0.5", "(0, inf)"},
      {"particles.count", "-1", "-1", "[0, inf)"},
      {"particles.equivalent_radius", "0.0", "0", "(0, inf)"},
      {"particles.aspect_ratio", "5.0000001", "5.0000001", "(0, 5]"},
      {"particles.aspect_ratio", "0", "0", "(0, 5]"},
      {"particles.density", "0", "0", "(0, inf)"},
      {"contact.normal_stiffness", "-1e5", "-100000", "(0, inf)"},
      {"contact.restitution", "0", "0", "(0, 1]"},
      {"contact.friction", "-0.1", "-0.1", "[0, inf)"},
      {"contact.tangential_stiffness_ratio", "-1", "-1", "[0, inf)"},
      {"fluid.density", "-1", "-1", "[0, inf)"},
      {"fluid.viscosity", "-1e-3", "-0.001", "[0, inf)"},
      {"fluid.gravity", "-9.81", "-9.81", "[0, inf)"},
      {"run.seed", "-1", "-1", "[0, inf)"},
      {"run.max_time", "0", "0", "(0, inf)"},
      {"run.max_steps", "-1", "-1", "[0, inf)"},
      {"run.time_step", "-1e-6", "-1e-06", "(0, inf)"},
      {"run.steps_per_collision", "4", "4", "[5, 2147483647]"},
      {"run.threads", "-1", "-1", "[0, 1024]"},
      {"run.threads", "1025", "1025", "[0, 1024]"},
      {"run.threads", "100000", "100000", "[0, 1024]"},
      {"run.skin", "0", "0", "(0, inf)"},
      {"run.settle_force_ratio", "0", "0", "(0, inf)"},
      {"run.settle_torque_ratio", "0", "0", "(0, inf)"},
      {"run.settle_speed", "0", "0", "(0, inf)"},
      {"run.settle_time", "-1", "-1", "(0, inf)"},
      {"run.checkpoint_interval", "0", "0", "(0, inf)"},
      {"analysis.slab_thickness", "0", "0", "(0, inf)"},
      {"analysis.profile_bin", "0", "0", "(0, inf)"},
      {"analysis.rattler_contacts", "-1", "-1", "[0, 2147483647]"},
      {"output.frame_interval", "-1", "-1", "[0, inf)"},
      {"output.series_interval", "0", "0", "(0, inf)"},
  };
  for (const auto& c : cases) {
    const std::string key = c.key;
    const std::string section = key.substr(0, key.find('.'));
    const std::string leaf = key.substr(key.find('.') + 1);
    const std::string text = fmt::format("# test\n[{}]\n\n{} = {}\n", section, leaf, c.value);
    EXPECT_EQ(error_of(text),
              fmt::format("t.toml:4: {} = {} is out of range {}", key, c.shown, c.range))
        << text;
  }
}

TEST(Config, BoundaryValuesAreAccepted) {
  const Config c = parse_config(
      "[particles]\naspect_ratio = 1\ncount = 0\n[contact]\nrestitution = 1\nfriction = 0\n"
      "tangential_stiffness_ratio = 0\n[fluid]\ndensity = 0\nviscosity = 0\ngravity = 0\n"
      "[run]\nsteps_per_collision = 5\nthreads = 0\nmax_steps = 0\n"
      "[analysis]\nrattler_contacts = 0\n[output]\nframe_interval = 0\n",
      "b.toml", {});
  EXPECT_EQ(c.particles.aspect_ratio, 1.0);
  EXPECT_EQ(c.particles.count, 0);
  EXPECT_EQ(c.contact.restitution, 1.0);
  EXPECT_EQ(c.fluid.density, 0.0);
  EXPECT_EQ(c.run.steps_per_collision, 5);
  EXPECT_EQ(c.output.frame_interval, 0.0);
}

TEST(Config, WrongTypesNameKeyAndLine) {
  EXPECT_EQ(error_of("[particles]\ncount = 1.5\n"),
            "t.toml:2: particles.count must be an integer, got floating-point number 1.5");
  // A whole floating-point number is still not an integer.
  EXPECT_EQ(error_of("[run]\n\nthreads = 4.0\n"),
            "t.toml:3: run.threads must be an integer, got floating-point number 4");
  EXPECT_EQ(error_of("[contact]\nrestitution = \"high\"\n"),
            "t.toml:2: contact.restitution must be a number, got string \"high\"");
  EXPECT_EQ(error_of("[fluid]\nviscosity = true\n"),
            "t.toml:2: fluid.viscosity must be a number [Pa s], got boolean true");
  EXPECT_EQ(error_of("[domain]\nbase = 3\n"),
            "t.toml:2: domain.base must be one of \"random_layer\" | \"floor\", got integer 3");
  EXPECT_EQ(error_of("[fluid]\nmodel = \"navier\"\n"),
            "t.toml:2: fluid.model = \"navier\" is not allowed; it must be one of \"quiescent\" | "
            "\"stokes\"");
  EXPECT_EQ(error_of("[fluid]\ndrag_area = \"area\"\n"),
            "t.toml:2: fluid.drag_area = \"area\" is not allowed; it must be one of "
            "\"projected\" | \"equivalent\"");
  EXPECT_EQ(error_of("[run]\ntime_step = \"fast\"\n"),
            "t.toml:2: run.time_step = \"fast\" is not allowed; it must be \"auto\" or a number of "
            "seconds in (0, inf)");
  EXPECT_EQ(error_of("[run]\ntime_step = 0\n"),
            "t.toml:2: run.time_step = 0 is not a time step; for the automatic one (t_c / "
            "run.steps_per_collision) write \"auto\", otherwise a number of seconds in (0, inf)");
  EXPECT_EQ(error_of("[particles]\ninitial = 7\n"),
            "t.toml:2: particles.initial must be a string, got integer 7");
  EXPECT_EQ(error_of("[analysis]\nslab = [0.01]\n"),
            "t.toml:2: analysis.slab must be an array of two numbers [z_lo, z_hi] in m, got an "
            "array of 1 elements");
  EXPECT_EQ(error_of("[analysis]\nslab = [0.02, 0.01]\n"),
            "t.toml:2: analysis.slab = [0.02, 0.01] is not allowed: it must be [z_lo, z_hi] with "
            "z_lo < z_hi");
  EXPECT_EQ(error_of("[analysis]\nslab = [0.01, \"top\"]\n"),
            "t.toml:2: analysis.slab[1] must be a number [m], got string \"top\"");
  EXPECT_EQ(error_of("domain = 3\n"),
            "t.toml:1: 'domain' must be the section [domain], got integer 3");
}

TEST(Config, NonFiniteValuesAreRejected) {
  EXPECT_EQ(error_of("[contact]\nfriction = nan\n"),
            "t.toml:2: contact.friction = nan is not a finite number; allowed range [0, inf)");
  EXPECT_EQ(error_of("[contact]\nfriction = inf\n"),
            "t.toml:2: contact.friction = inf is not a finite number; allowed range [0, inf)");
  EXPECT_EQ(error_of("[analysis]\nslab = [-inf, 0.1]\n"),
            "t.toml:2: analysis.slab[0] = -inf is not a finite number; allowed range (-inf, inf)");
}

TEST(Config, UnknownKeysAndSectionsSuggestClosestKey) {
  EXPECT_EQ(error_of("[contact]\nrestitutoin = 0.5\n"),
            "t.toml:2: unknown key 'contact.restitutoin'; did you mean 'contact.restitution'?");
  // A key put in the wrong section points to the section that has it.
  EXPECT_EQ(error_of("[fluid]\n\nrestitution = 0.5\n"),
            "t.toml:3: unknown key 'fluid.restitution'; did you mean 'contact.restitution'?");
  EXPECT_EQ(error_of("[domain]\nwidth = 0.1\n[fluids]\nviscosity = 1\n"),
            "t.toml:3: unknown section [fluids]; did you mean [fluid]? (valid sections: [domain] "
            "[particles] [contact] [fluid] [run] [analysis] [output])");
  EXPECT_EQ(error_of("viscosity = 1\n"),
            "t.toml:1: unknown key 'viscosity' outside any section; did you mean "
            "'fluid.viscosity'?");
  // A sub-table is not a key either.
  EXPECT_EQ(error_of("[run.extra]\nx = 1\n"),
            "t.toml:1: unknown key 'run.extra'; did you mean 'run.seed'?");
}

TEST(Config, SyntaxErrorsGiveLineAndColumn) {
  const std::string msg = error_of("[domain]\nwidth = 0.1\nheight = = 3\n");
  EXPECT_EQ(msg.rfind("t.toml:3:", 0), 0u) << msg;
  EXPECT_NE(msg.find("TOML syntax error"), std::string::npos) << msg;
  const std::string dup = error_of("[domain]\nwidth = 0.1\nwidth = 0.2\n");
  EXPECT_EQ(dup.rfind("t.toml:3:", 0), 0u) << dup;
}

// A grain must not touch its own periodic image (docs/CONFIG.md), so w >= 2 * (2b), with
// b = r_v alpha^(-2/3).
TEST(Config, WidthMustExceedTwiceTheGrainLength) {
  // Spheres of r_v = 2 mm: b = 2 mm, so the smallest width is 8 mm.
  EXPECT_EQ(error_of("[domain]\nwidth = 0.0079\n[particles]\naspect_ratio = 1\n"),
            "t.toml:2: domain.width = 0.0079 is too small: it must be at least 2 * (2 * b) = "
            "0.008 m so that a grain cannot touch its own periodic image (b = r_v * "
            "alpha^(-2/3) = 0.002 m for particles.equivalent_radius = 0.002 and "
            "particles.aspect_ratio = 1)");
  EXPECT_EQ(error_of("[domain]\nwidth = 0.0081\n[particles]\naspect_ratio = 1\n"), "");
  // alpha = 0.3: b = 2 mm * 0.3^(-2/3) = 4.463 mm, so 4b = 17.85 mm.
  const double b = 2e-3 * std::pow(0.3, -2.0 / 3.0);
  const std::string bad = error_of("[domain]\nwidth = 0.0175\n[particles]\naspect_ratio = 0.3\n");
  EXPECT_NE(bad.find("domain.width = 0.0175 is too small"), std::string::npos) << bad;
  EXPECT_NE(bad.find("periodic image"), std::string::npos) << bad;
  EXPECT_EQ(error_of(fmt::format("[domain]\nwidth = {}\n[particles]\naspect_ratio = 0.3\n",
                                 4.0 * b * (1 + 1e-12))),
            "");
  // A --set that makes the grains too long for the file's width is caught too.
  const std::string via_set = error_of("[domain]\nwidth = 0.01\n", {"particles.aspect_ratio=0.3"});
  EXPECT_NE(via_set.find("domain.width = 0.01 is too small"), std::string::npos) << via_set;
}

TEST(Config, IntegersAreAcceptedForDoubles) {
  const Config c = parse_config(
      "[domain]\nwidth = 1\n[contact]\nnormal_stiffness = 200000\n"
      "[analysis]\nslab = [0, 1]\n[run]\ntime_step = 1\n",
      "i.toml", {});
  EXPECT_EQ(c.domain.width, 1.0);
  EXPECT_EQ(c.contact.normal_stiffness, 2e5);
  ASSERT_TRUE(c.analysis.slab.has_value());
  EXPECT_EQ((*c.analysis.slab)[0], 0.0);
  EXPECT_EQ((*c.analysis.slab)[1], 1.0);
  EXPECT_EQ(c.run.time_step, 1.0);
}

TEST(Config, SetOverridesNumbersStringsBareWordsAndArrays) {
  const std::string file =
      "[fluid]\nviscosity = 0.1\nmodel = \"quiescent\"\n[run]\ntime_step = 1e-5\n";
  const Config c = parse_config(
      file, "s.toml", {},
      {"fluid.viscosity=0.5", "fluid.model=stokes", "fluid.drag_area=\"equivalent\"",
       "analysis.slab=[0.01, 0.02]", "run.time_step=auto", " run.seed = 42 ", "domain.width=1"});
  EXPECT_EQ(c.fluid.viscosity, 0.5);
  EXPECT_EQ(c.fluid.model, FluidModel::Stokes);
  EXPECT_EQ(c.fluid.drag_area, DragArea::Equivalent);
  ASSERT_TRUE(c.analysis.slab.has_value());
  EXPECT_EQ((*c.analysis.slab)[0], 0.01);
  EXPECT_EQ((*c.analysis.slab)[1], 0.02);
  EXPECT_EQ(c.run.time_step, 0.0);
  EXPECT_EQ(c.run.seed, 42u);
  EXPECT_EQ(c.domain.width, 1.0);
  // Later overrides win; an override replaces a file value that would be invalid.
  const Config d = parse_config("[contact]\nrestitution = 7\n", "s.toml", {},
                                {"contact.restitution=0.2", "contact.restitution=0.9"});
  EXPECT_EQ(d.contact.restitution, 0.9);
  // "auto" for the slab removes an explicit one.
  const Config e =
      parse_config("[analysis]\nslab = [0.01, 0.02]\n", "s.toml", {}, {"analysis.slab=auto"});
  EXPECT_FALSE(e.analysis.slab.has_value());
}

TEST(Config, SetErrorsNameTheOverride) {
  EXPECT_EQ(error_of("", {"fluid.viscosity"}),
            "--set fluid.viscosity: expected key=value with a dotted key, e.g. --set "
            "fluid.viscosity=0.5");
  EXPECT_EQ(error_of("", {"fluid.viscosty=1"}),
            "--set fluid.viscosty=1: unknown key 'fluid.viscosty'; did you mean "
            "'fluid.viscosity'?");
  EXPECT_EQ(error_of("", {"contact.restitution=2"}),
            "--set contact.restitution=2: contact.restitution = 2 is out of range (0, 1]");
  EXPECT_EQ(error_of("", {"particles.count=1.5"}),
            "--set particles.count=1.5: particles.count must be an integer, got floating-point "
            "number 1.5");
  // A bare word for a number is a string, and says so.
  EXPECT_EQ(error_of("", {"fluid.viscosity=thick"}),
            "--set fluid.viscosity=thick: fluid.viscosity must be a number [Pa s], got string "
            "\"thick\"");
}

TEST(Config, ApplyOverrideOnResolvedConfig) {
  Config c = parse_config("[run]\nmax_time = 10\n", "r.toml", {});
  apply_override(c, "run.max_time=25.5");
  EXPECT_EQ(c.run.max_time, 25.5);
  const Config before = c;
  try {
    apply_override(c, "run.max_time=-3");
    FAIL() << "negative max_time accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()),
              "--set run.max_time=-3: run.max_time = -3 is out of range (0, inf)");
  }
  expect_identical(c, before);  // unchanged on error
  // The cross-checks run too: spheres of r_v = 30 mm do not fit a 0.1 m box.
  EXPECT_THROW(apply_override(c, "particles.equivalent_radius=0.03"), ConfigError);
  EXPECT_EQ(c.particles.equivalent_radius, before.particles.equivalent_radius);
}

TEST(Config, TomlRoundTripIsExact) {
  TempDir dir("roundtrip");
  // A CSV whose name needs TOML escaping.
  const fs::path csv = dir.path / "we\"ird \\ name.csv";
  write(csv, "id,x,y,z\n");
  Config c;
  c.domain.width = 0.1 + 0.2;  // 0.30000000000000004
  c.domain.height = 1.0 / 3.0;
  c.domain.base = BaseKind::Floor;
  c.particles.count = 123456789012LL;
  c.particles.equivalent_radius = std::nextafter(2e-3, 1.0);
  c.particles.aspect_ratio = 2.0 / 3.0;
  c.particles.density = 2700.0;  // integral: must still be written as a float
  c.particles.initial = csv.string();
  c.particles.size_distribution = SizeDistribution::Discrete;
  c.particles.sizes = {0.8, 1.0 + 1.0 / 3.0};
  c.particles.size_fractions = {0.1 + 0.2, 0.7};  // 0.30000000000000004: adds up to 1 within 1e-6
  c.particles.mixture_fraction = 1.0 / 3.0;
  c.particles.mixture_aspect_ratio = std::nextafter(2.0, 3.0);
  c.contact.normal_stiffness = 1e20;
  c.contact.restitution = std::nextafter(1.0, 0.0);
  c.contact.friction = -0.0;  // >= 0 and its sign must survive
  c.contact.tangential_stiffness_ratio = 2.0 / 7.0;
  c.fluid.model = FluidModel::Stokes;
  c.fluid.density = 999.9999999999999;
  c.fluid.viscosity = 1e-300;
  c.fluid.gravity = std::numeric_limits<double>::denorm_min();
  c.fluid.drag_area = DragArea::Equivalent;
  c.fluid.cell_size = 0.0;  // auto (an explicit one must divide domain.width)
  c.fluid.column_height = 0.12345678901234567;
  c.fluid.top = FluidTop::Open;
  c.fluid.voidage = Voidage::DiFelice;
  c.fluid.coupling_interval = 17;
  c.fluid.solver_tolerance = 3.0e-9 / 7.0;
  c.fluid.solver_max_iterations = 1234;
  c.fluid.smoothing = 3;
  c.run.seed = static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max());
  c.run.max_time = 12345.678901234567;
  c.run.max_steps = 9007199254740993LL;  // 2^53 + 1: not representable as a double
  c.run.time_step = 1.2345e-5;
  c.run.steps_per_collision = 37;
  c.run.threads = 3;
  c.run.skin = 0.1;
  c.run.settle_force_ratio = 1e-5;
  c.run.settle_torque_ratio = 3.0e-3 / 7.0;
  c.run.settle_speed = 5e-4;
  c.run.settle_time = 0.07;
  c.run.checkpoint_interval = 1e6;
  c.analysis.slab_thickness = 0.01;
  c.analysis.slab = std::array<double, 2>{-1e-17, std::sqrt(2.0) * 1e-2};
  c.analysis.profile_bin = 2.5e-4;
  c.analysis.rattler_contacts = 3;
  c.output.frame_interval = 1e16;
  c.output.series_interval = 0.1 * 3.0;

  const std::string text = config_to_toml(c);
  const Config back = parse_config(text, "roundtrip.toml", {});
  expect_identical(back, c);
  EXPECT_EQ(config_to_toml(back), text);

  // The defaults ("auto" step, no slab) round-trip as well.
  expect_identical(parse_config(config_to_toml(Config{}), "d.toml", {}), Config{});
}

// particles.shape and particles.axis_ratios (docs/CONFIG.md, "Triaxial ellipsoids"): the ratios
// belong to "ellipsoid", which needs three of them within a factor 5 and takes neither a mixture,
// nor the Stokes model, nor long steps; an ellipsoid config echoes and reads back exactly.
TEST(Config, ShapeKeysAreCheckedTogether) {
  const std::string p = "[particles]\n";
  const std::string tri = p + "shape = \"ellipsoid\"\n";
  EXPECT_EQ(error_of(tri + "axis_ratios = [0.8, 1.0, 1.25]\n"), "");
  EXPECT_EQ(error_of(p + "axis_ratios = [0.8, 1.0, 1.25]\n"),
            "t.toml:2: particles.axis_ratios has no effect with particles.shape = \"spheroid\" (it "
            "is for \"ellipsoid\"; a spheroid's shape is particles.aspect_ratio)");
  EXPECT_EQ(error_of(tri),
            "t.toml:2: particles.shape = \"ellipsoid\" needs particles.axis_ratios = [x, y, z], "
            "three numbers (got 0)");
  EXPECT_NE(error_of(tri + "axis_ratios = [1.0, 2.0]\n").find("three numbers (got 2)"),
            std::string::npos);
  EXPECT_EQ(error_of(tri + "axis_ratios = [1.0, 0.0, 2.0]\n"),
            "t.toml:3: particles.axis_ratios[1] = 0 is out of range (0, inf)");
  EXPECT_EQ(error_of(tri + "axis_ratios = [0.5, 1.0, 2.6]\n")
                .rfind("t.toml:3: particles.axis_ratios = [0.5, 1, 2.6]: the largest is 5.2 times "
                       "the smallest, at most 5 allowed",
                       0),
            0U)
      << "the message names where the ratios were set";
  EXPECT_EQ(error_of(tri + "axis_ratios = [0.5, 1.0, 2.5]\n"), "");
  EXPECT_NE(error_of(tri + "axis_ratios = [0.8, 1.0, 1.25]\nmixture_fraction = 0.5\n")
                .find("particles.mixture_fraction > 0 is for spheroids"),
            std::string::npos);
  EXPECT_NE(error_of(tri + "axis_ratios = [0.8, 1.0, 1.25]\n[fluid]\nmodel = \"stokes\"\n")
                .find("needs fluid.model = \"quiescent\""),
            std::string::npos);
  EXPECT_NE(error_of(tri + "axis_ratios = [0.8, 1.0, 1.25]\n[run]\nmultirate = true\n")
                .find("run.multirate = true is for spheroids"),
            std::string::npos);
  EXPECT_EQ(error_of(p + "shape = \"triaxial\"\n"),
            "t.toml:2: particles.shape = \"triaxial\" is not allowed; it must be one of "
            "\"spheroid\" | \"ellipsoid\"");
  // The longest semi-axis sets the periodic width: 4 a_max = 4 r_v 2 / cbrt(0.5 * 2) = 0.016 m.
  EXPECT_NE(error_of("[domain]\nwidth = 0.015\n" + tri + "axis_ratios = [0.5, 1.0, 2.0]\n")
                .find("it must be at least 2 * (2 * a_max) = 0.016 m"),
            std::string::npos);
  Config c;
  c.particles.shape = GrainShape::Ellipsoid;
  c.particles.axis_ratios = {1.0 / 3.0, 0.5, std::nextafter(1.0, 2.0)};
  const std::string text = config_to_toml(c);
  const Config back = parse_config(text, "e.toml", {});
  expect_identical(back, c);
  EXPECT_EQ(config_to_toml(back), text);
}

// The size-distribution keys are checked together, each message naming the keys at fault.
TEST(Config, SizeDistributionKeysAreCheckedTogether) {
  const std::string p = "[particles]\n";
  EXPECT_EQ(error_of(p + "size_spread = 0.2\n"),
            "t.toml: particles.size_spread = 0.2 has no effect with particles.size_distribution = "
            "\"monodisperse\" (it is for \"lognormal\" and \"uniform\")");
  EXPECT_NE(
      error_of(p + "size_distribution = \"uniform\"\nsize_spread = 1\n").find("s must be below 1"),
      std::string::npos);
  EXPECT_NE(error_of(p + "size_distribution = \"lognormal\"\nsizes = [1.0]\n")
                .find("particles.sizes and particles.size_fractions have no effect"),
            std::string::npos);
  EXPECT_NE(error_of(p + "size_distribution = \"discrete\"\nsizes = [1.0, 2.0]\n"
                         "size_fractions = [1.0]\n")
                .find("of the same, non-zero length (got 2 and 1)"),
            std::string::npos);
  EXPECT_NE(error_of(p + "size_distribution = \"discrete\"\nsizes = [1.0, 2.0]\n"
                         "size_fractions = [0.5, 0.6]\n")
                .find("add up to 1.1, not 1"),
            std::string::npos);
  EXPECT_EQ(error_of(p + "sizes = [1.0, -2.0]\n"),
            "t.toml:2: particles.sizes[1] = -2 is out of range (0, 10]");
  EXPECT_EQ(error_of(p + "size_distribution = \"gaussian\"\n"),
            "t.toml:2: particles.size_distribution = \"gaussian\" is not allowed; it must be one "
            "of \"monodisperse\" | \"lognormal\" | \"uniform\" | \"discrete\"");
  // The largest grain sets the periodic width: 4 b of a grain twice the reference radius.
  const std::string wide = "[domain]\nwidth = 0.02\n[particles]\naspect_ratio = 1\n";
  EXPECT_EQ(error_of(wide), "");
  EXPECT_NE(error_of(wide + "size_distribution = \"discrete\"\nsizes = [1.0, 3.0]\n"
                            "size_fractions = [0.5, 0.5]\n")
                .find("domain.width = 0.02 is too small: it must be at least 2 * (2 * b) = 0.024"),
            std::string::npos);
  EXPECT_EQ(error_of(p + "mixture_aspect_ratio = 2\n"),
            "t.toml: particles.mixture_aspect_ratio = 2 has no effect with "
            "particles.mixture_fraction = 0 (set the number fraction of the second shape)");
  EXPECT_EQ(error_of(p + "mixture_fraction = 0.3\nmixture_aspect_ratio = 2\n"), "");
  // A valid discrete mixture parses.
  const Config c = parse_config(p + "size_distribution = \"discrete\"\nsizes = [0.8, 1.25]\n"
                                    "size_fractions = [0.5, 0.5]\n",
                                "t.toml", fs::temp_directory_path());
  EXPECT_EQ(c.particles.sizes, (std::vector<double>{0.8, 1.25}));
}

TEST(Config, RelativeCsvPathIsResolvedAgainstConfigDirectory) {
  TempDir dir("relative");
  fs::create_directories(dir.path / "case" / "data");
  write(dir.path / "case" / "data" / "two.csv", "id,x\n");
  write(dir.path / "case" / "c.toml", "[particles]\ninitial = \"data/two.csv\"\ncount = 2\n");
  const Config c = load_config(dir.path / "case" / "c.toml");
  EXPECT_EQ(c.particles.initial, (dir.path / "case" / "data" / "two.csv").string());
  EXPECT_TRUE(fs::path(c.particles.initial).is_absolute());
  // "../" is normalised away.
  write(dir.path / "case" / "up.toml", "[particles]\ninitial = \"../case/data/two.csv\"\n");
  EXPECT_EQ(load_config(dir.path / "case" / "up.toml").particles.initial,
            (dir.path / "case" / "data" / "two.csv").string());
  // A relative path that does not exist next to the config is an error naming key, line and path.
  write(dir.path / "case" / "bad.toml", "[particles]\n\ninitial = \"nothere.csv\"\n");
  try {
    (void)load_config(dir.path / "case" / "bad.toml");
    FAIL() << "missing CSV accepted";
  } catch (const ConfigError& e) {
    const std::string msg = e.what();
    const std::string where = (dir.path / "case" / "bad.toml").string() + ":3: particles.initial";
    EXPECT_EQ(msg.rfind(where, 0), 0u) << msg;
    EXPECT_NE(msg.find((dir.path / "case" / "nothere.csv").string() + " does not exist"),
              std::string::npos)
        << msg;
    EXPECT_NE(
        msg.find("resolved against the config file's directory, " + (dir.path / "case").string()),
        std::string::npos)
        << msg;
  }
  // From --set, a relative path is resolved against the current directory, and the message
  // says so (not the config file's directory).
  write(dir.path / "case" / "ok.toml", "[particles]\ncount = 3\n");
  try {
    (void)load_config(dir.path / "case" / "ok.toml", {"particles.initial=nothere.csv"});
    FAIL() << "missing CSV accepted";
  } catch (const ConfigError& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.rfind("--set particles.initial=nothere.csv: ", 0), 0u) << msg;
    EXPECT_NE(msg.find((fs::current_path() / "nothere.csv").string() + " does not exist"),
              std::string::npos)
        << msg;
    EXPECT_NE(msg.find("resolved against the current directory, " + fs::current_path().string()),
              std::string::npos)
        << msg;
  }
}

TEST(Config, MissingConfigFileIsNamed) {
  const fs::path p = fs::temp_directory_path() / "sedpack_no_such_dir" / "missing.toml";
  try {
    (void)load_config(p);
    FAIL() << "missing file accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()), "config file " + p.string() + " does not exist");
  }
}

TEST(Config, LoadConfigNamesFileInMessages) {
  TempDir dir("load");
  write(dir.path / "config.toml",
        "[domain]\nwidth = 0.1\n\n[contact]\nfriction = 0\n\n"
        "restitution = 1.5\n");
  try {
    (void)load_config(dir.path / "config.toml");
    FAIL() << "restitution 1.5 accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()), (dir.path / "config.toml").string() +
                                         ":7: contact.restitution = 1.5 is out of range (0, 1]");
  }
  // Overrides are applied by load_config too.
  EXPECT_EQ(load_config(dir.path / "config.toml", {"contact.restitution=0.25"}).contact.restitution,
            0.25);
}

TEST(Config, JsonHasEveryKeyWithResolvedValues) {
  Config c;
  const nlohmann::json j = config_to_json(c);
  EXPECT_EQ(j["run"]["time_step"], "auto");
  EXPECT_FALSE(j["analysis"].contains("slab"));
  EXPECT_EQ(j["domain"]["base"], "random_layer");
  EXPECT_EQ(j["fluid"]["model"], "quiescent");
  EXPECT_EQ(j["fluid"]["drag_area"], "projected");
  EXPECT_EQ(j["particles"]["count"], 9000);
  EXPECT_EQ(j["contact"]["tangential_stiffness_ratio"].get<double>(), 2.0 / 7.0);

  c.run.time_step = 2e-6;
  c.analysis.slab = std::array<double, 2>{0.01, 0.02};
  const nlohmann::json k = config_to_json(c);
  EXPECT_EQ(k["run"]["time_step"].get<double>(), 2e-6);
  EXPECT_EQ(k["analysis"]["slab"], nlohmann::json::array({0.01, 0.02}));
  // Exactly the keys of config_keys(), no more.
  std::size_t n = 0;
  for (const auto& [section, table] : k.items()) n += table.size();
  EXPECT_EQ(n, config_keys().size());
  for (const auto& key : config_keys()) {
    const std::string section = key.substr(0, key.find('.'));
    const std::string leaf = key.substr(key.find('.') + 1);
    EXPECT_TRUE(k.contains(section) && k[section].contains(leaf)) << key;
  }
}

// Every key can be set and is written by config_to_toml; every key is documented.
TEST(Config, EveryKeyIsSettableWrittenAndDocumented) {
  Config c;
  c.analysis.slab = std::array<double, 2>{0.0, 0.01};
  const std::string toml = config_to_toml(c);
  std::ifstream doc_in(fs::path(SEDPACK_SOURCE_DIR) / "docs" / "CONFIG.md");
  std::stringstream doc;
  doc << doc_in.rdbuf();
  ASSERT_FALSE(doc.str().empty()) << "docs/CONFIG.md missing";
  for (const auto& key : config_keys()) {
    const std::string leaf = key.substr(key.find('.') + 1);
    EXPECT_NE(toml.find("\n" + leaf + " = "), std::string::npos) << key;
    EXPECT_NE(doc.str().find("`" + key + "`"), std::string::npos) << key << " not in CONFIG.md";
    // Setting the key to a value of the wrong kind (a table) fails naming it.
    const std::string msg = error_of("", {key + "={x = 1}"});
    EXPECT_NE(msg.find(key), std::string::npos) << msg;
  }
}

// docs/CONFIG.md's key table is the output of `sedpack keys --markdown`: the same rows, in the
// same order, with the same text (regenerate it with that command after changing key_table.cpp).
TEST(Config, ConfigMdKeyTableIsTheKeyTable) {
  std::ifstream doc_in(fs::path(SEDPACK_SOURCE_DIR) / "docs" / "CONFIG.md");
  std::vector<std::string> doc_rows;
  bool in_table = false;
  for (std::string line; std::getline(doc_in, line);) {
    if (line.rfind("| key | meaning", 0) == 0) in_table = true;
    if (in_table && line.rfind('|', 0) != 0) break;
    if (in_table) doc_rows.push_back(line);
  }
  std::vector<std::string> rows;
  std::istringstream gen(config_keys_markdown());
  for (std::string line; std::getline(gen, line);) rows.push_back(line);
  ASSERT_EQ(rows.size(), config_keys().size() + 2);  // header, separator, one row per key
  ASSERT_EQ(doc_rows.size(), rows.size()) << "docs/CONFIG.md has another number of key rows";
  for (std::size_t i = 0; i < rows.size(); ++i) {
    EXPECT_EQ(doc_rows[i], rows[i]) << "docs/CONFIG.md key table, row " << i;
  }
}

// The default column of the key table reads back, through --set, to the params.hpp default: the
// documented default is the one the engine runs with.
TEST(Config, KeyTableDefaultsReadBackToTheParamsDefaults) {
  const std::string defaults = config_to_toml(Config{});
  for (const auto& d : config_key_docs()) {
    if (d.default_value == "omitted") {
      EXPECT_EQ(d.key, "analysis.slab");
      continue;
    }
    std::string value = d.default_value;
    std::erase(value, '`');
    Config c = parse_config("", "t.toml", {}, {d.key + "=" + value});
    EXPECT_EQ(config_to_toml(c), defaults) << d.key << " = " << value;
    // Every row has its text: a meaning, an allowed range, a source of the default.
    EXPECT_FALSE(d.meaning.empty() || d.allowed.empty() || d.source.empty() || d.unit.empty())
        << d.key;
  }
}

// Perturbing one key's value by one step of its own kind changes exactly that key in the echo:
// the table's reader and writers address the same member for every key.
TEST(Config, EachKeyTableRowReadsAndWritesItsOwnMember) {
  const nlohmann::json base = config_to_json(Config{});
  const std::map<std::string, std::string> changed = {
      {"domain.base", "\"floor\""},
      {"particles.initial", "\"random\""},
      {"particles.shape", "\"ellipsoid\""},
      {"particles.axis_ratios", "[1.0, 2.0, 3.0]"},
      {"particles.size_distribution", "\"lognormal\""},
      {"particles.sizes", "[1.0]"},
      {"particles.size_fractions", "[1.0]"},
      {"fluid.model", "\"stokes\""},
      {"fluid.drag_area", "\"equivalent\""},
      {"fluid.top_boundary", "\"open\""},
      {"fluid.voidage", "\"di_felice\""},
      {"run.time_step", "1e-5"},
      {"run.sleep", "true"},
      {"run.multirate", "true"},
      {"analysis.slab", "[0.01, 0.02]"},
  };
  const auto get = [](const nlohmann::json& j, const std::string& key) {
    const std::string s = key.substr(0, key.find('.'));
    const std::string l = key.substr(key.find('.') + 1);
    return j.contains(s) && j.at(s).contains(l) ? j.at(s).at(l) : nlohmann::json();
  };
  for (const auto& key : config_keys()) {
    std::string value;
    if (auto it = changed.find(key); it != changed.end()) {
      value = it->second;
    } else if (get(base, key).is_number_integer() || get(base, key).is_number_unsigned()) {
      value = std::to_string(get(base, key).get<std::int64_t>() + 1);
    } else {
      const double v = get(base, key).get<double>();
      value = fmt::format("{}", v > 0.0 ? 0.75 * v : 0.0625);
    }
    // Apply to a default Config without the cross-checks' say: the member is what is checked.
    Config c;
    config_detail::find_key(key)->read(*config_detail::find_key(key), c,
                                       *toml::parse("v = " + value).get("v"),
                                       config_detail::Site{"t", fs::current_path()});
    const nlohmann::json j = config_to_json(c);
    for (const auto& other : config_keys()) {
      const bool same = get(j, other) == get(base, other);
      if (other == key && key != "particles.initial") {
        EXPECT_FALSE(same) << key << " = " << value << " did not change its own value";
      } else if (other != key) {
        EXPECT_TRUE(same) << key << " = " << value << " changed " << other;
      }
    }
  }
}

TEST(Config, KeysListingNamesAnUnknownKey) {
  EXPECT_NE(config_keys_text({"fluid.viscosity"}).find("[Pa s]"), std::string::npos);
  try {
    (void)config_keys_text({"fluid.visc"});
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("did you mean 'fluid.viscosity'"), std::string::npos)
        << e.what();
  }
}
