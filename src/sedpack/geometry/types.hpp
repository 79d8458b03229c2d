// Small fixed-size math types used throughout sedpack.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <numbers>

#include "sedpack/geometry/forced_inline.hpp"

namespace sedpack {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Quat = Eigen::Quaterniond;

inline constexpr double kPi = std::numbers::pi;

/// Long (symmetry) axis u of a grain: body axis 3 rotated into the lab frame.
[[nodiscard]] inline Vec3 long_axis(const Quat& q) {
  // Third column of the rotation matrix of a unit quaternion, without forming the matrix.
  const double w = q.w(), x = q.x(), y = q.y(), z = q.z();
  return {2.0 * (x * z + w * y), 2.0 * (y * z - w * x), 1.0 - 2.0 * (x * x + y * y)};
}

/// q * v (v rotated by the unit quaternion q), always inlined: Eigen's QuaternionBase::
/// _transformVector, whose expression and order of operations this is (so the same bits), is
/// not inlined into the engine's large loops, where the call and the vectors passed through
/// memory cost more than its 30 flops.
[[nodiscard]] SEDPACK_ALWAYS_INLINE inline Vec3 rotate(const Quat& q, const Vec3& v) {
  const Vec3 qv = q.vec();
  Vec3 uv = qv.cross(v);
  uv += uv;
  return v + q.w() * uv + qv.cross(uv);
}
/// q.conjugate() * v: v rotated by the inverse of the unit quaternion q (same bits as Eigen).
[[nodiscard]] SEDPACK_ALWAYS_INLINE inline Vec3 rotate_inverse(const Quat& q, const Vec3& v) {
  return rotate(q.conjugate(), v);
}

}  // namespace sedpack
