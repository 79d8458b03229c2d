// Fuzz target: the sweep file parser (sedpack::load_sweep, which resolves the file into its plan
// of validated cases) on arbitrary TOML text. load_sweep reads a path, so the input is written to
// sweep.toml in a scratch folder that also holds base.toml, a small valid config that the seeds
// name as `base = "base.toml"`, and grains.csv for particles.initial.
//
// ConfigError and InputError are correct refusals. Any other exception, a crash, a hang or a
// sanitizer report is a finding. Nothing runs: load_sweep only plans.
#include <string>

#include "fuzz_support.hpp"
#include "sedpack/config/config.hpp"
#include "sedpack/io/input_error.hpp"
#include "sedpack/sweep/sweep.hpp"

namespace {

const std::filesystem::path& sweep_dir() {
  static const std::filesystem::path dir = [] {
    const std::filesystem::path d = sedpack_fuzz::scratch_dir() / "sweep";
    std::filesystem::create_directories(d);
    sedpack_fuzz::write_file(d / "base.toml",
                             "[domain]\nwidth = 0.012\nheight = 0.03\n"
                             "[particles]\ncount = 6\n"
                             "[run]\nmax_steps = 10\nthreads = 1\n"
                             "[output]\nframe_interval = 0.0\n");
    sedpack_fuzz::write_file(d / "grains.csv",
                             "id,x,y,z,qw,qx,qy,qz,vx,vy,vz,wx,wy,wz,a,b,fixed\n"
                             "1,0.005,0.005,0.01,1,0,0,0,0,0,0,0,0,0,0.001,0.002,0\n");
    return d;
  }();
  return dir;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::filesystem::path file = sweep_dir() / "sweep.toml";
  sedpack_fuzz::write_file(file, sedpack_fuzz::as_text(data, size));
  try {
    (void)sedpack::load_sweep(file, sweep_dir() / "out");
  } catch (const sedpack::ConfigError&) {
  } catch (const sedpack::InputError&) {
  }
  return 0;
}
