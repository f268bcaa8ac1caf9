#include "parasafe/kalman.hpp"

#include <stdexcept>

namespace parasafe {

MomentumKalman::MomentumKalman(const KalmanConfig& config, const KalmanGains& gains, const Robot& robot)
    : config_(config), gains_(gains), robot_(&robot) {
  if (!(config.dt > 0.0)) throw std::invalid_argument("KalmanConfig.dt must be > 0");
  if (!gains.gain.allFinite()) throw std::invalid_argument("KalmanGains.gain must be finite");
  reset();
}

void MomentumKalman::reset() {
  F_hat_.setZero();
  started_ = false;
}

const Vec3& MomentumKalman::update(const ModelState& st, const Vec3& F_m, double h) {
  if (started_) {
    const Vec3 v = (st.x - x_last_) / h;  // phi: the FK's angle is continuous within one cycle
    const Vec3 F_fr = friction(*robot_, st.J_qx, v);
    // the torques read back now are those that acted over the cycle just ended: they, not last
    // cycle's, moved the momentum from the last estimate to this measurement
    const Vec3 u = F_m - (st.g + F_fr - st.C.transpose() * st.xd);
    const Vec3 p_pred = p_ + h * (u + F_hat_);
    const Vec3 innov = st.M * v - p_pred;
    p_ = p_pred + gains_.gain.col(0).cwiseProduct(innov);
    F_hat_ = F_hat_ + gains_.gain.col(1).cwiseProduct(innov);
  } else {  // start: at rest, no external wrench assumed (as the paper's observer)
    p_ = st.M * st.xd;
    started_ = true;
  }
  x_last_ = st.x;
  return F_hat_;
}

}  // namespace parasafe
