// The checkpoint file (checkpoint.bin in a run folder; docs/RELIABILITY.md):
//
//   payload  = archive of: magic "SEDPACK-CHECKPOINT-6", the resolved config (TOML text), the
//              driver state, the engine state (engine/archive.hpp writes raw bytes)
//   trailer  = u64 payload size, u32 CRC-32 of the payload, the 4 bytes "SPKE"
//
// A reader checks, before it parses anything: the magic and its format version, the trailer's
// end marker, that the file is exactly payload + trailer long (no truncation, no appended
// bytes) and the CRC; then it parses the payload with every length field bounded by the
// payload's end, checks the engine's arrays against each other, and that the parse consumed
// the whole payload. Any failure is an InputError naming the file (exit code 2).
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

namespace sedpack {

inline constexpr char kCheckpointMagic[] = "SEDPACK-CHECKPOINT-6";
inline constexpr char kCheckpointEndTag[4] = {'S', 'P', 'K', 'E'};
inline constexpr std::uint64_t kCheckpointTrailerBytes = 16;

/// Parses a whole checkpoint held in memory as `sedpack run --resume` does (config, driver and
/// engine state; the engine is built but not run). `verify_checksum = false` skips only the CRC
/// comparison, so that a fuzzer reaches the parser behind it. Throws InputError (or ConfigError
/// for an embedded config that does not parse) naming `name`; never anything else for any input.
void check_checkpoint(std::string_view bytes, const std::string& name, bool verify_checksum);

}  // namespace sedpack
