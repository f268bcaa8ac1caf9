#include "parasafe/impedance.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>

namespace parasafe {

Mat3 sqrtm_spd(const Mat3& M) {
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(M);
  const Eigen::Matrix3d& V = eig.eigenvectors();
  return V * eig.eigenvalues().cwiseSqrt().asDiagonal() * V.transpose();
}

Mat3 factorization_damping(const Mat3& M, const Vec3& K, const Vec3& D_xi) {
  // M~ diag(D_xi K~); K~ D_xi M~ is its transpose (both factors symmetric or diagonal)
  const Mat3 A = sqrtm_spd(M) * (D_xi.array() * K.array().sqrt()).matrix().asDiagonal();
  return A + A.transpose();
}

Vec3 impedance_force(const ModelState& s, const Vec3& K, const Vec3& D_xi, const Vec3& x_d, const Vec3& xd_d,
                     const Vec3& xdd_d) {
  const Mat3 D = factorization_damping(s.M, K, D_xi);
  Vec3 e = x_d - s.x;
  e[2] = wrap_angle(e[2]);  // the orientation error the short way round
  return s.C * s.xd + s.g + s.M * xdd_d + s.F_fr + K.cwiseProduct(e) + D * (xd_d - s.xd);
}

Vec3 zero_g_force(const ModelState& s, double settle_time) {
  if (settle_time > 0.0) return s.g - (s.M * s.xd) / settle_time;
  return s.g;
}

}  // namespace parasafe
