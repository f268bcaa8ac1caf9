// The reaction trajectory (Algorithm 1, line 21) planned by Ruckig in the cycle. Ruckig<N> with a
// fixed N keeps every buffer in the object, and its calculate() reports failure by a result code.
#include <ruckig/ruckig.hpp>

#include <cmath>
#include <limits>

#include "parasafe/trajectory.hpp"

namespace parasafe {

namespace {

bool succeeded(ruckig::Result r) { return r == ruckig::Result::Working || r == ruckig::Result::Finished; }

// v is zero or parallel (either way) to ``direction``, to rounding (control.trajectory._along)
bool along(const Vec3& v, const Vec3& direction) {
  const double n = v.norm();
  if (n == 0.0) return true;
  return std::abs(v.dot(direction)) / (n * direction.norm()) >= 1.0 - 1e-12;
}

// One degree of freedom of a Ruckig profile as the phases the core samples.
void copy_profile(const ruckig::Profile& pr, DofProfile& d) {
  d = DofProfile{};
  d.brake_duration = pr.brake.duration;
  if (pr.brake.duration > 0.0) {
    for (int i = 0; i < kBrakePhases; ++i) {
      d.brake_t[i] = pr.brake.t[i];
      d.brake_pvaj[i][0] = pr.brake.p[i];
      d.brake_pvaj[i][1] = pr.brake.v[i];
      d.brake_pvaj[i][2] = pr.brake.a[i];
      d.brake_pvaj[i][3] = pr.brake.j[i];
    }
  }
  for (int i = 0; i < kProfilePhases; ++i) {
    d.t[i] = pr.t[i];
    d.pvaj[i][0] = pr.p[i];
    d.pvaj[i][1] = pr.v[i];
    d.pvaj[i][2] = pr.a[i];
    d.pvaj[i][3] = pr.j[i];
  }
  d.final_pva[0] = pr.pf;
  d.final_pva[1] = pr.vf;
  d.final_pva[2] = pr.af;
}

void start(Trajectory& tr, double t0, double duration, const Vec3& p0, const Vec3& v0, const Vec3& a0,
           const Vec3& target) {
  tr = Trajectory{};
  tr.start_time = t0;
  tr.duration = duration;
  tr.initial_p = p0;
  tr.initial_v = v0;
  tr.initial_a = a0;
  tr.target = target;
}

// One jerk-limited profile of ``length`` (m, may be 0) along the unit direction u from p0, the
// limits the tightest of limit_k / |u_k|; v0 and a0 are taken along u. ``forward_share`` scales the
// acceleration along +u only (Ruckig's min_acceleration keeps -u's): what a return to p0 arrives with.
bool line_profile(const Vec3& p0, const Vec3& u, const Vec3& v0, const Vec3& a0, double length,
                  const MotionLimits& limits, double t0, Trajectory& out, double forward_share = 1.0) {
  const double inf = std::numeric_limits<double>::infinity();
  double v = inf, a = inf, j = inf;
  for (int k = 0; k < 3; ++k) {
    if (std::abs(u[k]) == 0.0) continue;
    const double scale = 1.0 / std::abs(u[k]);
    v = std::min(v, limits.velocity[k] * scale);
    a = std::min(a, limits.acceleration[k] * scale);
    j = std::min(j, limits.jerk[k] * scale);
  }
  ruckig::Ruckig<1> otg;
  ruckig::InputParameter<1> inp;
  ruckig::Trajectory<1> traj;
  inp.current_position = {0.0};
  inp.current_velocity = {v0.dot(u)};
  inp.current_acceleration = {a0.dot(u)};
  inp.target_position = {length};
  inp.target_velocity = {0.0};
  inp.target_acceleration = {0.0};
  inp.max_velocity = {v};
  inp.max_acceleration = {a};
  inp.max_jerk = {j};
  if (forward_share < 1.0) {
    inp.max_acceleration = {forward_share * a};
    inp.min_acceleration = std::array<double, 1>{-a};
  }
  if (!succeeded(otg.calculate(inp, traj))) return false;
  start(out, t0, traj.get_duration(), p0, v0.dot(u) * u, a0.dot(u) * u, p0 + length * u);
  out.n_dof = 1;
  out.origin = p0;
  out.delta = u;
  copy_profile(traj.get_profiles()[0][0], out.dof[0]);
  return true;
}

}  // namespace

bool reaction_trajectory(const Vec3& p0, const Vec3& v0, const Vec3& a0, const Vec3& target,
                         const MotionLimits& limits, double t0, Trajectory& out) {
  const Vec3 delta = target - p0;
  const double length = delta.norm();
  if (length > 0.0 && along(v0, delta) && along(a0, delta)) {
    Trajectory line;
    if (!line_profile(p0, delta / length, v0, a0, length, limits, t0, line)) return false;
    line.initial_v = v0;  // as given (along the line)
    line.initial_a = a0;
    line.target = target;
    out = line;
    return true;
  }
  ruckig::Ruckig<3> otg;
  ruckig::InputParameter<3> inp;
  ruckig::Trajectory<3> traj;
  for (int k = 0; k < 3; ++k) {
    inp.current_position[k] = p0[k];
    inp.current_velocity[k] = v0[k];
    inp.current_acceleration[k] = a0[k];
    inp.target_position[k] = target[k];
    inp.target_velocity[k] = 0.0;
    inp.target_acceleration[k] = 0.0;
    inp.max_velocity[k] = limits.velocity[k];
    inp.max_acceleration[k] = limits.acceleration[k];
    inp.max_jerk[k] = limits.jerk[k];
  }
  inp.synchronization = ruckig::Synchronization::Time;
  if (!succeeded(otg.calculate(inp, traj))) return false;
  start(out, t0, traj.get_duration(), p0, v0, a0, target);
  out.n_dof = 3;
  const auto profiles = traj.get_profiles();
  for (int k = 0; k < 3; ++k) copy_profile(profiles[0][k], out.dof[k]);
  return true;
}

bool return_on_line(const Vec3& p0, const Vec3& v0, const Vec3& a0, const MotionLimits& limits, double t0,
                    Trajectory& out, double return_share) {
  const double n = v0.norm();
  if (!(n > 0.0) || !std::isfinite(n)) return false;
  Trajectory line;
  if (!line_profile(p0, v0 / n, v0, a0, 0.0, limits, t0, line, return_share)) return false;
  out = line;
  return true;
}

}  // namespace parasafe
