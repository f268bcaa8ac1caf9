// Generalized-momentum observer in operational space, paper eq. (9)-(10), discrete at the control rate:
//   F^ = K_o ( M_x xd - p_0 - int_0^t (F_m - beta + F^) dt ),  beta = g_x + F_fr,x - C_x^T xd.
// With a well identified model F^ follows F_ext with the first-order error dynamics
// K_o^-1 dF^/dt + F^ = F_ext (time constant 1/k_o per axis). At its start it assumes no external wrench.
#pragma once

#include "parasafe/model.hpp"

namespace parasafe {

// Python: EstimatorSettings.gain (k_o per axis, 1/s) and ControllerSettings.dt (s)
struct MomentumConfig {
  Vec3 gain = Vec3::Zero();
  double dt = 0.0;
};

class MomentumObserver {
 public:
  explicit MomentumObserver(const MomentumConfig& config);  // throws unless gain > 0 and gain dt < 1

  void reset();
  // One cycle: this cycle's model state, the motor wrench F_m = J_xqa^-T tau (N, N, Nm) and the time
  // h since the previous update (s; more than dt after lost frames). Returns F^.
  const Vec3& update(const ModelState& st, const Vec3& F_m, double h);
  const Vec3& F_hat() const { return F_hat_; }
  const MomentumConfig& config() const { return config_; }

 private:
  MomentumConfig config_;
  Vec3 F_hat_ = Vec3::Zero();
  bool started_ = false;
  Vec3 p0_ = Vec3::Zero();        // N s, the momentum at the start
  Vec3 integral_ = Vec3::Zero();  // N s, int (F_m - beta + F^) dt since the start
};

}  // namespace parasafe
