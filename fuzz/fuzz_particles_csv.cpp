// Fuzz target: the particles.csv reader (sedpack::parse_particles_csv) on arbitrary text.
//
// InputError is the correct refusal. Any other exception, a crash, a hang or a sanitizer report
// is a finding. Grains that parse must survive the bitwise round trip the reader promises:
// write_particles_csv then read_particles_csv gives the identical state.
#include <cstdlib>
#include <cstring>
#include <string>

#include "fuzz_support.hpp"
#include "sedpack/io/particles_csv.hpp"

namespace {

constexpr double kDensity = 2500.0;

bool same_bits(double a, double b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

bool same_bits(const sedpack::Vec3& a, const sedpack::Vec3& b) {
  return same_bits(a.x(), b.x()) && same_bits(a.y(), b.y()) && same_bits(a.z(), b.z());
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  sedpack::Grains g;
  try {
    g = sedpack::parse_particles_csv(sedpack_fuzz::as_text(data, size), "fuzz.csv", kDensity);
  } catch (const sedpack::InputError&) {
    return 0;
  }
  static const std::filesystem::path path = sedpack_fuzz::scratch_dir() / "particles.csv";
  sedpack::write_particles_csv(g, path);
  const sedpack::Grains back = sedpack::read_particles_csv(path, kDensity);
  if (back.size() != g.size()) std::abort();
  for (std::size_t i = 0; i < g.size(); ++i) {
    const bool same = back.id[i] == g.id[i] && back.fixed[i] == g.fixed[i] &&
                      same_bits(back.x[i], g.x[i]) && same_bits(back.v[i], g.v[i]) &&
                      same_bits(back.w[i], g.w[i]) && same_bits(back.q[i].w(), g.q[i].w()) &&
                      same_bits(back.q[i].vec(), g.q[i].vec()) &&
                      same_bits(back.shape[i].a, g.shape[i].a) &&
                      same_bits(back.shape[i].b, g.shape[i].b) &&
                      same_bits(back.mass[i], g.mass[i]);
    if (!same) std::abort();
  }
  return 0;
}
