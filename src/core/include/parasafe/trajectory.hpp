// Jerk-limited platform trajectories as the core samples them: the phases of constant jerk of
// Ruckig profiles, sampled with absolute time. The task is planned in Python (control/trajectory.py)
// and handed over as segments; a reaction is planned here, in the cycle (reaction_trajectory). Before the start a trajectory holds its initial state, from the end on it
// rests at its target. 0 degrees of freedom: a hold; 1: a path parameter s on the line
// origin + delta * s; 3: x, y, phi directly.
#pragma once

#include "parasafe/types.hpp"

namespace parasafe {

// Per-axis limits (x, y, phi) of a jerk-limited trajectory (Python's MotionLimits)
struct MotionLimits {
  Vec3 velocity = Vec3::Zero();      // m/s, m/s, rad/s
  Vec3 acceleration = Vec3::Zero();  // m/s^2, m/s^2, rad/s^2
  Vec3 jerk = Vec3::Zero();          // m/s^3, m/s^3, rad/s^3
};

constexpr int kBrakePhases = 2;    // Ruckig's brake pre-phase
constexpr int kProfilePhases = 7;  // Ruckig's profile

// One degree of freedom: the brake pre-phase, seven phases, the final state (p, v, a) after them.
struct DofProfile {
  double brake_duration = 0.0;
  double brake_t[kBrakePhases] = {0.0, 0.0};
  double brake_pvaj[kBrakePhases][4] = {};
  double t[kProfilePhases] = {};
  double pvaj[kProfilePhases][4] = {};
  double final_pva[3] = {};
};

struct Trajectory {
  double start_time = 0.0;  // s, absolute
  double duration = 0.0;    // s
  Vec3 initial_p = Vec3::Zero(), initial_v = Vec3::Zero(), initial_a = Vec3::Zero();
  Vec3 target = Vec3::Zero();
  int n_dof = 0;
  Vec3 origin = Vec3::Zero(), delta = Vec3::Zero();
  DofProfile dof[3];

  double end_time() const { return start_time + duration; }
  // (p, v, a) at absolute time t (Ruckig's at_time on the phases)
  void at(double t, Vec3& p, Vec3& v, Vec3& a) const;
};

// Stand still at p from t0 on (zero-g's x_d = x, Algorithm 1 line 3).
Trajectory hold(const Vec3& p, double t0);

// From (p0, v0, a0) at t0, every axis decelerates at ``decel`` (m/s^2, m/s^2, rad/s^2, > 0) to rest:
// what the controller follows while a reaction trajectory is being planned off the cycle.
Trajectory braking(double t0, const Vec3& p0, const Vec3& v0, const Vec3& a0, const Vec3& decel);

// Algorithm 1, line 21 (control.trajectory.plan_reaction documents the choices): the time-optimal
// jerk-limited motion from (p0, v0, a0) at t0 to rest at ``target`` within ``limits``, by Ruckig's
// C++ library with a fixed number of degrees of freedom (no heap, no exceptions: it may run in the
// cycle). On the line to the target when the start state is at rest or moves along it (one profile
// of the path length, each limit the tightest of limit_k / |u_k|), else every axis finishing
// together. False (``out`` untouched) when Ruckig finds no trajectory.
bool reaction_trajectory(const Vec3& p0, const Vec3& v0, const Vec3& a0, const Vec3& target,
                         const MotionLimits& limits, double t0, Trajectory& out);

// From (p0, v0, a0) at t0, the time-optimal jerk-limited motion on the line of v0 back to rest at
// p0: it brakes the motion and retraces it, so every point of the robot backs out along the way it
// came, to first order (a0 is taken along v0: the part across it, a curved path's, is dropped).
// The limits as reaction_trajectory's on a line; the return (the acceleration along v0, which arrives
// at p0) at ``return_share`` of them. False (``out`` untouched) when v0 is zero or not finite, or
// Ruckig finds no trajectory.
bool return_on_line(const Vec3& p0, const Vec3& v0, const Vec3& a0, const MotionLimits& limits, double t0,
                    Trajectory& out, double return_share = 1.0);

}  // namespace parasafe
