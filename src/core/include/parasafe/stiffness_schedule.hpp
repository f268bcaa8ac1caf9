// A diagonal stiffness K(t) that moves to a new value by a linear blend over `blend` s: the
// commanded force K(t) e stays continuous although K jumps (e.g. to the softer reaction stiffness).
#pragma once

#include "parasafe/types.hpp"

namespace parasafe {

// Python: control.impedance.StiffnessSchedule(K, blend)
struct StiffnessScheduleConfig {
  double blend = 0.0;  // s; <= 0: a change takes effect at once
};

class StiffnessSchedule {
 public:
  StiffnessSchedule(const StiffnessScheduleConfig& config, const Vec3& K);

  void reset(const Vec3& K);             // K from now on, no blend under way
  void set(const Vec3& K_new, double t);  // blend from K(t) to K_new, starting at t (s)
  Vec3 at(double t) const;                // K(t)
  const Vec3& target() const { return to_; }
  const StiffnessScheduleConfig& config() const { return config_; }

 private:
  StiffnessScheduleConfig config_;
  Vec3 from_, to_;
  double t0_;
};

}  // namespace parasafe
