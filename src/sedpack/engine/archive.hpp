// A minimal binary archive for checkpoints: the same `archive(ar)` member serves for writing
// and reading, so what is saved and what is loaded cannot drift apart. Values are stored as
// their raw bytes (the checkpoint is for the same build on the same machine kind: resume is
// bit for bit). Both sides keep a running CRC-32 of the bytes they pass and a byte count, so a
// checkpoint can end with a trailer that the reader verifies (engine/checkpoint.hpp), and the
// reader refuses any length field that points past the end of the payload.
#pragma once

#include <zlib.h>

#include <cstdint>
#include <cstring>
#include <istream>
#include <ostream>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include "sedpack/geometry/spheroid.hpp"

namespace sedpack {

static_assert(sizeof(Vec3) == 3 * sizeof(double) && sizeof(Quat) == 4 * sizeof(double));

/// CRC-32 (zlib's polynomial) of `n` bytes, continuing from `crc` (0 to start).
inline std::uint32_t crc32_update(std::uint32_t crc, const void* data, std::uint64_t n) {
  const auto* p = static_cast<const Bytef*>(data);
  uLong c = crc;
  while (n > 0) {
    const auto chunk = static_cast<uInt>(std::min<std::uint64_t>(n, 1u << 30));
    c = ::crc32(c, p, chunk);
    p += chunk;
    n -= chunk;
  }
  return static_cast<std::uint32_t>(c);
}

class ArchiveWriter {
 public:
  explicit ArchiveWriter(std::ostream& os) : os_(os) {}
  template <class T>
  void operator()(const T& v) {
    if constexpr (std::is_same_v<T, std::string>) {
      (*this)(static_cast<std::uint64_t>(v.size()));
      put(v.data(), v.size());
    } else if constexpr (requires {
                           v.data();
                           v.size();
                           typename T::value_type;
                         }) {
      (*this)(static_cast<std::uint64_t>(v.size()));
      put(v.data(), v.size() * sizeof(typename T::value_type));
    } else {
      put(&v, sizeof(T));
    }
  }
  /// Bytes written so far and their CRC-32.
  [[nodiscard]] std::uint64_t bytes() const { return bytes_; }
  [[nodiscard]] std::uint32_t crc() const { return crc_; }

 private:
  void put(const void* p, std::uint64_t n) {
    os_.write(static_cast<const char*>(p), static_cast<std::streamsize>(n));
    crc_ = crc32_update(crc_, p, n);
    bytes_ += n;
  }
  std::ostream& os_;
  std::uint64_t bytes_ = 0;
  std::uint32_t crc_ = 0;
};

/// Thrown by ArchiveReader for a length field past the end or a short read.
struct ArchiveError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class ArchiveReader {
 public:
  /// `limit`: the number of payload bytes the stream holds from here; no read goes past it.
  explicit ArchiveReader(std::istream& is, std::uint64_t limit = ~std::uint64_t{0})
      : is_(is), limit_(limit) {}
  template <class T>
  void operator()(T& v) {
    if constexpr (std::is_same_v<T, std::string>) {
      std::uint64_t n = 0;
      (*this)(n);
      check_size(n);
      v.resize(n);
      get(v.data(), n);
    } else if constexpr (requires {
                           v.data();
                           v.size();
                           v.resize(0);
                           typename T::value_type;
                         }) {
      std::uint64_t n = 0;
      (*this)(n);
      constexpr std::uint64_t elem = sizeof(typename T::value_type);
      if (n > (limit_ - bytes_) / elem) fail_past_end();
      v.resize(n);
      get(v.data(), n * elem);
    } else {
      get(&v, sizeof(T));
    }
  }
  [[nodiscard]] std::uint64_t bytes() const { return bytes_; }
  [[nodiscard]] std::uint64_t limit() const { return limit_; }
  /// Moves back to stream position `pos`, where bytes() was `bytes_at_pos`, to read again.
  void reread_from(std::streampos pos, std::uint64_t bytes_at_pos) {
    is_.clear();
    is_.seekg(pos);
    bytes_ = bytes_at_pos;
  }

 private:
  void check_size(std::uint64_t n) const {
    if (n > limit_ - bytes_) fail_past_end();
  }
  [[noreturn]] static void fail_past_end() {
    throw ArchiveError("a length field points past the end of the checkpoint (corrupt)");
  }
  void get(void* p, std::uint64_t n) {
    check_size(n);
    is_.read(static_cast<char*>(p), static_cast<std::streamsize>(n));
    if (!is_) throw ArchiveError("the checkpoint ends early (truncated)");
    bytes_ += n;
  }
  std::istream& is_;
  std::uint64_t limit_;
  std::uint64_t bytes_ = 0;
};

/// Every array of a Grains, in a fixed order.
template <class Ar, class G>
void archive_grains(Ar& ar, G& g) {
  ar(g.x);
  ar(g.q);
  ar(g.v);
  ar(g.w);
  ar(g.angmom);
  ar(g.force);
  ar(g.torque);
  ar(g.shape);
  ar(g.mass);
  ar(g.inertia);
  ar(g.fixed);
  ar(g.id);
  ar(g.c);  // empty unless some grain is triaxial
}

}  // namespace sedpack
