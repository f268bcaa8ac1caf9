// The transient path's adaptive thresholds (control/detection.py ThresholdSettings) and Algorithm 1's
// detection test. eps_r follows the model error: a floor plus terms that grow with the commanded
// acceleration and velocity (where the model's error lives); with both gains zero they are the
// paper's fixed thresholds (Sec. IV-C). While the robot follows its task the motion term is held at
// its peak: the robot follows a drop of the commanded acceleration with the impedance's lag, and
// the model error with it (docs/estimators.md, "The threshold's hold").
#pragma once

#include "parasafe/types.hpp"

namespace parasafe {

// Fields named as control.detection.ThresholdSettings' (N, N, Nm per axis x, y, phi).
struct ThresholdConfig {
  Vec3 floor = Vec3::Zero();          // N, N, Nm
  Vec3 accel_gain = Vec3::Zero();     // N per m/s^2 (Nm per rad/s^2 for phi)
  Vec3 velocity_gain = Vec3::Zero();  // N per m/s (Nm per rad/s for phi)
  double eps_g_factor = 0.0;          // eps_g = eps_g_factor eps_r ...
  Vec3 eps_g_min = Vec3::Zero();      // ... but never below this (zero-g means a large wrench)
  // the floor raised by the estimate's online noise (detection.hpp NoiseMonitor)
  Vec3 noise = Vec3::Zero();      // N, N, Nm: the calibrated noise (1 sigma); 0: that axis not raised
  double noise_gain = 0.0;        // the floor grows by this x the noise above the calibrated level
  double noise_sigmas = 0.0;      // ... and is never below this x the online noise (a calibrated axis)
  double noise_mean_s = 0.01;     // s: the noise is F^ about its low-pass of this time constant
  double noise_window_s = 0.2;    // s: the variance's time constant
  double noise_gate = 4.0;        // a sample farther than this x sigma from the mean is left out
  double noise_warn_ratio = 3.0;  // warn once sigma stays above this x noise for noise_window_s
  double arm_after_s = 0.0;       // s: the transient path arms this long after the detector's start
  Vec3 motion_hold_s = Vec3::Zero();  // s: the motion term held at its peak, decaying with this (0: not held)
};

// eps_r = floor + accel_gain |xdd_d| + velocity_gain |xd_d| (per axis), the motion term not held
Vec3 eps_r(const ThresholdConfig& c, const Vec3& xd_d, const Vec3& xdd_d);

// eps_r cycle by cycle, its motion term m = accel_gain |xdd_d| + velocity_gain |xd_d| held while the
// robot follows its task: held <- max(m, held exp(-h / motion_hold_s)), per axis, over the h s since
// the last update (the cycle, or more after lost frames); otherwise (a reaction, a safe state) m of
// the cycle.
class HeldThreshold {
 public:
  explicit HeldThreshold(const ThresholdConfig& config) : c_(config) {}
  void reset() { held_.setZero(); }
  // -> eps_r = floor + the held motion term
  Vec3 update(const Vec3& xd_d, const Vec3& xdd_d, bool hold, double h);

 private:
  ThresholdConfig c_;
  Vec3 held_ = Vec3::Zero();
};
// eps_g = max(eps_g_factor eps_r, eps_g_min), NaN-propagating like np.maximum
Vec3 eps_g(const ThresholdConfig& c, const Vec3& eps_r);
// Algorithm 1's test: |F_j| >= eps_j on any axis j
bool exceeds(const Vec3& F, const Vec3& eps);

}  // namespace parasafe
