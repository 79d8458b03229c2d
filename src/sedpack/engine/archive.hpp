// A minimal binary archive for checkpoints: the same `archive(ar)` member serves for writing
// and reading, so what is saved and what is loaded cannot drift apart. Values are stored as
// their raw bytes (the checkpoint is for the same build on the same machine kind: resume is
// bit for bit).
#pragma once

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

class ArchiveWriter {
 public:
  explicit ArchiveWriter(std::ostream& os) : os_(os) {}
  template <class T>
  void operator()(const T& v) {
    if constexpr (std::is_same_v<T, std::string>) {
      (*this)(static_cast<std::uint64_t>(v.size()));
      os_.write(v.data(), static_cast<std::streamsize>(v.size()));
    } else if constexpr (requires {
                           v.data();
                           v.size();
                           typename T::value_type;
                         }) {
      (*this)(static_cast<std::uint64_t>(v.size()));
      os_.write(reinterpret_cast<const char*>(v.data()),
                static_cast<std::streamsize>(v.size() * sizeof(typename T::value_type)));
    } else {
      os_.write(reinterpret_cast<const char*>(&v), sizeof(T));
    }
  }

 private:
  std::ostream& os_;
};

class ArchiveReader {
 public:
  explicit ArchiveReader(std::istream& is) : is_(is) {}
  template <class T>
  void operator()(T& v) {
    if constexpr (std::is_same_v<T, std::string>) {
      std::uint64_t n = 0;
      (*this)(n);
      check_size(n);
      v.resize(n);
      is_.read(v.data(), static_cast<std::streamsize>(n));
    } else if constexpr (requires {
                           v.data();
                           v.size();
                           v.resize(0);
                           typename T::value_type;
                         }) {
      std::uint64_t n = 0;
      (*this)(n);
      check_size(n * sizeof(typename T::value_type));
      v.resize(n);
      is_.read(reinterpret_cast<char*>(v.data()),
               static_cast<std::streamsize>(n * sizeof(typename T::value_type)));
    } else {
      is_.read(reinterpret_cast<char*>(&v), sizeof(T));
    }
    if (!is_) throw std::runtime_error("checkpoint is truncated or corrupt");
  }

 private:
  static void check_size(std::uint64_t bytes) {
    if (bytes > (std::uint64_t{1} << 36)) throw std::runtime_error("checkpoint is corrupt");
  }
  std::istream& is_;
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
}

}  // namespace sedpack
