#include "parasafe/brake_release.hpp"

#include <cmath>

namespace parasafe {

BrakeRelease::BrakeRelease(const BrakeReleaseConfig& config) : c_(config) { reset(); }

void BrakeRelease::reset() {
  chain_ = 0;
  F_.setZero();
}

bool BrakeRelease::update(const Vec3& F_hat, const Detection& det, const Vec3& xd, double h, Vec3& release) {
  // the chain loaded, until its elbow torque is back below the squeeze's onset level
  const bool slow = std::abs(xd[0]) < c_.rest_speed && std::abs(xd[1]) < c_.rest_speed && std::abs(xd[2]) < c_.rest_speed;
  if (det.quasi_static && slow)
    chain_ = det.chain;
  else if (chain_ != 0 && det.squeeze.free[chain_ - 1])
    chain_ = 0;
  const Vec3 target = chain_ != 0 ? F_hat : Vec3::Zero();
  F_ += (1.0 - std::exp(-h / c_.release_filter_s)) * (target - F_);
  // done when every axis is below release_done_N (never with a NaN: np.max propagates it)
  const double d = c_.release_done_N;
  if (chain_ == 0 && std::abs(F_[0]) < d && std::abs(F_[1]) < d && std::abs(F_[2]) < d) {
    F_.setZero();
    return false;
  }
  release = F_;
  return true;
}

}  // namespace parasafe
