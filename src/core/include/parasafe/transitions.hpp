// The controller's state machine as one table: state, trigger (an event and its guard), action,
// outcome of the action, next state. The Python planner and controller implement it today
// (control/planner.py, control/controller.py), the compiled cycle will run it, and
// docs/controller_api.md prints it, as a table and as a diagram, from the same rows
// (scripts/transition_doc.py). Rows of one state are tried in table order; the first whose trigger
// holds fires; its action's outcome picks the row's next state.
#pragma once

#include <cstddef>
#include <cstdint>

#include "parasafe/io.hpp"

namespace parasafe {

enum class Trigger : std::uint8_t {
  kGross,             // |F^_j| >= eps_g,j once the reaction has acted (Algorithm 1, lines 1-3)
  kDetected,          // a detection, transient or quasi-static (lines 4-21)
  kClampingFound,     // a reaction decided otherwise finds an elbow loaded while moving into the contact
  kPressedHarder,     // the reaction presses harder than its start and braking explain
  kBrakedBack,        // the brake back to the detection pose has ended
  kStoppedAtRest,     // the stop of a reaction that pressed harder has brought the robot to rest
  kLoadedAtRest,      // an elbow loaded while holding still after the task or the reaction
  kContactPersists,   // still detected persist_s after the reaction trajectory's end
  kZeroGLoadedAtRest, // zero-g at rest with an elbow loaded, or suspected of a squeeze
  kSensorFault,       // the supervisor: the sensors cannot be trusted
  kLimitFault,        // the supervisor: a singularity, a joint or workspace limit, a collision of chains, the IMU
  kTorqueFault,       // the supervisor: a torque beyond the limit or not finite, an overrun
  kResetAtRest,       // reset() while the robot is at rest
  kCount,
};

enum class Action : std::uint8_t {
  kZeroG,    // F_m = g_x, x_d = x (line 2)
  kReact,    // classify, plan the reaction of the strategy, soften K_t (lines 5-21)
  kRelease,  // open the loaded elbow (never a trapped hand)
  kStop,     // brake from the measured state to rest (a reaction never presses harder)
  kPlanAtRest,  // the strategy plans the reaction from rest, with the estimate then
  kTrip,     // latch the fault, apply the safe state's torque
  kReset,    // re-initialise estimator, planner and pose guess; follow the new task
  kCount,
};

enum class Outcome : std::uint8_t {
  kAny,
  kTrajectory,  // the action planned a trajectory to follow
  kZeroG,       // the action ends in zero-g (a strategy or no step inside the limits)
};

struct Transition {
  Mode from;
  Trigger trigger;
  Action action;
  Outcome outcome;
  Mode to;
};

extern const Transition kTransitions[];
extern const std::size_t kTransitionCount;

const char* trigger_name(Trigger t);
const char* trigger_doc(Trigger t);
const char* action_name(Action a);
const char* action_doc(Action a);
const char* outcome_name(Outcome o);
const char* mode_name(Mode m);

// The next state after ``action`` of ``trigger`` from ``from`` ended in ``outcome``; ``from`` itself
// when no row says otherwise.
Mode next_mode(Mode from, Trigger trigger, Outcome outcome);

}  // namespace parasafe
