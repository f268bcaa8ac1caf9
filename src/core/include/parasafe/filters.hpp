// Velocity estimation as on the bench: a backward difference of the encoders followed by a
// first-order low-pass 1 / (1 + s / (2 pi f_c)), discretised exactly (zero-order hold):
// y += alpha (u - y), alpha = 1 - exp(-2 pi f_c h). After lost frames the step h is the time
// since the previous sample, and both the difference quotient and alpha use it.
#pragma once

#include "parasafe/types.hpp"

namespace parasafe {

// Python: control.filters.VelocityEstimator(n, dt, cutoff_hz)
struct VelocityEstimatorConfig {
  double dt = 0.0;         // s, the nominal sample period
  double cutoff_hz = 0.0;  // Hz, f_c
};

class VelocityEstimator {
 public:
  explicit VelocityEstimator(const VelocityEstimatorConfig& config);  // throws on dt or cutoff_hz <= 0

  void reset();                    // the next sample gives zero
  void reset(const Vec3& q_last);  // the next sample is differentiated against q_last
  // New encoder sample, h s after the previous one -> filtered velocity (the first sample gives zero).
  const Vec3& update(const Vec3& q, double h);
  const Vec3& value() const { return value_; }
  double alpha() const { return alpha_; }  // at the nominal period
  const VelocityEstimatorConfig& config() const { return config_; }

 private:
  VelocityEstimatorConfig config_;
  double alpha_ = 0.0;
  bool has_last_ = false;
  Vec3 last_ = Vec3::Zero();
  Vec3 value_ = Vec3::Zero();
};

}  // namespace parasafe
