#include "parasafe/trajectory.hpp"

#include <algorithm>
#include <cmath>

namespace parasafe {

namespace {

void integrate(double tau, const double* pvaj, double& p, double& v, double& a) {
  const double p0 = pvaj[0], v0 = pvaj[1], a0 = pvaj[2], j = pvaj[3];
  p = p0 + tau * (v0 + tau * (a0 / 2 + tau * j / 6));
  v = v0 + tau * (a0 + tau * j / 2);
  a = a0 + tau * j;
}

void sample_dof(const DofProfile& d, double tau, double& p, double& v, double& a) {
  if (d.brake_duration > 0.0) {
    if (tau < d.brake_duration) {
      const int i = tau < d.brake_t[0] ? 0 : 1;
      if (i) tau -= d.brake_t[0];
      integrate(tau, d.brake_pvaj[i], p, v, a);
      return;
    }
    tau -= d.brake_duration;
  }
  double t_sum = 0.0;
  for (int i = 0; i < kProfilePhases; ++i) {
    const double t_next = t_sum + d.t[i];
    if (tau < t_next) {
      integrate(i ? tau - t_sum : tau, d.pvaj[i], p, v, a);
      return;
    }
    t_sum = t_next;
  }
  const double final_pvaj[4] = {d.final_pva[0], d.final_pva[1], d.final_pva[2], 0.0};
  integrate(tau - t_sum, final_pvaj, p, v, a);
}

}  // namespace

void Trajectory::at(double t, Vec3& p, Vec3& v, Vec3& a) const {
  // compare absolute times, so that at(end_time) is the final state exactly
  if (!(t > start_time)) {
    p = initial_p;
    v = initial_v;
    a = initial_a;
    return;
  }
  if (t >= end_time() || n_dof == 0) {
    p = target;
    v.setZero();
    a.setZero();
    return;
  }
  const double tau = t - start_time;
  if (n_dof == 1) {
    double s, sd, sdd;
    sample_dof(dof[0], tau, s, sd, sdd);
    p = origin + delta * s;
    v = delta * sd;
    a = delta * sdd;
    return;
  }
  for (int k = 0; k < 3; ++k) sample_dof(dof[k], tau, p[k], v[k], a[k]);
}

Trajectory hold(const Vec3& p, double t0) {
  Trajectory tr;
  tr.start_time = t0;
  tr.initial_p = p;
  tr.target = p;
  return tr;
}

Trajectory braking(double t0, const Vec3& p0, const Vec3& v0, const Vec3& a0, const Vec3& decel) {
  Trajectory tr;
  tr.start_time = t0;
  tr.initial_p = p0;
  tr.initial_v = v0;
  tr.initial_a = a0;
  tr.n_dof = 3;
  for (int k = 0; k < 3; ++k) {
    DofProfile& d = tr.dof[k];
    const double a = v0[k] > 0.0 ? -decel[k] : (v0[k] < 0.0 ? decel[k] : 0.0);
    const double stop = a != 0.0 ? std::abs(v0[k]) / decel[k] : 0.0;
    d.t[0] = stop;
    d.pvaj[0][0] = p0[k];
    d.pvaj[0][1] = v0[k];
    d.pvaj[0][2] = a;
    const double p_stop = p0[k] + stop * (v0[k] + stop * a / 2);
    d.final_pva[0] = p_stop;
    tr.target[k] = p_stop;
    tr.duration = std::max(tr.duration, stop);
  }
  return tr;
}

}  // namespace parasafe
