// Fuzz target: the checkpoint reader (sedpack::check_checkpoint, which parses a whole checkpoint
// as `sedpack run --resume` does and builds the engine without running it) on arbitrary bytes.
//
// The CRC is not verified (verify_checksum = false), so that mutated inputs reach the parser
// behind it; an input that passes is read again with the CRC verified. InputError and
// ConfigError are correct refusals. Any other exception, a crash, a hang or a sanitizer report
// is a finding.
#include "fuzz_support.hpp"
#include "sedpack/config/config.hpp"
#include "sedpack/engine/checkpoint.hpp"
#include "sedpack/io/input_error.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view bytes = sedpack_fuzz::as_text(data, size);
  try {
    sedpack::check_checkpoint(bytes, "fuzz.bin", false);
  } catch (const sedpack::InputError&) {
    return 0;
  } catch (const sedpack::ConfigError&) {
    return 0;
  }
  try {
    sedpack::check_checkpoint(bytes, "fuzz.bin", true);
  } catch (const sedpack::InputError&) {
  } catch (const sedpack::ConfigError&) {
  }
  return 0;
}
