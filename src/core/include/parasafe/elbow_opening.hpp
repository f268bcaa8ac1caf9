// The elbow opening (docs/clamping.md): the platform step that opens a clamped chain's elbow with
// the whole pose, both links moving away from the object. The step dx is the shortest in the metric
// |dx|_W, W = diag(1, 1, r_p^2) (a rotation measured by how far it moves the coupling joints), that
//
//   opens the elbow:                 g . dx >= dq        (g = d q_cl,i / d x)
//   moves each link's face off it:   -n_k . J_P(k, l) dx >= c    for links k = 1, 2 and l in kLevers
//
// a quadratic programme in 3 variables solved exactly by enumerating active sets (at most three
// constraints bind in 3-D; the optimum is the shortest feasible minimum-norm solution of a subset).
// The step is built in increments of at most kIncrement of opening, each at the pose reached, its
// straight path is checked against the supervisor's limits with room, and a step that leaves them
// is halved, up to kMaxHalvings times.
//
// Bounded work (no heap, no exceptions): at most kMaxHalvings + 1 attempts, each with at most
// 1 + kMaxIncrements linear steps (each one J_qx and at most C(m,1) + C(m,2) + C(m,3) subset
// solves for m constraints: 25 for today's 5) and 1 + kMaxIncrements + kPathSamples inverse
// kinematics (and one J_qx for the first-order opening), then one more inverse kinematics for the
// target: with today's constants at most 7 x 46 = 322 linear steps (8050 subset solves) and
// 7 x 50 + 1 = 351 inverse kinematics.
// OpeningStep::work counts what one call did; OpeningStepper makes the same step one attempt a call.
#pragma once

#include <array>
#include <cstdint>
#include <limits>

#include "parasafe/events.hpp"
#include "parasafe/model.hpp"

