// Fuzz target: the config parser (sedpack::parse_config) on arbitrary TOML text.
//
// ConfigError and InputError are correct refusals. Any other exception, a crash, a hang or a
// sanitizer report is a finding. A config that parses must also survive what every run does with
// it: config_to_json(...).dump() (summary.json) and config_to_toml, whose text must parse back to
// the same config (checkpoints and sweep cases rely on that).
#include <cstdlib>
#include <string>

#include "fuzz_support.hpp"
#include "sedpack/config/config.hpp"
#include "sedpack/io/input_error.hpp"

namespace {

// The folder relative particles.initial paths resolve against; it holds one valid CSV, so that
// `particles.initial = "grains.csv"` passes the existence check.
const std::filesystem::path& base_dir() {
  static const std::filesystem::path dir = [] {
    const std::filesystem::path d = sedpack_fuzz::scratch_dir() / "config";
    std::filesystem::create_directories(d);
    sedpack_fuzz::write_file(d / "grains.csv",
                             "id,x,y,z,qw,qx,qy,qz,vx,vy,vz,wx,wy,wz,a,b,fixed\n"
                             "1,0.01,0.01,0.01,1,0,0,0,0,0,0,0,0,0,0.001,0.002,0\n");
    return d;
  }();
  return dir;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text = sedpack_fuzz::as_text(data, size);
  sedpack::Config config;
  try {
    config = sedpack::parse_config(text, "fuzz.toml", base_dir(), {});
  } catch (const sedpack::ConfigError&) {
    return 0;
  } catch (const sedpack::InputError&) {
    return 0;
  }
  (void)sedpack::config_to_json(config).dump();
  const std::string toml = sedpack::config_to_toml(config);
  // A config sedpack wrote itself must read back: any refusal here is a finding.
  const sedpack::Config again = sedpack::parse_config(toml, "written.toml", base_dir(), {});
  if (sedpack::config_to_toml(again) != toml) std::abort();
  return 0;
}
