// The reactive motion planner, Algorithm 1 of the paper with our additions (control/planner.py,
// ReactivePlanner, whose docstring states every rule): zero-g at eps_g once the reaction has acted
// (lines 1-3), the reaction of the strategy at the detection (lines 4-21), the preplanned task
// otherwise (22-23); a contact that persists after the reaction goes to zero-g; never a trapped
// hand (a loaded elbow while holding still is released); a reaction never presses harder (stopped,
// then zero-g); the closed loop corrects the classifiers (a collision that loads an elbow while
// the reaction moves into it is that chain's clamping); a reaction detected while the robot moves
// first brakes back on the line of its motion to the pose of the detection and plans from rest
// there (brake_back; retracing the task's path where the contact no longer shows or the plan would
// move along F^). The mode changes go through the state machine's table (transitions.hpp, next_mode).
//
// One step() per cycle: no heap, no exceptions; what happened goes to Events as fixed-size records
// (notes with codes and numbers, formatted by Python's control/events.py).
#pragma once

#include "parasafe/classifier.hpp"
#include "parasafe/detection.hpp"
#include "parasafe/events.hpp"
#include "parasafe/io.hpp"
#include "parasafe/reactions.hpp"
#include "parasafe/stiffness_schedule.hpp"
#include "parasafe/trajectory.hpp"
#include "parasafe/transitions.hpp"

namespace parasafe {

// The classifiers Algorithm 1 asks (lines 14-16), not owned: an FNN, the scenario's oracle, or none
// (both null: the strategies that need a chain are refused before construction, by Python)
struct ClassifierRef {
  const FnnClassifier* fnn = nullptr;
  const OracleClassifier* oracle = nullptr;
  bool present() const { return fnn != nullptr || oracle != nullptr; }
  Classification classify(const Features& z) const;  // a present classifier's answer (else none)
};

// What the planner commands this cycle (Python's PlannerOutput)
struct PlannerOutput {
  Vec3 x_d = Vec3::Zero(), xd_d = Vec3::Zero(), xdd_d = Vec3::Zero();
  bool zero_g = false;
  Vec3 K = Vec3::Zero();  // the stiffness to apply (blended after the reaction's softening)
  double settle_s = 0.0;  // zero-g: the settling time constant to apply this cycle (0: none)
};

class Planner {
 public:
  // ``robot`` and the classifiers must outlive the planner. ``config``: the reaction settings;
  // ``margins``: the supervisor's (the elbow-opening step's bounds are taken from ``config``);
  // ``squeeze_lever_m``, ``squeeze_distance_m``, ``squeeze_rest_floor_Nm``: QuasiStaticSettings.lever_m,
  // max_distance_m and rest_torque_Nm;
  // ``stiffness_blend_s``: impedance.STIFFNESS_BLEND_S
  Planner(const Robot& robot, const Trajectory& task, const Vec3& K_task, const ReactionConfig& config,
          const ClassifierRef& classifier, const Margins& margins, double squeeze_lever_m, double squeeze_distance_m,
          double squeeze_rest_floor_Nm, double stiffness_blend_s);

  void reset(const Trajectory& task);  // as constructed anew with this task (events cleared)
  // (x_d, xd_d, xdd_d) of the trajectory being followed at t (before this cycle's decision)
  void desired(double t, Vec3& x_d, Vec3& xd_d, Vec3& xdd_d) const;
  const PlannerOutput& step(double t, const Vec3& F_hat, const Detection& det, const ModelState& st);

  Mode mode() const { return mode_; }
  const Events& events() const { return events_; }
  const Trajectory& trajectory() const { return traj_; }
  const Trajectory& task() const { return task_; }
  const Margins& margins() const { return margins_; }  // with the elbow-opening step's bounds
  const ReactionConfig& config() const { return config_; }

 private:
  bool reaction_has_acted(double t, const Vec3& F_hat, const ModelState& st) const;
  double seen(const Vec3& F_hat, const Detection& det) const;
  bool pressing_harder(double t, const Vec3& F_hat, const ModelState& st);
  bool into_contact(const Vec3& F_hat, const ModelState& st) const;
  int corrected_chain(const Vec3& F_hat, const Detection& det, const ModelState& st) const;
  int suspected_chain(const Vec3& F_hat, const ModelState& st) const;
  int above_floor(const Detection& det, int chain) const;
  // never a trapped hand: chain's elbow released while holding still (the detection at rest if none yet)
  Mode release_at_rest(Mode from, double t, const Vec3& F_hat, const ModelState& st, const Detection& det, int chain);
  // the at-rest probe (ReactionConfig.rest_probe_angle): started, false where no turn fits the limits
  bool start_probe(double t, const ModelState& st, int chain);
  // its turn's end: the chain loaded (released), or the other drives' friction (back to the task's goal)
  Mode end_probe(Mode from, double t, const Vec3& F_hat, const ModelState& st, const Detection& det);
  bool probe_motion(double t, const Vec3& p0, const Vec3& target, Trajectory& out) const;
  int loaded_chain(const Detection& det) const { return det.quasi_static ? det.chain : squeeze_seen_; }
  bool at_rest(const ModelState& st) const;

