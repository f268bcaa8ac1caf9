// Cartesian impedance control in operational space, eq. (6), with factorization damping, eq. (7),
// and Algorithm 1's zero-g (line 2).
#pragma once

#include "parasafe/model.hpp"

namespace parasafe {

Mat3 sqrtm_spd(const Mat3& M);  // symmetric square root S S = M of a symmetric positive definite M
// D_d = M~ D_xi K~ + K~ D_xi M~ with M = M~ M~, K = K~ K~ (K and D_xi diagonal)
Mat3 factorization_damping(const Mat3& M, const Vec3& K, const Vec3& D_xi);
// F_m = c_x + g_x + M_x xdd_d + F_fr,x + K e + D_d e_dot, e = x_d - x (orientation wrapped)
Vec3 impedance_force(const ModelState& s, const Vec3& K, const Vec3& D_xi, const Vec3& x_d, const Vec3& xd_d,
                     const Vec3& xdd_d);
// F_m = g_x, and with settle_time > 0 (s) the damping M_x / settle_time that brings a free platform to rest
Vec3 zero_g_force(const ModelState& s, double settle_time);

}  // namespace parasafe
