// control.settings.ReactionSettings' defaults as the C++ tests' reaction config (one copy for them).
#pragma once

#include "parasafe/planner.hpp"

namespace parasafe {

inline ReactionConfig reaction_defaults(Strategy strategy, int max_releases) {
  const double deg = kPi / 180.0;
  ReactionConfig c;
  c.strategy = strategy;
  c.stiffness = 2000.0;
  c.distance = 0.05;
  c.opening_angle = 5.0 * deg;
  c.start_from = StartFrom::kActual;
  c.limits = MotionLimits{Vec3(0.5, 0.5, 3.0), Vec3(100.0, 100.0, 60.0), Vec3(1e5, 1e5, 6000.0)};
  c.persist_s = 0.15;
  c.eps_g_grace_s = 0.02;
  c.zero_g_settle_s = 0.1;
  c.torque_margin = 0.6;
  c.return_share = 0.5;
  c.rest_probe_angle = 0.034906585039886591;  // 2 deg
  c.rest_probe_speed = 0.3;
  c.rest_probe_acceleration = 6.0;
  c.rest_probe_share = 0.5;
  c.elbow_opening_angle = 3.0 * deg;
  c.elbow_opening_max = 15.0 * deg;
  c.rest_speed = 0.05;
  c.clearance = 0.008;
  c.elbow_opening_step_max = 0.12;
  c.elbow_opening_rotation_max = 35.0 * deg;
  c.release_settle_s = 0.1;
  c.max_releases = max_releases;
  c.press_factor = 1.5;
  c.press_allowance_N = 5.0;
  c.press_hold_s = 0.005;
  c.brake_back = true;
  return c;
}

}  // namespace parasafe
