#include "parasafe/momentum.hpp"

#include <stdexcept>

namespace parasafe {

MomentumObserver::MomentumObserver(const MomentumConfig& config) : config_(config) {
  if (!(config.dt > 0.0)) throw std::invalid_argument("MomentumConfig.dt must be > 0");
  if (!(config.gain.array() > 0.0).all() || !config.gain.allFinite())
    throw std::invalid_argument("MomentumConfig.gain must be finite and > 0 per axis");
  if (config.gain.maxCoeff() * config.dt >= 1.0) throw std::invalid_argument("MomentumConfig: gain dt must be < 1");
  reset();
}

void MomentumObserver::reset() {
  F_hat_.setZero();
  started_ = false;
}

const Vec3& MomentumObserver::update(const ModelState& st, const Vec3& F_m, double h) {
  const Vec3 p = st.M * st.xd;
  if (!started_) {  // start: no external wrench assumed
    p0_ = p;
    integral_.setZero();
    started_ = true;
    return F_hat_;
  }
  const Vec3 beta = st.g + st.F_fr - st.C.transpose() * st.xd;
  integral_ += (F_m - beta + F_hat_) * h;
  F_hat_ = config_.gain.cwiseProduct(p - p0_ - integral_);
  return F_hat_;
}

}  // namespace parasafe
