// The line of action of the estimated wrench and what the reactions derive from it, eq. (12)-(16),
// (20). Sign convention: F_ext = [f_x, f_y, m_z] is the wrench the environment exerts on the
// robot at the platform origin, so f points away from the obstacle and a retraction along +n_f
// moves away from it.
#pragma once

#include "parasafe/types.hpp"

namespace parasafe {

constexpr double kFMin = 1e-9;  // N: below this the direction of f is undefined

// r_mP,LoA of eq. (13), the shortest lever from the platform origin to the line of action: the
// Moore-Penrose solution of r x f = m, m_z [f_y, -f_x] / |f|^2 (zero when f vanishes)
Vec2 minimal_lever(const Vec2& f, double m_z);
// n_f = f / |f|, eq. (14); zero when f vanishes
Vec2 direction(const Vec2& f);
// d (3,) of eq. (16): the distance of each coupling joint C_i (rows, world) from the line of action
Vec3 coupling_distances(const Vec3& F_ext, const Vec3& x, const Mat32& C);
// eq. (15): the new platform position x_t + d_react n_f
Vec2 retraction_target(const Vec3& x, const Vec3& F_ext, double distance);
// eq. (20): phi - sgn(d qp_i / d phi) |gamma|, which opens the clamping angle pi - qp_i
double opening_target(double phi, double dqp_dphi, double gamma);

}  // namespace parasafe
