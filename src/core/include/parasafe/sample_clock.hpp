// Time since the previous new sample, from the time stamps (control/controller.py,
// Controller._elapsed): 1 ms, or more after lost frames (which the supervisor bridges).
// Differentiating and integrating over the nominal cycle would double the velocity after a lost frame.
#pragma once

namespace parasafe {

// dt: ControllerSettings.dt; max_stale_cycles: SupervisorSettings.max_stale_cycles.
struct SampleClockConfig {
  double dt = 0.0;           // s, the control cycle
  int max_stale_cycles = 0;  // the supervisor trips beyond this many lost frames
};

class SampleClock {
 public:
  explicit SampleClock(const SampleClockConfig& config) : c_(config) {}
  void reset() { has_last_ = false; }
  // s since the previous sample at t: dt for the first sample, else within [dt, (max_stale_cycles + 1) dt]
  double elapsed(double t);

 private:
  SampleClockConfig c_;
  bool has_last_ = false;
  double last_ = 0.0;
};

}  // namespace parasafe
