#include "parasafe/detection.hpp"

#include <algorithm>
#include <cmath>

namespace parasafe {

NoiseMonitor::NoiseMonitor(const ThresholdConfig& config, double dt)
    : c_(config),
      dt_(dt),
      a_mean_(1.0 - std::exp(-dt / config.noise_mean_s)),
      a_var_(1.0 - std::exp(-dt / config.noise_window_s)) {
  reset();
}

void NoiseMonitor::reset() {
  started_ = false;
  mean_.setZero();
  var_ = c_.noise.cwiseProduct(c_.noise);
  learned_.setZero();
  raise_.setZero();
  above_ = 0;
  warned_ = false;
}

void NoiseMonitor::update(const Vec3& F_hat, bool detected, bool gated) {
  if (!started_) {
    started_ = true;
    mean_ = F_hat;
    return;
  }
  const Vec3 d = F_hat - mean_;
  mean_ = mean_ + a_mean_ * d;
  bool above = false;
  for (int j = 0; j < 3; ++j) {
    const double dd = d[j] * d[j];
    if (!detected && c_.noise[j] > 0.0 && (!gated || dd <= c_.noise_gate * c_.noise_gate * var_[j])) {
      // a running mean until a window's worth is learned (the calibrated level counting as one)
      const double a = std::max(a_var_, 1.0 / (learned_[j] + 2.0));
      var_[j] = var_[j] + a * (dd - var_[j]);
      learned_[j] = learned_[j] + 1.0;
    }
    const double sigma = std::sqrt(var_[j]);
    const double above_calibrated = c_.noise_gain * std::max(sigma - c_.noise[j], 0.0);
    const double to_sigmas = c_.noise[j] > 0.0 ? c_.noise_sigmas * sigma - c_.floor[j] : 0.0;
    raise_[j] = std::max(std::max(above_calibrated, to_sigmas), 0.0);
    if (c_.noise[j] > 0.0 && sigma > c_.noise_warn_ratio * c_.noise[j]) above = true;
  }
  above_ = above ? above_ + 1 : 0;
  if (!warned_ && above_ * dt_ >= c_.noise_window_s) warned_ = true;
}

Detector::Detector(const DetectionConfig& config, double dt)
    : thresholds_(config.thresholds),
      eps_r_(config.thresholds),
      squeeze_(config.quasi_static),
      noise_(config.thresholds, dt) {}

void Detector::reset() {
  eps_r_.reset();
  squeeze_.reset();
  noise_.reset();
  out_ = Detection();
  since_start_s_ = 0.0;
}

const Detection& Detector::update(const Vec3& F_hat, const ModelState& st, const Vec3& xd_d, const Vec3& xdd_d,
                                  bool suspected, bool task, double h) {
  out_.eps_r = eps_r_.update(xd_d, xdd_d, task, h) + noise_.raise();  // the floor raised by the online noise
  out_.eps_g = eps_g(thresholds_, out_.eps_r);
  out_.squeeze = squeeze_.update(F_hat, st, xdd_d, h);
  // the estimator starts from one sample, and a floor raised by the noise needs samples of it: the
  // transient path arms after arm_after_s (from rest, the robot has barely moved by then). Until
  // then the noise is learned from every sample: a gate at the calibrated level would leave out the
  // very noise that is above it.
  const bool armed = since_start_s_ >= thresholds_.arm_after_s - 1e-12;
  since_start_s_ += h;
  out_.armed = armed;
  out_.transient = armed && exceeds(F_hat, out_.eps_r);
  out_.gross = armed && exceeds(F_hat, out_.eps_g);
  out_.quasi_static = out_.squeeze.loaded;
  out_.chain = out_.squeeze.chain;
  noise_.update(F_hat, out_.transient || out_.quasi_static || suspected, armed);
  return out_;
}

}  // namespace parasafe
