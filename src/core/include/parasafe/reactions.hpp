// The reaction strategies of Algorithm 1 (lines 4-21): what the robot does at a detection. A
// strategy turns the situation at detection (ReactionContext) into a ReactionPlan: the target pose
// of the reaction trajectory, or zero-g (docs/controller_api.md).
//
// - none: only detect (never asked to plan);
// - zero_g: zero-g already at eps_r;
// - retraction: x_t + d_react n_f (eq. 15), the task's orientation (line 19);
// - structure_opening: the measured translation held, the orientation of eq. (20) for the chain;
// - retraction+structure_opening: both;
// - elbow_opening: the chain's elbow opened with the whole platform pose (elbow_opening.hpp);
// - auto: Algorithm 1 with the classifiers: a collision gets the retraction, a clamping (classified,
//   or a squeeze the quasi-static path found) the elbow opening (lines 14-17).
//
// A strategy that needs a chain and has none (the classifiers said collision): structure opening
// holds the measured pose ("hold"), retraction + structure opening and elbow opening retract.
#pragma once

#include <cstdint>

#include "parasafe/classifier.hpp"
#include "parasafe/elbow_opening.hpp"
#include "parasafe/trajectory.hpp"

namespace parasafe {

// What a scenario's strategy names (Python's control.reactions.STRATEGIES); a plan says what it
// executed as events.hpp's Executed (which has hold: a structure opening without a chain).
enum class Strategy : std::int8_t {
  kNone = 0,
  kZeroG,
  kRetraction,
  kStructureOpening,
  kRetractionStructureOpening,
  kElbowOpening,
  kAuto,
};
constexpr int kStrategies = 7;
const char* strategy_name(Strategy s);  // "none", "zero_g", "retraction", ..., "auto"
const char* executed_name(Executed e);  // "none", "zero_g", ..., "elbow_opening", "hold"
bool needs_chain(Strategy strategy);    // asks the classifiers (lines 9-16)
bool reacts(Strategy strategy);         // false: detection only

enum class StartFrom : std::int8_t { kDesired = 0, kActual = 1 };

// Python's ReactionSettings, field by field (SI units)
struct ReactionConfig {
  Strategy strategy = Strategy::kNone;
  double stiffness = 0.0;  // N/m, translational stiffness after detection
  double distance = 0.0;   // m, d_react of eq. (15)
  double opening_angle = 0.0;  // rad, |gamma| of eq. (20)
  StartFrom start_from = StartFrom::kActual;
  MotionLimits limits;
  double persist_s = 0.0;
  double eps_g_grace_s = 0.0;
  double zero_g_settle_s = 0.0;
  double torque_margin = 0.0;  // share of the motors' torque limit the reaction's acceleration may use
  double return_share = 0.0;   // share of torque_margin for the moves away after a stop (brake back's return, retrace)
  double elbow_opening_angle = 0.0;  // rad
  double elbow_opening_max = 0.0;    // rad
  double rest_speed = 0.0;
  double clearance = 0.0;  // m
  double elbow_opening_step_max = 0.0;      // m, the elbow-opening step's translation at most (Margins)
  double elbow_opening_rotation_max = 0.0;  // rad, its rotation at most (Margins)
  double release_settle_s = 0.0;
  int max_releases = 0;
  // an elbow above the at-rest floor alone (the task ended, nothing detected) is first probed: the
  // platform turns rest_probe_angle (rad) about that chain's coupling joint at rest_probe_speed
  // (rad/s) and rest_probe_acceleration (rad/s^2), and the elbow counts as loaded if its mean opening torque over the turn's second half
  // stays at or above rest_probe_share x the floor (control.planner); angle 0: released at once
  double rest_probe_angle = 0.0;
  double rest_probe_speed = 0.0;
  double rest_probe_acceleration = 0.0;
  double rest_probe_share = 0.0;
  double press_factor = 0.0;       // a reaction never presses harder (control.planner); 0: not watched
  double press_allowance_N = 0.0;  // N
  double press_hold_s = 0.0;       // s: eps_r's growth held at its peak, decaying with this
  // a reaction detected while the robot moves first returns on its line of motion to the detection
  // pose, then plans from rest (control.planner); false: the paper's, planned from the moving state
  bool brake_back = false;
};

// Everything a strategy may use, at the cycle of detection (Python's ReactionContext; the model
// state and the robot are passed beside it)
struct ReactionContext {
  double t = 0.0;
  Vec3 F_hat = Vec3::Zero();      // the estimate that crossed the threshold
  Vec3 task_pose = Vec3::Zero();  // the preplanned task's desired pose at t (line 19's orientation)
  double distance = 0.0;          // m, d_react of eq. (15)
  double opening_angle = 0.0;     // rad, |gamma| of eq. (20)
  bool has_classification = false;  // the classifiers were asked
  Classification classification;
  int chain = 0;         // the chain to open, 1..3 (0: none)
  bool squeeze = false;  // the quasi-static path found chain ``chain``'s elbow loaded
  double elbow_opening_angle = 0.0;  // rad, how far the elbow opening opens q_cl,i
  double clearance = 0.0;            // m, each link face near the elbow moves off the object this far
  Margins margins;                   // the limits a reaction stays inside (the supervisor's)
};

struct ReactionPlan {
  Executed name = Executed::kNone;  // what was executed
  bool zero_g = true;               // true: no target, zero-g
  Vec3 target = Vec3::Zero();       // the reaction's end pose
  PlanNotes notes;
};

// What ``strategy`` does from the measured state ``st`` (kNone: an empty plan named none; never asked)
ReactionPlan plan_reaction(Strategy strategy, const Robot& r, const ModelState& st, const ReactionContext& ctx);
// The elbow opening of ``chain`` from the measured state (zero-g if no step fits the limits)
ReactionPlan elbow_opening_plan(const Robot& r, const ModelState& st, const ReactionContext& ctx, int chain);

// The largest k >= 0 such that the platform accelerations +-k u keep every motor within ``cap``
// (Nm) on top of the bias torques J_xqa^T (c_x + g_x + F_fr,x) (tau = J_xqa^T F, virtual work)
double acceleration_capacity(const ModelState& st, const Vec3& u, double cap);
// ``limits`` with the accelerations lowered to what the motors can give now (margin x torque_limit
// each): the box of the per-axis limits scaled until all its corners are within reach; along
// ``direction`` (the line the reaction moves on; zero: none) an axis keeps what the motors give
// along that line, up to its limit. Every jerk limit scales with its acceleration.
MotionLimits motor_limited(const MotionLimits& limits, const ModelState& st, double torque_limit, double margin,
                           const Vec3& direction);

}  // namespace parasafe
