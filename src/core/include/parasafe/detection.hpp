// Contact detection (control/detection.py): both paths, once per cycle after the estimator.
// The transient path (Algorithm 1): any |F^_j| >= eps_r,j is a reaction (line 4), >= eps_g,j
// zero-g (line 1); the quasi-static path (squeeze.hpp): a chain's elbow loaded by a slow squeeze.
#pragma once

#include "parasafe/squeeze.hpp"
#include "parasafe/thresholds.hpp"

namespace parasafe {

// Fields named as control.detection.DetectionSettings' (its thresholds resolved: never None here).
struct DetectionConfig {
  ThresholdConfig thresholds;
  QuasiStaticConfig quasi_static;
};

// What the detector says in one cycle.
struct Detection {
  bool transient = false;     // any |F^_j| >= eps_r,j: a reaction (Algorithm 1 line 4)
  bool gross = false;         // any |F^_j| >= eps_g,j: zero-g (line 1)
  bool quasi_static = false;  // a chain's elbow is loaded (the squeeze path)
  bool armed = false;         // the transient path runs (ThresholdConfig::arm_after_s after the start)
  Vec3 eps_r = Vec3::Zero();  // this cycle's reaction thresholds
  Vec3 eps_g = Vec3::Zero();  // this cycle's zero-g thresholds
  int chain = 0;              // 1..3: the chain whose elbow the quasi-static path found loaded (0: none)
  SqueezeReading squeeze;     // the quasi-static path's full reading
  bool detected() const { return transient || quasi_static; }
};

// The estimate's noise, online (control.detection.NoiseMonitor): per axis m <- m + a_m (F^ - m)
// and, while no contact is detected, var <- var + a_v ((F^ - m)^2 - var) for the samples within
// noise_gate sigma of m (a running mean until a window's worth is learned; ``gated`` false: every
// sample, while the noise is not known yet); the variance starts at the calibrated level.
// raise = max(noise_gain x max(sigma - noise, 0), noise_sigmas x sigma - floor, 0), zero on an axis
// whose calibrated noise is 0. Its weights and window count samples of the nominal dt (each sample
// one draw of the noise), where the detector's holds, filters and dwells count time (h).
class NoiseMonitor {
 public:
  NoiseMonitor(const ThresholdConfig& config, double dt);
  void reset();
  void update(const Vec3& F_hat, bool detected, bool gated = true);
  const Vec3& raise() const { return raise_; }
  Vec3 sigma() const { return var_.cwiseSqrt(); }
  const Vec3& mean() const { return mean_; }
  // sigma has stayed above noise_warn_ratio x noise (a calibrated axis) for noise_window_s
  bool warned() const { return warned_; }

 private:
  ThresholdConfig c_;
  double dt_, a_mean_, a_var_;
  bool started_ = false;
  Vec3 mean_ = Vec3::Zero(), var_ = Vec3::Zero(), raise_ = Vec3::Zero(), learned_ = Vec3::Zero();
  int above_ = 0;
  bool warned_ = false;
};

class Detector {
 public:
  Detector(const DetectionConfig& config, double dt);
  void reset();
  // xd_d, xdd_d: the commanded velocity and acceleration of the trajectory being followed;
  // suspected: the caller already suspects a contact (a reaction, a safe state): no noise is learned;
  // task: the robot follows its task (eps_r's motion term is held, HeldThreshold); h: s since the
  // last new sample (the cycle, or more after lost frames: the holds, filters and dwells count time)
  const Detection& update(const Vec3& F_hat, const ModelState& st, const Vec3& xd_d, const Vec3& xdd_d,
                          bool suspected, bool task, double h);
  const Detection& last() const { return out_; }
  const QuasiStaticPath& squeeze() const { return squeeze_; }
  const NoiseMonitor& noise() const { return noise_; }

 private:
  ThresholdConfig thresholds_;
  HeldThreshold eps_r_;
  QuasiStaticPath squeeze_;
  NoiseMonitor noise_;
  Detection out_;
  double since_start_s_ = 0.0;
};

}  // namespace parasafe
