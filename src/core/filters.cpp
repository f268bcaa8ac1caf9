#include "parasafe/filters.hpp"

#include <cmath>
#include <stdexcept>

namespace parasafe {

namespace {
double low_pass_alpha(double cutoff_hz, double h) { return 1.0 - std::exp(-2.0 * kPi * cutoff_hz * h); }
}  // namespace

VelocityEstimator::VelocityEstimator(const VelocityEstimatorConfig& config) : config_(config) {
  if (!(config.dt > 0.0)) throw std::invalid_argument("VelocityEstimatorConfig.dt must be > 0");
  if (!(config.cutoff_hz > 0.0)) throw std::invalid_argument("VelocityEstimatorConfig.cutoff_hz must be > 0");
  alpha_ = low_pass_alpha(config.cutoff_hz, config.dt);
  reset();
}

void VelocityEstimator::reset() {
  has_last_ = false;
  value_.setZero();
}

void VelocityEstimator::reset(const Vec3& q_last) {
  last_ = q_last;
  has_last_ = true;
  value_.setZero();
}

const Vec3& VelocityEstimator::update(const Vec3& q, double h) {
  if (has_last_) {
    const Vec3 raw = (q - last_) / h;
    const double alpha = h == config_.dt ? alpha_ : low_pass_alpha(config_.cutoff_hz, h);
    value_ = value_ + alpha * (raw - value_);
  }
  last_ = q;
  has_last_ = true;
  return value_;
}

}  // namespace parasafe
