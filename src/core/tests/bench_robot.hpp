// The test bench's robot (src/parasafe/data/planar_3rrr_testbench.toml) for the C++ tests, which
// run without Python and so without the robot file's reader: one copy of its parameters.
#pragma once

#include <cmath>

#include "parasafe/model.hpp"

namespace parasafe {

inline RobotParams bench_params() {
  const double deg = kPi / 180.0;
  const double base_r[3] = {0.6877, 0.6922, 0.6666}, base_a[3] = {0.0, 120.7631, 240.4901};
  const double psi[3] = {90.0, 210.7631, 330.4901}, plat_a[3] = {0.0, 120.0, 240.0};
  RobotParams p;
  for (int i = 0; i < 3; ++i) {
    p.base_joints(i, 0) = base_r[i] * std::cos(base_a[i] * deg);
    p.base_joints(i, 1) = base_r[i] * std::sin(base_a[i] * deg);
    p.platform_joints(i, 0) = 0.107 * std::cos(plat_a[i] * deg);
    p.platform_joints(i, 1) = 0.107 * std::sin(plat_a[i] * deg);
    p.psi[i] = psi[i] * deg;
  }
  p.l1 = Vec3(0.58152, 0.58121, 0.58215);
  p.l2 = Vec3(0.62002, 0.61964, 0.61975);
  p.elbow = Vec3::Ones();
  p.m1 = Vec3::Constant(2.272);
  p.m2 = Vec3::Constant(0.75);
  p.c1 = Vec3::Constant(0.29);
  p.c2 = Vec3::Constant(0.311);
  p.i1 = Vec3::Constant(0.06404);
  p.i2 = Vec3::Constant(0.02401);
  p.m_platform = 0.642;
  p.i_platform = 0.003675;
  p.active_viscous = Vec3(0.00165, 0.00076, 0.00107);
  p.active_coulomb = Vec3(0.565, 0.645, 0.590);
  p.passive_viscous = Vec3(0.0983, 0.2236, 0.0586);
  p.passive_coulomb = Vec3(0.0, 0.0381, 0.0);
  p.qa_min = -150.0 * deg;
  p.qa_max = 150.0 * deg;
  p.torque_limit = 50.0;
  p.gravity = Vec3(0.0, 0.0, -9.81);  // the bench is horizontal: gravity along -z
  return p;
}

inline Robot bench() { return make_robot(bench_params()); }

}  // namespace parasafe