namespace parasafe {

constexpr int kPathSamples = 4;  // points checked along the straight path to the target (the target included)
constexpr int kMaxHalvings = 6;  // a step halved this often (1/64 of dq) and still outside the limits: no step
constexpr double kIncrement = 2.0 * (kPi / 180.0);  // rad of opening per linearised increment of the step
// m from the elbow: the stretch of both links where the object may sit. An object of radius r
// touches the links of an elbow with clamping angle q_cl at (r + link radius) / tan(q_cl / 2) from
// it: 5 cm for an 8 mm finger in a 58 deg elbow, 7 cm for a 40 mm hand, 15 cm for a 55 mm one.
constexpr std::array<double, 2> kLevers = {0.05, 0.15};
// Increments of one step at most: ceil(90 deg / kIncrement), the settings' bound on the angle. A
// step whose first-order opening asks for more is refused as too large (Violation::kStepTooLarge)
// and halved like one that leaves the limits.
constexpr int kMaxIncrements = 45;
constexpr int kMaxConstraints = 8;  // rows of one linear step's constraints (5 today; room for bounds)
constexpr int kMaxActive = 3;       // constraints that can bind at once in 3-D

// The limits a reaction must stay inside: the supervisor's trip values (Python's Margins, from
// SupervisorSettings.margins())
struct Margins {
  double type1_min = 0.0;           // |sin qp_i| of every chain
  double type2_min = 0.0;           // normalised type-II measure
  double joint_limit_margin = 0.0;  // rad inside the active joint limits
  double workspace_xy = 0.0;        // m, |x|, |y|
  double workspace_phi = 0.0;       // rad, |phi|
  double chain_distance_min = 0.0;  // m between links of different chains
  // the elbow-opening step's own bounds (ReactionSettings' elbow_opening_step_max and _rotation_max):
  // a step beyond them is cut to them on its straight path
  double step_length_max = std::numeric_limits<double>::infinity();  // m, |(dx, dy)| of the step
  double step_rotation_max = std::numeric_limits<double>::infinity();  // rad, |dphi| of the step
};

// The limits tightened by room for the tracking error of a fast reaction (a target right at a limit
// trips the supervisor when the robot overshoots it): 90 % of the workspace, 3 deg more joint
// margin, 25 % more singularity distance, 1 cm more between chains; the step's bounds as they are.
Margins with_room(const Margins& m);

// What a pose or a step violates (kNone: nothing)
enum class Violation : std::int8_t {
  kNone = 0,
  kWorkspace,
  kNoInverseKinematics,
  kJointLimit,
  kSingularityType1,
  kSingularityType2,
  kSelfCollision,
  kNoStep,         // no step opens the elbow with both links moving off the object
  kStepTooLarge,   // the step asks for more than kMaxIncrements increments
};

// The rows dx >= rhs of one linear step (first the opening, then the faces)
struct StepConstraints {
  Eigen::Matrix<double, kMaxConstraints, 3, Eigen::RowMajor> rows = decltype(rows)::Zero();
  Eigen::Matrix<double, kMaxConstraints, 1> rhs = decltype(rhs)::Zero();
  int size = 0;
  bool add(const Vec3& row, double b);  // false when full
};

// argmin |dx|_W subject to rows dx >= rhs, by active-set enumeration (subsets of at most three rows,
// lexicographic, the shortest feasible minimum-norm solution). False when no subset gives a
// feasible point. ``subsets`` (if given) is incremented by the subsets solved.
bool min_norm_with_inequalities(const StepConstraints& c, const Vec3& w, Vec3& dx, int* subsets = nullptr);

// The constraints of the linearised step at (q, x) for chain 1..3 (kNoInverseKinematics at a type-I
// singularity, or for a lever beyond a link)
Violation opening_constraints(const Robot& r, const Vec9& q, const Vec3& x, int chain, double angle, double clearance,
                              StepConstraints& c);
// dx of the linearised problem at (q, x): kNone, kNoStep (constraints that cannot all be met) or
// kNoInverseKinematics (as opening_constraints)
Violation linear_step(const Robot& r, const Vec9& q, const Vec3& x, int chain, double angle, double clearance,
                      const Vec3& w, Vec3& dx, int* subsets = nullptr);

// kNone when the pose x is inside every limit of ``m`` (the supervisor's measures), else the first
// it violates, in the order: workspace, inverse kinematics, joint limit, type I, type II, chains
Violation within(const Robot& r, const Vec3& x, const Margins& m);

// The notes of one plan for the log (events.hpp's Note: codes and numbers, Python formats them):
// NoteCode::kOpeningHalved with a = the opening asked (rad) and i = the Violation, then
// kNoOpeningInsideLimits; a plan adds kNoChainOrientationKept / kNoChainRetraction. t is the
// plan's time (0 from opening_step).
constexpr int kMaxPlanNotes = kMaxHalvings + 3;
struct PlanNotes {
  std::array<Note, kMaxPlanNotes> items{};
  int size = 0;
  void add(const Note& n) {
    if (size < kMaxPlanNotes) items[size++] = n;
  }
};

struct OpeningWork {
  int attempts = 0;          // followed steps tried (1 + halvings)
  int linear_steps = 0;      // linearised problems solved
  int subsets = 0;           // active sets solved in them
  int inverse_kinematics = 0;
};

struct OpeningStep {
  bool found = false;        // false: no step within the limits opens the elbow
  Vec3 target = Vec3::Zero();  // platform pose
  double opening = 0.0;      // rad, exact q_cl,i(target) - q_cl,i(now)
  double link1_away = 0.0;   // rad, how far link 1 turns away from the object about its base joint (exact)
  int halvings = 0;
  PlanNotes notes;
  OpeningWork work;
};

// The platform pose that opens chain ``chain``'s (1..3) clamping angle by at least ``angle`` (rad >
// 0) from the configuration (q, x), each link's face between the levers moving off the object by
// at least ``clearance`` (m), on a straight path inside ``margins`` with room (with_room), the step
// cut to the margins' step bounds on its straight path (before the path is checked).
OpeningStep opening_step(const Robot& r, const Vec9& q, const Vec3& x, int chain, double angle, double clearance,
                         const Margins& margins);

// The same step in bounded slices, for a cycle that cannot spend the whole step at once: start()
// takes the problem (no solve), each step() makes one attempt (at most 1 + kMaxIncrements linear
// steps and 1 + kMaxIncrements + kPathSamples + 1 inverse kinematics) and returns true once the
// result is final, after at most kMaxHalvings + 1 calls. opening_step is start() and step() until
// done. The robot must outlive the stepper.
class OpeningStepper {
 public:
  void start(const Robot& r, const Vec9& q, const Vec3& x, int chain, double angle, double clearance,
             const Margins& margins);
  bool step();
  bool done() const { return done_; }
  const OpeningStep& result() const { return out_; }

 private:
  const Robot* r_ = nullptr;
  Vec9 q_ = Vec9::Zero();
  Vec3 x_ = Vec3::Zero(), w_ = Vec3::Ones();
  int chain_ = 0;
  double angle_ = 0.0, clearance_ = 0.0, side_ = 0.0;
  Margins m_;
  bool done_ = true;
  OpeningStep out_;
};

}  // namespace parasafe
