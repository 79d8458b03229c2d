// Small fixed-size math types used throughout sedpack.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <numbers>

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

}  // namespace sedpack
