// Fixed-size linear algebra of the core: every quantity of the 1 kHz cycle has a size known at
// compile time, so nothing in the cycle allocates (Eigen's fixed-size types live on the stack).
#pragma once

#include <Eigen/Core>

namespace parasafe {

constexpr int kChains = 3;

using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;
using Vec9 = Eigen::Matrix<double, 9, 1>;
using Mat2 = Eigen::Matrix2d;
using Mat3 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;
using Mat32 = Eigen::Matrix<double, 3, 2, Eigen::RowMajor>;  // one 2-D point or direction per chain (row)
using Mat93 = Eigen::Matrix<double, 9, 3, Eigen::RowMajor>;  // J_qx of eq. (1)

constexpr double kPi = 3.14159265358979323846;

}  // namespace parasafe
