// Steady-state Kalman filter on the generalized momentum with the wrench as a random walk, per axis
// state (p, F_ext) (docs/estimators.md): predict p over the cycle with the motor wrench and the
// model's beta, measure p = M_x v with v the FK pose's finite difference, correct with the constant
// gain designed in Python (control/estimators/kalman.py, SciPy's DARE). The friction in beta is
// evaluated at that finite-difference velocity (not the controller's 30 Hz filtered one: its lag
// would be the estimate's lag too).
#pragma once

#include "parasafe/model.hpp"

namespace parasafe {

// Python: ControllerSettings.dt (s)
struct KalmanConfig {
  double dt = 0.0;
};

// Derived in Python from KalmanSettings at construction: MomentumKalman.gain, one row per axis
// (x, y, phi), columns the gains of the momentum and of the wrench.
struct KalmanGains {
  Mat32 gain = Mat32::Zero();
};

class MomentumKalman {
 public:
  // `robot` (the controller's model, for the friction) must outlive the filter.
  MomentumKalman(const KalmanConfig& config, const KalmanGains& gains, const Robot& robot);  // throws on dt <= 0

  void reset();
  // One cycle with this cycle's model state, motor wrench F_m (N, N, Nm) and the time h since the
  // previous update (s). Returns F^. The first cycle starts at rest with no external wrench.
  const Vec3& update(const ModelState& st, const Vec3& F_m, double h);
  const Vec3& F_hat() const { return F_hat_; }
  const Vec3& momentum() const { return p_; }  // N s, the filter's momentum estimate
  const KalmanConfig& config() const { return config_; }
  const KalmanGains& gains() const { return gains_; }

 private:
  KalmanConfig config_;
  KalmanGains gains_;
  const Robot* robot_;
  Vec3 F_hat_ = Vec3::Zero();
  bool started_ = false;
  Vec3 p_ = Vec3::Zero();       // N s
  Vec3 x_last_ = Vec3::Zero();  // the last cycle's FK pose
};

}  // namespace parasafe
