// While the supervisor brakes (safe_brake) and the quasi-static path finds an elbow loaded, the brake
// yields instead of holding the squeeze: it adds the estimated contact wrench F^ (Supervisor::
// safe_torque). The added wrench goes through a first-order low-pass (release_filter_s): fed back
// raw, a fast estimator's noise and latency keep the yielding robot from coming to rest. Once the
// elbow reads free (its torque back below the squeeze's onset level) the wrench decays with the
// same time constant instead of vanishing, and below release_done_N the brake takes over
// (control/controller.py, Controller._braking).
#pragma once

#include "parasafe/detection.hpp"

namespace parasafe {

// release_filter_s, release_done_N: control.controller's RELEASE_FILTER_S and RELEASE_DONE_N;
// rest_speed: ReactionSettings.rest_speed (a release only once the brake has slowed the robot,
// where the estimate is free of the dynamic model error).
struct BrakeReleaseConfig {
  double release_filter_s = 0.0;  // s
  double release_done_N = 0.0;    // N (Nm)
  double rest_speed = 0.0;        // m/s (rad/s for phi), per axis of x_dot
};

class BrakeRelease {
 public:
  explicit BrakeRelease(const BrakeReleaseConfig& config);
  void reset();
  // One braking cycle on valid measurements: F^ and the detection of this cycle, xd the platform
  // velocity, h (s) since the previous sample. True when the brake adds ``release`` this cycle.
  bool update(const Vec3& F_hat, const Detection& det, const Vec3& xd, double h, Vec3& release);
  int chain() const { return chain_; }  // 1..3: the chain whose elbow is being released (0: none)
  const Vec3& wrench() const { return F_; }

 private:
  BrakeReleaseConfig c_;
  int chain_ = 0;
  Vec3 F_ = Vec3::Zero();
};

}  // namespace parasafe
