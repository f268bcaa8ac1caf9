#include "parasafe/transitions.hpp"

namespace parasafe {

namespace {
constexpr Mode T = Mode::kTask, R = Mode::kReaction, Z = Mode::kZeroG;
constexpr Mode SZ = Mode::kSafeZeroG, SB = Mode::kSafeBrake, SO = Mode::kSafeTorqueOff;
}  // namespace

const Transition kTransitions[] = {
    // Algorithm 1 (control/planner.py), in the order its triggers are tried
    {T, Trigger::kGross, Action::kZeroG, Outcome::kAny, Z},
    {T, Trigger::kDetected, Action::kReact, Outcome::kTrajectory, R},
    {T, Trigger::kDetected, Action::kReact, Outcome::kZeroG, Z},
    {T, Trigger::kLoadedAtRest, Action::kRelease, Outcome::kTrajectory, R},
    {T, Trigger::kLoadedAtRest, Action::kRelease, Outcome::kZeroG, Z},
    {R, Trigger::kGross, Action::kZeroG, Outcome::kAny, Z},
    {R, Trigger::kClampingFound, Action::kRelease, Outcome::kTrajectory, R},
    {R, Trigger::kClampingFound, Action::kRelease, Outcome::kZeroG, Z},
    {R, Trigger::kPressedHarder, Action::kStop, Outcome::kAny, R},
    {R, Trigger::kBrakedBack, Action::kPlanAtRest, Outcome::kTrajectory, R},
    {R, Trigger::kBrakedBack, Action::kPlanAtRest, Outcome::kZeroG, Z},
    {R, Trigger::kStoppedAtRest, Action::kZeroG, Outcome::kAny, Z},
    {R, Trigger::kLoadedAtRest, Action::kRelease, Outcome::kTrajectory, R},
    {R, Trigger::kLoadedAtRest, Action::kRelease, Outcome::kZeroG, Z},
    {R, Trigger::kContactPersists, Action::kZeroG, Outcome::kAny, Z},
    {Z, Trigger::kZeroGLoadedAtRest, Action::kRelease, Outcome::kTrajectory, R},
    {Z, Trigger::kZeroGLoadedAtRest, Action::kRelease, Outcome::kZeroG, Z},
    // the supervisor (control/controller.py): a trip latches a safe state; Controller.reset() leaves it
    {T, Trigger::kSensorFault, Action::kTrip, Outcome::kAny, SO},
    {T, Trigger::kLimitFault, Action::kTrip, Outcome::kAny, SB},
    {T, Trigger::kTorqueFault, Action::kTrip, Outcome::kAny, SZ},
    {R, Trigger::kSensorFault, Action::kTrip, Outcome::kAny, SO},
    {R, Trigger::kLimitFault, Action::kTrip, Outcome::kAny, SB},
    {R, Trigger::kTorqueFault, Action::kTrip, Outcome::kAny, SZ},
    {Z, Trigger::kSensorFault, Action::kTrip, Outcome::kAny, SO},
    {Z, Trigger::kLimitFault, Action::kTrip, Outcome::kAny, SB},
    {Z, Trigger::kTorqueFault, Action::kTrip, Outcome::kAny, SZ},
    {SZ, Trigger::kResetAtRest, Action::kReset, Outcome::kAny, T},
    {SB, Trigger::kResetAtRest, Action::kReset, Outcome::kAny, T},
    {SO, Trigger::kResetAtRest, Action::kReset, Outcome::kAny, T},
};
const std::size_t kTransitionCount = sizeof(kTransitions) / sizeof(kTransitions[0]);

Mode next_mode(Mode from, Trigger trigger, Outcome outcome) {
  for (std::size_t i = 0; i < kTransitionCount; ++i) {
    const Transition& tr = kTransitions[i];
    if (tr.from == from && tr.trigger == trigger && (tr.outcome == Outcome::kAny || tr.outcome == outcome))
      return tr.to;
  }
  return from;
}

const char* trigger_name(Trigger t) {
  switch (t) {
    case Trigger::kGross: return "gross";
    case Trigger::kDetected: return "detected";
    case Trigger::kClampingFound: return "clamping_found";
    case Trigger::kPressedHarder: return "pressed_harder";
    case Trigger::kBrakedBack: return "braked_back";
    case Trigger::kStoppedAtRest: return "stopped_at_rest";
    case Trigger::kLoadedAtRest: return "loaded_at_rest";
    case Trigger::kContactPersists: return "contact_persists";
    case Trigger::kZeroGLoadedAtRest: return "zero_g_loaded_at_rest";
    case Trigger::kSensorFault: return "sensor_fault";
    case Trigger::kLimitFault: return "limit_fault";
    case Trigger::kTorqueFault: return "torque_fault";
    case Trigger::kResetAtRest: return "reset_at_rest";
    case Trigger::kCount: break;
  }
  return "?";
}

const char* trigger_doc(Trigger t) {
  switch (t) {
    case Trigger::kGross:
      return "any |F^_j| >= eps_g,j, once the reaction has run eps_g_grace_s and stopped moving into the contact "
             "(Algorithm 1, lines 1-3)";
    case Trigger::kDetected: return "a detection: any |F^_j| >= eps_r,j, or an elbow loaded on the squeeze path (lines 4-21)";
    case Trigger::kClampingFound:
      return "a reaction decided as a collision (or another chain's clamping) while the squeeze path finds an elbow "
             "loaded and the robot moves into the contact (the closed loop corrects the classifiers; once)";
    case Trigger::kPressedHarder:
      return "what the estimate shows of the force on the person (|f^|, a loaded elbow's squeeze) beyond press_factor "
             "x its value at the reaction's start + press_allowance_N + eps_r's growth since, while the robot moves "
             "into the contact, once the reaction has braked an approach (eps_g_grace_s)";
    case Trigger::kBrakedBack:
      return "the reaction's first part, on the line of the motion back to the pose of the detection (brake_back), "
             "has ended";
    case Trigger::kStoppedAtRest: return "the stop of a reaction that pressed harder has brought the robot below rest_speed";
    case Trigger::kLoadedAtRest:
      return "release_settle_s after the task's or the reaction's end, at rest, an elbow loaded (or last seen "
             "loaded) or above the at-rest floor (rest_squeeze_N) for rest_dwell_s, fewer than max_releases releases";
    case Trigger::kContactPersists: return "a contact still detected persist_s after the reaction's end";
    case Trigger::kZeroGLoadedAtRest:
      return "at rest in zero-g with an elbow loaded or suspected of a squeeze, fewer than max_releases releases";
    case Trigger::kSensorFault: return "a measurement not finite, out of range, jumping or stale";
    case Trigger::kLimitFault:
      return "forward kinematics failed, a singularity, a joint or workspace limit, chains too close, the IMU "
             "missing, invalid or stale";
    case Trigger::kTorqueFault: return "a torque beyond the motor limit or not finite, an overrun (overrun = trip)";
    case Trigger::kResetAtRest: return "reset() with the robot at rest";
    case Trigger::kCount: break;
  }
  return "?";
}

const char* action_name(Action a) {
  switch (a) {
    case Action::kZeroG: return "zero_g";
    case Action::kReact: return "react";
    case Action::kRelease: return "release";
    case Action::kStop: return "stop";
    case Action::kPlanAtRest: return "plan_at_rest";
    case Action::kTrip: return "trip";
    case Action::kReset: return "reset";
    case Action::kCount: break;
  }
  return "?";
}

const char* action_doc(Action a) {
  switch (a) {
    case Action::kZeroG: return "F_m = g_x, x_d = x (settling with M_x / zero_g_settle_s once no contact is detected)";
    case Action::kReact:
      return "ask the classifiers, let the strategy plan the reaction's target, soften K_t, follow a jerk-limited "
             "trajectory to it (brake_back, the robot moving: first back on the line of its motion to the pose of "
             "the detection)";
    case Action::kRelease: return "open the loaded chain's elbow with the whole platform pose";
    case Action::kStop: return "brake from the measured state to rest where it is (hold), then yield in zero-g";
    case Action::kPlanAtRest:
      return "while the contact still shows (an elbow loaded, or |F^_x| or |F^_y| >= eps_r), the strategy plans "
             "the reaction from rest with the estimate then and the detection's decision; else, or where that plan "
             "moves along F^ (the retraction), retrace the task's path by the retraction distance (or hold where no "
             "retrace fits)";
    case Action::kTrip: return "latch the fault; the safe state's torque from now on";
    case Action::kReset: return "re-initialise the estimator, the planner and the pose guess; follow the new task";
    case Action::kCount: break;
  }
  return "?";
}

const char* outcome_name(Outcome o) {
  switch (o) {
    case Outcome::kAny: return "";
    case Outcome::kTrajectory: return "a trajectory";
    case Outcome::kZeroG: return "zero-g";
  }
  return "?";
}

const char* mode_name(Mode m) {
  switch (m) {
    case Mode::kTask: return "task";
    case Mode::kReaction: return "reaction";
    case Mode::kZeroG: return "zero_g";
    case Mode::kSafeZeroG: return "safe_zero_g";
    case Mode::kSafeBrake: return "safe_brake";
    case Mode::kSafeTorqueOff: return "safe_torque_off";
  }
  return "?";
}

}  // namespace parasafe