  ReactionContext context(double t, const Vec3& F_hat, const ModelState& st, const Detection& det,
                          bool has_classification, const Classification& classification) const;
  // the actions (transitions.hpp): what they end in
  Outcome enter_zero_g(double t, const ModelState& st, ZeroGReason why, int detail = 0);
  Outcome react(double t, const Vec3& F_hat, const ModelState& st, const Detection& det);
  Outcome correct(double t, const Vec3& F_hat, const ModelState& st, const Detection& det, int chain);
  Outcome stop(double t, const ModelState& st);
  Outcome release(double t, const Vec3& F_hat, const ModelState& st, const Detection& det, int chain);
  Outcome start(double t, const ModelState& st, const Vec3& target, const Vec3& p0, const Vec3& v0, const Vec3& a0,
                double margin_share = 1.0);
  Outcome brake_back(double t, const ModelState& st, const ReactionPlan& plan, const Vec3& p0, const Vec3& v0,
                     const Vec3& a0);
  Outcome plan_at_rest(double t, const Vec3& F_hat, const ModelState& st, const Detection& det);
  bool retrace_target(const ModelState& st, Vec3& target) const;
  // the task's pose d (m of translation) back along its path from p_det, its pose at t_det (or its start)
  Vec3 task_back(double t_det, const Vec3& p_det, double d) const;
  bool path_inside(const Vec3& x, const Vec3& target) const;  // the straight path inside the limits with room
  void watch(double t, const ModelState& st);
  // the state a reaction starts from: the desired one given, or the measured one (start_from)
  void start_state(const ModelState& st, const Vec3& p0_desired, const Vec3& v0_desired, const Vec3& a0_desired,
                   Vec3& p0, Vec3& v0, Vec3& a0) const;
  bool yield_target(const ReactionContext& ctx, const ModelState& st, Vec3& target) const;
  void add_notes(const PlanNotes& notes);
  void note(double t, NoteCode code, int i = 0, double a = 0.0, double b = 0.0) { events_.add_note(Note{t, code, i, a, b}); }

  const Robot* robot_;
  ReactionConfig config_;
  ClassifierRef classifier_;
  Margins margins_;
  double squeeze_lever_m_, squeeze_distance_m_, rest_floor_Nm_;
  Vec3 K_task_;
  StiffnessSchedule stiffness_;
  Trajectory task_, traj_;
  Mode mode_ = Mode::kTask;
  Events events_;
  PlannerOutput out_;
  int squeeze_seen_ = 0;     // the chain last seen loaded (0: none)
  int squeeze_suspect_ = 0;  // a chain the transient path saw pushed open
  int clamped_ = 0;          // the chain a reaction or a release opened (the at-rest floor's)
  double seen_N_ = 0.0;      // N, what this cycle's estimate shows of the force on the person
  double eps_N_ = 0.0;       // N, this cycle's largest translational eps_r
  double eps_held_N_ = 0.0;  // N, eps_N_ held at its peak, decaying with press_hold_s
  double t_eps_ = 0.0;       // s, the cycle eps_held_N_ was last updated
  // the reaction being watched: from when on (s), the seen force at its start (N), eps_r then (N)
  bool watching_ = false;
  double watch_since_ = 0.0, watch_ref_N_ = 0.0, watch_eps_N_ = 0.0;
  bool stopped_ = false;  // braking after a reaction pressed harder (then zero-g)
  bool braking_back_ = false;  // the reaction's first part: back on the line of the motion (brake_back)
  int decided_chain_ = 0;         // the detection's decision, which the plan at rest keeps: its chain,
  bool decided_squeeze_ = false;  // and whether the squeeze path found it
  // the at-rest probe: the chain being probed (0: none), when its turn started, the sum and count of
  // its opening torque over the turn's second half; the chains a probe found free at this rest
  int probe_chain_ = 0;
  double probe_t0_ = 0.0, probe_sum_Nm_ = 0.0;
  int probe_n_ = 0;
  bool probed_free_[kChains] = {false, false, false};
};

}  // namespace parasafe
