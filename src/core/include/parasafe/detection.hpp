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
  Vec3 eps_r = Vec3::Zero();  // this cycle's reaction thresholds
  Vec3 eps_g = Vec3::Zero();  // this cycle's zero-g thresholds
  int chain = 0;              // 1..3: the chain whose elbow the quasi-static path found loaded (0: none)
  SqueezeReading squeeze;     // the quasi-static path's full reading
  bool detected() const { return transient || quasi_static; }
};

class Detector {
 public:
  Detector(const DetectionConfig& config, double dt);
  void reset();
  // xd_d, xdd_d: the commanded velocity and acceleration of the trajectory being followed
  const Detection& update(const Vec3& F_hat, const ModelState& st, const Vec3& xd_d, const Vec3& xdd_d);
  const Detection& last() const { return out_; }
  const QuasiStaticPath& squeeze() const { return squeeze_; }

 private:
  ThresholdConfig thresholds_;
  QuasiStaticPath squeeze_;
  Detection out_;
};

}  // namespace parasafe
