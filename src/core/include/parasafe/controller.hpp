// The whole 1 kHz cycle (control/controller.py documents it; docs/core.md): sensors -> model ->
// estimator -> detection -> Algorithm 1 (planner.hpp) -> impedance law -> torques, with the
// supervisor around it. Every piece is built at construction, step() allocates nothing, throws
// nothing and returns within the cycle; a fault puts the robot into the supervisor's safe state,
// which keeps tracking the robot (each new sample updates the model and the estimate).
#pragma once

#include <cstdint>

#include "parasafe/brake_release.hpp"
#include "parasafe/cycle.hpp"
#include "parasafe/detection.hpp"
#include "parasafe/estimator.hpp"
#include "parasafe/filters.hpp"
#include "parasafe/planner.hpp"
#include "parasafe/sample_clock.hpp"
#include "parasafe/supervisor.hpp"

namespace parasafe {

// What the Python side fills from control.settings.ControllerSettings (control/core_config.py).
struct ControllerConfig {
  double dt = 0.0;              // s, the control cycle
  Vec3 K = Vec3::Zero();        // N/m, N/m, Nm/rad: the task stiffness
  Vec3 D_xi = Vec3::Zero();     // damping ratios
  VelocityEstimatorConfig velocity;
  SampleClockConfig clock;
  EstimatorKind estimator = EstimatorKind::kMomentum;
  MomentumConfig momentum;
  KalmanConfig kalman;
  KalmanGains kalman_gains;
  FusionConfig fusion;
  FusionGains fusion_gains;
  DetectionConfig detection;
  SupervisorConfig supervisor;
  BrakeReleaseConfig release;
  ReactionConfig reaction;
  Margins margins;                 // the supervisor's limits the reactions stay inside
  double squeeze_lever_m = 0.0;    // QuasiStaticSettings.lever_m
  double squeeze_distance_m = 0.0; // QuasiStaticSettings.max_distance_m
  double squeeze_rest_floor_Nm = 0.0;  // QuasiStaticSettings.rest_torque_Nm
  double stiffness_blend_s = 0.0;  // the stiffness schedule's blend
};

// What the last cycle computed (the log and the Python side read it between cycles).
struct CycleState {
  bool has_model = false;      // a model was ever computed
  bool model_fresh = false;    // the last cycle's model came from that cycle's sample
  ModelState model;            // the latest model
  Vec3 F_hat = Vec3::Zero();
  Vec3 x_d = Vec3::Zero();
  bool has_detection = false;
  Detection detection;
  double duration_s = 0.0;     // s, the last step's compute time
  double max_duration_s = 0.0; // s, the largest since the start
  // s, the largest CPU time of the cycle's thread in one step: what the cycle computed, without
  // the time the thread was preempted (a wall-clock duration far above it is the scheduler's)
  double max_cpu_s = 0.0;
  // steps whose CPU time exceeded the supervisor's cycle budget: the cycle's own overruns (the
  // supervisor counts the wall-clock ones, preemption included: what a deadline sees)
  std::int64_t cpu_overruns = 0;
  std::int64_t cycles = 0;
};

class Controller : public Cycle {
 public:
  // ``robot`` and ``classifier`` are copied / referenced: the classifier's cores must outlive it.
  Controller(const Robot& robot, const Trajectory& task, const ControllerConfig& config,
             const ClassifierRef& classifier);
  Controller(const Controller&) = delete;
  Controller& operator=(const Controller&) = delete;

  void step(const Measurement& m, Command& c) override;
  // A sample the caller could not even type (a time stamp or counter that is no number, arrays of
  // the wrong shape, a malformed IMU sample): trip with ``fault`` at t and command the safe state
  // without a new sample, as step() does for a sample the supervisor rejects.
  void reject(double t, Fault fault, Command& c);

  // Back to task mode on ``task``: everything a run starts from (Controller.reset in Python checks
  // that the robot rests first).
  void restart(const Trajectory& task);

  Mode mode() const;
  const CycleState& cycle() const { return cycle_; }
  const Supervisor& supervisor() const { return supervisor_; }
  Supervisor& supervisor() { return supervisor_; }
  const Planner& planner() const { return planner_; }
  const Estimator& estimator() const { return estimator_; }
  const Detector& detector() const { return detector_; }
  const VelocityEstimator& velocity() const { return velocity_; }
  const ControllerConfig& config() const { return c_; }
  const Robot& robot() const { return robot_; }
  // once per run: the noise monitor warned (the Python side logs its text), the safe state ran
  // without a model (joint-space damping only)
  bool noise_warned() const { return noise_warned_; }
  // the numbers of that warning: when (s), the estimate's noise (1 sigma) and the thresholds' raise then
  double noise_warned_t() const { return noise_t_; }
  const Vec3& noise_warned_sigma() const { return noise_sigma_; }
  const Vec3& noise_warned_raise() const { return noise_raise_; }
  bool no_model() const { return no_model_; }

 private:
  bool update_model(const Measurement& m, double h, bool seed_from_passive, ModelState& st);
  bool tracking(const Measurement& m, bool have_st);
  const Vec3* braking(const Measurement& m, bool have_st);
  void finish(Command& c, bool have_st, double t_start);

  Robot robot_;
  ControllerConfig c_;
  VelocityEstimator velocity_;
  SampleClock clock_;
  Estimator estimator_;
  Detector detector_;
  Supervisor supervisor_;
  BrakeRelease release_;
  Planner planner_;
  CycleState cycle_;
  ModelState st_;  // this cycle's model
  Vec3 release_F_ = Vec3::Zero();
  double cpu_start_ = 0.0;  // s, the thread's CPU time at the start of this step
  double last_h_ = 0.0;  // s, the sample interval tracking() used this cycle
  bool has_guess_ = false;
  Vec3 x_guess_ = Vec3::Zero();
  bool noise_warned_ = false;
  double noise_t_ = 0.0;
  Vec3 noise_sigma_ = Vec3::Zero(), noise_raise_ = Vec3::Zero();
  bool no_model_ = false;
};

}  // namespace parasafe
