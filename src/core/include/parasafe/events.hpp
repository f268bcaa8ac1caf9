// What the planner saw and did, for logs and metrics: fixed-size records, formatted into text by
// Python (control/events.py), never in the cycle.
#pragma once

#include <cstdint>
#include <limits>

#include "parasafe/types.hpp"

namespace parasafe {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr int kMaxReleases = 20;  // ReactionSettings.max_releases at most (its declared bound)
// reactions executed, in order ("brake_back->elbow_opening->zero_g->elbow_opening"): the first (with its
// brake back), a correction, and per release its opening, a stop and a zero-g, the last two also once
// more for the first and the correction
constexpr int kMaxHistory = 3 * kMaxReleases + 7;
// notes: per episode (the first reaction, its plan at rest after the brake back, a correction, each
// release) its plan's notes (elbow_opening.hpp's kMaxPlanNotes), what started it, a yield and a
// zero-g, then at most a stop and one zero-g while it runs (planner.cpp checks the bound)
constexpr int kMaxNotes = 14 * (kMaxReleases + 3);
constexpr int kFeatureCount = 29;  // contact.features.FEATURE_NAMES

// what a reaction executed (the names metrics.json prints)
enum class Executed : std::uint8_t {
  kNone = 0,
  kZeroG,
  kRetraction,
  kStructureOpening,
  kRetractionStructureOpening,
  kElbowOpening,
  kHold,
  kBrakeBack,  // back on the line of the motion to the pose of the detection (brake_back)
  kRetrace,  // back along the line the robot came by (the contact no longer shows after the brake back)
};

enum class NoteCode : std::uint8_t {
  kZeroG = 1,                 // zero-g, with why (a = ZeroGReason)
  kNoChainOrientationKept,    // structure opening without a chain; orientation kept
  kNoChainRetraction,         // elbow opening without a chain; retraction instead
  kOpeningHalved,             // elbow opening by a (rad) leaves the limits (i = why): halved
  kNoOpeningInsideLimits,     // no elbow opening inside the limits
  kReleased,                  // chain i's elbow loaded while holding (a Nm, read over kLevers): released
  kYieldsInstead,             // the release yields to the squeeze instead (no elbow opening fits)
  kNoYieldingStep,            // no yielding step inside the limits either
  kPressedHarder,             // the reaction pressed harder (a N seen, b N allowed): stopped
  kCorrected,                 // chain i's elbow loaded while reacting to a collision (a = 0) or to chain a's clamping
  kBrakedBack,                // braked back to the detection pose (a = the seen force, N): the reaction planned from rest
  kRetraces,                  // the contact no longer shows: retraces the path by a (m)
  kProbes,                    // chain i's elbow above the floor (b Nm) at rest: the platform turns a (rad) about C_i
  kProbeLoaded,               // the probe read chain i's elbow at a Nm (>= b): a squeeze, released
  kProbeFree,                 // the probe read chain i's elbow at a Nm (< b): the drives' friction, back to the goal
};

enum class ZeroGReason : std::uint8_t {
  kEpsG = 1,        // eps_g exceeded
  kStrategy,        // the strategy is zero-g (i = the strategy)
  kPersists,        // contact persists after the reaction
  kNoOpening,       // no elbow opening inside the limits
  kStoppedYield,    // stopped after pressing harder: yield
  kNoTrajectory,    // Ruckig found no reaction trajectory (Python raises there): zero-g from the measured pose
};

struct Note {
  double t = 0.0;
  NoteCode code = NoteCode::kZeroG;
  int i = 0;
  double a = 0.0, b = 0.0;
};

struct Classification {
  bool clamping = false;
  int chain = 0;  // 1..3 for a clamping, 0 for none
  double p_clamping = kNaN;
  Vec3 p_chain = Vec3::Constant(kNaN);
};

enum class DetectionPath : std::uint8_t { kNone = 0, kTransient, kQuasiStatic, kAtRest };
enum class Decision : std::uint8_t { kNone = 0, kCollision, kClamping };

struct Events {
  double detection_s = kNaN;
  DetectionPath detection_path = DetectionPath::kNone;
  double reaction_start_s = kNaN;
  Executed history[kMaxHistory] = {};
  int n_history = 0;
  bool classified = false;  // the classifiers were asked
  Classification classification;
  double zero_g_s = kNaN;
  bool has_features = false;
  double features[kFeatureCount] = {};
  bool has_target = false;
  Vec3 target = Vec3::Zero();
  int squeeze_chain = 0;  // the chain the quasi-static path found loaded at the reaction
  Decision decided_as = Decision::kNone;
  int decided_chain = 0;
  int releases = 0;
  double release_s = kNaN;
  // a reaction never presses harder: the first stop, how many, what was seen against what was allowed (N)
  double pressed_harder_s = kNaN;
  int press_stops = 0;
  double pressed_seen_N = kNaN, pressed_allowed_N = kNaN;
  double corrected_s = kNaN;  // the closed loop turned the decision into the clamping of decided_chain
  int rest_probes = 0;       // the probe's turns at rest, and how many found the drives' friction
  int rest_probes_free = 0;
  int history_dropped = 0;
  Note notes[kMaxNotes];
  int n_notes = 0;  // notes beyond kMaxNotes are counted, not kept
  int notes_dropped = 0;

  void add_note(const Note& n) {
    if (n_notes < kMaxNotes)
      notes[n_notes++] = n;
    else
      ++notes_dropped;
  }
  void add_history(Executed e) {
    if (n_history < kMaxHistory)
      history[n_history++] = e;
    else
      ++history_dropped;
  }
};

}  // namespace parasafe
