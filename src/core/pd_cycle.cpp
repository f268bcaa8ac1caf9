#include "parasafe/pd_cycle.hpp"

#include <algorithm>
#include <cmath>

namespace parasafe {

PdCycle::PdCycle(const Robot& robot, const PdConfig& config) : robot_(robot), cfg_(config) {}

void PdCycle::trip(Fault f, Command& c) {
  if (fault_ == Fault::kNone) fault_ = f;
  c.tau = Vec3::Zero();
  c.mode = Mode::kSafeTorqueOff;
  c.fault = fault_;
  c.F_hat = Vec3::Zero();
  last_ = c;
}

bool PdCycle::desired(double t, Vec3& x_d, Vec3& qa_d, Vec3& qd_d) const {
  if (!has_task_) {
    qa_d = qa_hold_;
    qd_d = Vec3::Zero();
    return true;
  }
  Vec3 v, a, x_next;
  task_.at(t, x_d, v, a);
  task_.at(t + cfg_.dt, x_next, v, a);
  Vec9 q, q_next;
  int chain = -1;
  if (inverse_kinematics(robot_, x_d, q, chain) != Status::kOk ||
      inverse_kinematics(robot_, x_next, q_next, chain) != Status::kOk)
    return false;
  for (int i = 0; i < 3; ++i) {
    qa_d[i] = q[3 * i];
    qd_d[i] = wrap_angle(q_next[3 * i] - q[3 * i]) / cfg_.dt;
  }
  return true;
}

void PdCycle::step(const Measurement& m, Command& c) {
  if (reset_.exchange(false, std::memory_order_acq_rel)) {
    fault_ = Fault::kNone;
    started_ = false;
    stale_ = 0;
  }
  Trajectory incoming;
  if (task_in_.read(incoming)) {
    task_ = incoming;
    has_task_ = true;
  }
  c = last_;
  if (started_ && m.seq == last_seq_) {  // no new data: bridge, then trip (the supervisor's rule)
    if (++stale_ > cfg_.max_stale_cycles) trip(Fault::kStaleMeasurement, c);
    return;
  }
  stale_ = 0;
  if (tripped()) {
    last_seq_ = m.seq;
    trip(fault_, c);
    return;
  }
  if (!(std::isfinite(m.t) && m.qa.allFinite() && m.qp.allFinite() && m.tau.allFinite())) {
    trip(Fault::kMeasurementNonfinite, c);
    return;
  }
  double h = cfg_.dt;
  Vec3 qd = Vec3::Zero();
  if (started_) {
    h = std::clamp(m.t - t_last_, cfg_.dt, (cfg_.max_stale_cycles + 1) * cfg_.dt);
    qd = (m.qa - qa_last_) / h;
  } else {
    qa_hold_ = m.qa;
    Vec9 q_guess;
    for (int i = 0; i < 3; ++i) q_guess.segment<3>(3 * i) << m.qa[i], m.qp[i], 0.0;
    x_ = fk_seed(robot_, q_guess);
  }
  started_ = true;
  last_seq_ = m.seq;
  t_last_ = m.t;
  qa_last_ = m.qa;
  Vec3 x_fk;
  Vec9 q;
  int iterations = 0;
  double fk_step = 0.0;
  if (forward_kinematics(robot_, m.qa, x_, x_fk, q, iterations, fk_step) == Status::kOk) x_ = x_fk;
  Vec3 x_d = x_, qa_d, qd_d;
  if (!desired(m.t, x_d, qa_d, qd_d)) {
    trip(Fault::kWorkspaceLimit, c);
    return;
  }
  const double lim = robot_.p.torque_limit;
  Vec3 tau = cfg_.kp * (qa_d - m.qa) + cfg_.kd * (qd_d - qd);
  c.tau = tau.cwiseMax(-lim).cwiseMin(lim);
  c.mode = Mode::kTask;
  c.x = x_;
  c.x_d = x_d;
  c.F_hat = Vec3::Zero();
  c.fault = Fault::kNone;
  last_ = c;
}

}  // namespace parasafe
