// The bridge's stand-in cycle until the controller plugs into the real-time loop: a joint-space
// PD that follows the task (its inverse kinematics) and trips to zero torque when the
// measurements stop. It is what the bridge's fault tests drive: it has the supervisor's stale
// rule (bridge max_stale_cycles repeated samples with the last command, trip on the next), and
// nothing of contact detection or reaction.
#pragma once

#include <atomic>
#include <cstdint>

#include "parasafe/cycle.hpp"
#include "parasafe/model.hpp"
#include "parasafe/trajectory.hpp"
#include "parasafe/triple_buffer.hpp"

namespace parasafe {

// Field names are those of parasafe.bridge.settings.PdSettings (SI units).
struct PdConfig {
  double kp = 0.0;             // Nm/rad per active joint
  double kd = 0.0;             // Nm s/rad per active joint
  int max_stale_cycles = 0;    // repeated samples bridged with the last command; one more trips
  double dt = 0.0;             // s, the nominal cycle
};

class PdCycle : public Cycle {
 public:
  PdCycle(const Robot& robot, const PdConfig& config);
  // any thread: the task to follow from the next cycle on (a wait-free hand-over)
  void set_task(const Trajectory& task) { task_in_.write(task); }
  // any thread: clear a trip at the next cycle (the stand-in has no condition on the reset)
  void request_reset() { reset_.store(true, std::memory_order_release); }
  void step(const Measurement& m, Command& c) override;

  // read by the cycle's own thread, or after it stopped
  bool tripped() const { return fault_ != Fault::kNone; }
  Fault fault() const { return fault_; }
  std::int64_t stale() const { return stale_; }

 private:
  void trip(Fault f, Command& c);
  bool desired(double t, Vec3& x_d, Vec3& qa_d, Vec3& qd_d) const;

  Robot robot_;
  PdConfig cfg_;
  TripleBuffer<Trajectory> task_in_;
  Trajectory task_;
  bool has_task_ = false;
  std::atomic<bool> reset_{false};
  Fault fault_ = Fault::kNone;
  bool started_ = false;
  std::int64_t last_seq_ = 0;
  std::int64_t stale_ = 0;
  double t_last_ = 0.0;
  Vec3 qa_last_ = Vec3::Zero(), qa_hold_ = Vec3::Zero(), x_ = Vec3::Zero();
  Command last_;
};

}  // namespace parasafe
