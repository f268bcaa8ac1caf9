#include "parasafe/planner.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "parasafe/chain.hpp"
#include "parasafe/features.hpp"
#include "parasafe/line_of_action.hpp"
#include "parasafe/peak_hold.hpp"
#include "parasafe/transitions.hpp"

namespace parasafe {

static_assert(kMaxNotes >= (kMaxReleases + 3) * (kMaxPlanNotes + 3 + 2), "events.hpp's kMaxNotes: every note kept");
static_assert(kMaxHistory >= 3 * (kMaxReleases + 2) + 1, "events.hpp's kMaxHistory: every reaction kept");

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
double sign(double v) { return v > 0.0 ? 1.0 : (v < 0.0 ? -1.0 : (v == 0.0 ? 0.0 : v)); }  // NumPy's np.sign
double dot3(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
}  // namespace

Classification ClassifierRef::classify(const Features& z) const {
  if (fnn != nullptr) return fnn->classify(z);
  if (oracle != nullptr) return oracle->classify();
  return Classification{};
}

Planner::Planner(const Robot& robot, const Trajectory& task, const Vec3& K_task, const ReactionConfig& config,
                 const ClassifierRef& classifier, const Margins& margins, double squeeze_lever_m,
                 double squeeze_distance_m, double squeeze_rest_floor_Nm, double stiffness_blend_s)
    : robot_(&robot),
      config_(config),
      classifier_(classifier),
      margins_(margins),
      squeeze_lever_m_(squeeze_lever_m),
      squeeze_distance_m_(squeeze_distance_m),
      rest_floor_Nm_(squeeze_rest_floor_Nm),
      K_task_(K_task),
      stiffness_(StiffnessScheduleConfig{stiffness_blend_s}, K_task) {
  // the supervisor's limits, which a reaction stays inside, and the elbow-opening step's bounds
  margins_.step_length_max = config.elbow_opening_step_max;
  margins_.step_rotation_max = config.elbow_opening_rotation_max;
  // Events holds the records of at most kMaxReleases releases (the settings' bound; the binding refuses more)
  config_.max_releases = std::min(std::max(config.max_releases, 0), kMaxReleases);
  reset(task);
}

void Planner::reset(const Trajectory& task) {
  stiffness_.reset(K_task_);
  task_ = task;
  traj_ = task;
  mode_ = Mode::kTask;
  events_ = Events();
  out_ = PlannerOutput();
  squeeze_seen_ = squeeze_suspect_ = clamped_ = 0;
  seen_N_ = eps_N_ = eps_held_N_ = t_eps_ = 0.0;
  watching_ = false;
  watch_since_ = watch_ref_N_ = watch_eps_N_ = 0.0;
  stopped_ = false;
  braking_back_ = false;
  decided_chain_ = 0;
  decided_squeeze_ = false;
  probe_chain_ = probe_n_ = 0;
  probe_t0_ = probe_sum_Nm_ = 0.0;
  for (bool& f : probed_free_) f = false;
}

void Planner::desired(double t, Vec3& x_d, Vec3& xd_d, Vec3& xdd_d) const { traj_.at(t, x_d, xd_d, xdd_d); }

bool Planner::at_rest(const ModelState& st) const {
  const double v = config_.rest_speed;
  return std::abs(st.xd[0]) < v && std::abs(st.xd[1]) < v && std::abs(st.xd[2]) < v;
}

const PlannerOutput& Planner::step(double t, const Vec3& F_hat, const Detection& det, const ModelState& st) {
  const ReactionConfig& s = config_;
  Events& ev = events_;
  if (det.detected() && std::isnan(ev.detection_s)) {
    ev.detection_s = t;
    ev.detection_path = det.transient ? DetectionPath::kTransient : DetectionPath::kQuasiStatic;
  }
  seen_N_ = seen(F_hat, det);
  eps_N_ = std::max(det.eps_r[0], det.eps_r[1]);
  // held over the estimator's lag: where the commanded acceleration drops, F^ still carries the
  // model error of the cycles before (ReactionSettings.press_hold_s)
  eps_held_N_ = peak_hold(eps_N_, eps_held_N_, hold_decay(t - t_eps_, s.press_hold_s));
  t_eps_ = t;
  if (reacts(s.strategy)) {
    const Mode from = mode_;
    int chain = 0;
    if (mode_ != Mode::kZeroG && det.gross && reaction_has_acted(t, F_hat, st)) {  // lines 1-3
      mode_ = next_mode(from, Trigger::kGross, enter_zero_g(t, st, ZeroGReason::kEpsG));
    } else if (mode_ == Mode::kTask && det.detected()) {  // lines 4-21
      mode_ = next_mode(from, Trigger::kDetected, react(t, F_hat, st, det));
    } else if (mode_ == Mode::kReaction && (chain = corrected_chain(F_hat, det, st)) != 0) {
      mode_ = next_mode(from, Trigger::kClampingFound, correct(t, F_hat, st, det, chain));
    } else if (mode_ == Mode::kReaction && pressing_harder(t, F_hat, st)) {
      const Outcome o = stop(t, st);
      // a stop whose braking Ruckig cannot plan is zero-g at once (the table's row keeps the reaction)
      mode_ = o == Outcome::kZeroG ? Mode::kZeroG : next_mode(from, Trigger::kPressedHarder, o);
    } else if (mode_ == Mode::kReaction && braking_back_ && t >= traj_.end_time()) {
      braking_back_ = false;
      mode_ = next_mode(from, Trigger::kBrakedBack, plan_at_rest(t, F_hat, st, det));
    } else if (mode_ == Mode::kReaction && stopped_ && at_rest(st)) {
      stopped_ = false;  // braked: yield to what is left (never hold a person pressed)
      mode_ = next_mode(from, Trigger::kStoppedAtRest, enter_zero_g(t, st, ZeroGReason::kStoppedYield));
    } else if ((mode_ == Mode::kTask || mode_ == Mode::kReaction) && t >= traj_.end_time() + s.release_settle_s &&
               ev.releases < s.max_releases && at_rest(st) &&
               ((chain = loaded_chain(det)) != 0 || (chain = above_floor(det, clamped_)) != 0)) {
      // never a trapped hand: holding still (the task or a reaction has ended) with a loaded elbow;
      // the floor alone, after a task, is probed first (the drives' static friction reads as it)
      const bool floor_only = mode_ == Mode::kTask && loaded_chain(det) == 0 && std::isnan(ev.detection_s);
      if (!(floor_only && start_probe(t, st, chain))) mode_ = release_at_rest(from, t, F_hat, st, det, chain);
    } else if (mode_ == Mode::kTask && probe_chain_ != 0) {
      mode_ = end_probe(from, t, F_hat, st, det);
    } else if (mode_ == Mode::kReaction && det.detected() && t >= traj_.end_time() + s.persist_s) {
      mode_ = next_mode(from, Trigger::kContactPersists, enter_zero_g(t, st, ZeroGReason::kPersists));
    } else if (mode_ == Mode::kZeroG && ev.releases < s.max_releases && at_rest(st)) {
      // zero-g at rest after a squeeze: the drives' friction may hold it (control/planner.py): open
      // the elbow last seen loaded once it is at rest
      chain = loaded_chain(det);
      if (chain == 0) chain = squeeze_suspect_;
      if (chain == 0) chain = above_floor(det, clamped_);
      if (chain != 0) {
        squeeze_seen_ = squeeze_suspect_ = 0;
        mode_ = next_mode(from, Trigger::kZeroGLoadedAtRest, release(t, F_hat, st, det, chain));
      }
    }
  }
  if (mode_ != Mode::kTask) probe_chain_ = 0;
  // the chain last seen loaded, until its elbow torque is back below the squeeze's onset level at
  // rest; in zero-g only a reading under power clears it
  if (det.quasi_static) {
    squeeze_seen_ = det.chain;
  } else if (det.transient) {
    const int suspect = suspected_chain(F_hat, st);
    if (suspect != 0) squeeze_suspect_ = suspect;
  } else if (squeeze_seen_ != 0 && mode_ != Mode::kZeroG) {
    // seen free only at rest: while a reaction moves fast the estimate is its dynamics' error
    if (det.squeeze.free[squeeze_seen_ - 1] && at_rest(st)) squeeze_seen_ = 0;
  }
  PlannerOutput& out = out_;
  out.K = stiffness_.at(t);
  if (mode_ == Mode::kZeroG) {
    out.x_d = st.x;
    out.xd_d.setZero();
    out.xdd_d.setZero();
    out.zero_g = true;
    out.settle_s = det.detected() ? 0.0 : s.zero_g_settle_s;
    return out;
  }
  traj_.at(t, out.x_d, out.xd_d, out.xdd_d);  // lines 21 / 23
  out.zero_g = false;
  out.settle_s = 0.0;
  return out;
}

bool Planner::reaction_has_acted(double t, const Vec3& F_hat, const ModelState& st) const {
  const double grace = config_.eps_g_grace_s;
  if (grace <= 0.0) return true;
  const double started = events_.reaction_start_s;
  if (mode_ != Mode::kReaction || std::isnan(started) || t - started < grace) return false;
  const double n = std::hypot(F_hat[0], F_hat[1]);
  return n < 1e-9 || (st.xd[0] * F_hat[0] + st.xd[1] * F_hat[1]) / n >= -config_.rest_speed;
}

double Planner::seen(const Vec3& F_hat, const Detection& det) const {
  const double f = std::hypot(F_hat[0], F_hat[1]);
  return std::max(f, det.squeeze.squeeze_N);
}

bool Planner::pressing_harder(double t, const Vec3& F_hat, const ModelState& st) {
  const ReactionConfig& s = config_;
  if (!watching_ || s.press_factor == 0.0) return false;
  // what the model error adds while the reaction accelerates: eps_r's growth since the start
  const double allowed =
      s.press_factor * watch_ref_N_ + s.press_allowance_N + std::max(eps_held_N_ - watch_eps_N_, 0.0);
  if (t < watch_since_ || seen_N_ <= allowed) return false;
  if (!into_contact(F_hat, st)) return false;
  if (std::isnan(events_.pressed_harder_s)) events_.pressed_harder_s = t;
  events_.pressed_seen_N = seen_N_;
  events_.pressed_allowed_N = allowed;
  return true;
}

bool Planner::into_contact(const Vec3& F_hat, const ModelState& st) const {
  return dot3(st.xd, F_hat) < -config_.rest_speed * config_.press_allowance_N;
}

int Planner::corrected_chain(const Vec3& F_hat, const Detection& det, const ModelState& st) const {
  const Events& ev = events_;
  if (ev.decided_as == Decision::kNone || !std::isnan(ev.corrected_s) || !det.quasi_static || det.chain == 0) return 0;
  if (ev.decided_as == Decision::kClamping && ev.decided_chain == det.chain) return 0;
  return into_contact(F_hat, st) ? det.chain : 0;
}

int Planner::suspected_chain(const Vec3& F_hat, const ModelState& st) const {
  Vec3 tau_a, tau_p, residual;
  chain_hypotheses(st.J_qx, F_hat, tau_a, tau_p, residual);
  const double f = std::hypot(F_hat[0], F_hat[1]);
  int best = -1;
  for (int i = 0; i < kChains; ++i) {
    const double d = f > 0.0 ? std::abs(residual[i]) / f : kInf;
    const double opening = -sign(std::sin(st.q[3 * i + 1])) * tau_p[i];
    if (d <= squeeze_distance_m_ && opening > 0.0) {
      const double o_best = best < 0 ? 0.0 : -sign(std::sin(st.q[3 * best + 1])) * tau_p[best];
      if (best < 0 || opening > o_best) best = i;  // the first of equal maxima (Python's max)
    }
  }
  return best < 0 ? 0 : best + 1;
}

int Planner::above_floor(const Detection& det, int chain) const {
  const SqueezeReading& sq = det.squeeze;
  if (!sq.above_floor.any()) return 0;
  if (mode_ != Mode::kTask) return chain != 0 && sq.above_floor[chain - 1] ? chain : 0;
  int best = -1;  // np.argmax: the first of equal maxima
  double best_torque = -kInf;
  for (int i = 0; i < kChains; ++i) {
    const double v = sq.above_floor[i] && !probed_free_[i] ? sq.opening_torque[i] : -kInf;
    if (v > best_torque) {
      best = i;
      best_torque = v;
    }
  }
  return best + 1;  // 0: every chain above the floor was found free by a probe
}

ReactionContext Planner::context(double t, const Vec3& F_hat, const ModelState& st, const Detection& det,
                                 bool has_classification, const Classification& classification) const {
  (void)st;
  const ReactionConfig& s = config_;
  ReactionContext ctx;
  // a squeeze the quasi-static path found alone names its chain; once the transient path fires the
  // classifiers decide, and a loaded elbow only names the chain of a clamping they found
  const bool loaded = det.quasi_static && det.chain != 0;
  const bool squeeze = loaded && !det.transient;
  int chain;
  if (loaded && (squeeze || (has_classification && classification.clamping)))
    chain = det.chain;
  else
    chain = has_classification ? classification.chain : 0;
  // open the elbow back to where the squeeze began, and the stated angle beyond
  const double closed = chain == 0 ? 0.0 : det.squeeze.closed_since_onset[chain - 1];
  Vec3 v, a;
  ctx.t = t;
  ctx.F_hat = F_hat;
  task_.at(t, ctx.task_pose, v, a);
  ctx.distance = s.distance;
  ctx.opening_angle = s.opening_angle;
  ctx.has_classification = has_classification;
  if (has_classification) ctx.classification = classification;
  ctx.chain = chain;
  ctx.squeeze = squeeze;
  ctx.elbow_opening_angle = std::min(s.elbow_opening_angle + closed, s.elbow_opening_max);
  ctx.clearance = s.clearance;
  ctx.margins = margins_;
  return ctx;
}

void Planner::add_notes(const PlanNotes& notes) {
  for (int k = 0; k < notes.size; ++k) events_.add_note(notes.items[k]);
}

Outcome Planner::enter_zero_g(double t, const ModelState& st, ZeroGReason why, int detail) {
  Events& ev = events_;
  ev.zero_g_s = t;
  if (ev.n_history == 0) ev.reaction_start_s = t;
  ev.add_history(Executed::kZeroG);
  note(t, NoteCode::kZeroG, detail, double(why));
  traj_ = hold(st.x, t);
  braking_back_ = false;
  return Outcome::kZeroG;
}

Outcome Planner::react(double t, const Vec3& F_hat, const ModelState& st, const Detection& det) {
  Events& ev = events_;
  const bool asks = needs_chain(config_.strategy);
  Classification classification;
  bool classified = false;
  if (asks) {  // lines 9-16: the features at detection and the classifiers' answer
    const Features z = contact_features(st, F_hat);
    ev.has_features = true;
    for (int k = 0; k < kFeatureCount; ++k) ev.features[k] = z[k];
    if (classifier_.present()) {
      classification = classifier_.classify(z);
      classified = true;
      ev.classified = true;
      ev.classification = classification;
    }
  }
  const ReactionContext ctx = context(t, F_hat, st, det, classified, classification);
  decided_chain_ = ctx.chain;
  decided_squeeze_ = ctx.squeeze;
  const bool clamping = ctx.squeeze || (classified && classification.clamping);
  if (ctx.squeeze) ev.squeeze_chain = ctx.chain;
  if (clamping) clamped_ = ctx.chain;
  if (asks) {
    ev.decided_as = clamping ? Decision::kClamping : Decision::kCollision;
    ev.decided_chain = clamping ? ctx.chain : 0;
  }
  const ReactionPlan plan = plan_reaction(config_.strategy, *robot_, st, ctx);
  add_notes(plan.notes);
  // moving, every strategy but zero-g brakes back first (a plan with no step now plans again at rest)
  const bool brake = config_.brake_back && !at_rest(st) && config_.strategy != Strategy::kZeroG;
  if (plan.zero_g && !brake) return enter_zero_g(t, st, ZeroGReason::kStrategy, int(config_.strategy));
  // line 5: softer translational stiffness (blended, see StiffnessSchedule)
  Vec3 K = stiffness_.target();
  K[0] = K[1] = config_.stiffness;
  stiffness_.set(K, t);
  ev.reaction_start_s = t;
  ev.n_history = 0;
  Vec3 p0, v0, a0;
  task_.at(t, p0, v0, a0);
  if (brake) {
    ev.add_history(Executed::kBrakeBack);
    return brake_back(t, st, plan, p0, v0, a0);
  }
  ev.add_history(plan.name);
  return start(t, st, plan.target, p0, v0, a0);
}

Outcome Planner::brake_back(double t, const ModelState& st, const ReactionPlan& plan, const Vec3& p0_desired,
                            const Vec3& v0_desired, const Vec3& a0_desired) {
  // on the line of the motion every point's velocity is the path speed times a fixed vector: each
  // contact point's approach only shrinks, then reverses (docs/clamping.md, "The brake back")
  const ReactionConfig& s = config_;
  Vec3 p0, v0, a0;
  start_state(st, p0_desired, v0_desired, a0_desired, p0, v0, a0);
  const MotionLimits limits = motor_limited(s.limits, st, robot_->p.torque_limit, s.torque_margin, v0);
  Trajectory back;
  // no line to brake on: the plan from the moving state
  if (!return_on_line(p0, v0, a0, limits, t, back, s.return_share)) {
    events_.n_history -= 1;
    if (plan.zero_g) return enter_zero_g(t, st, ZeroGReason::kStrategy, int(s.strategy));
    events_.add_history(plan.name);
    return start(t, st, plan.target, p0, v0, a0);
  }
  traj_ = back;
  braking_back_ = true;
  events_.has_target = true;
  events_.target = p0;
  // not watched: the brake back is the stop and the reverse; what it adds is the approach braking
  // cannot stop at once, and a watch would read the braking's model error in the estimate
  watching_ = false;
  stopped_ = false;
  return Outcome::kTrajectory;
}

Outcome Planner::plan_at_rest(double t, const Vec3& F_hat, const ModelState& st, const Detection& det) {
  Events& ev = events_;
  // the contact still shows: an elbow loaded, or a force across a translational threshold
  const bool shows = det.quasi_static || std::abs(F_hat[0]) >= det.eps_r[0] || std::abs(F_hat[1]) >= det.eps_r[1];
  note(t, NoteCode::kBrakedBack, shows ? 1 : 0, seen_N_);
  Vec3 p0, v0, a0;
  traj_.at(t, p0, v0, a0);
  ReactionPlan plan;
  if (shows) {
    // the decision of the detection, the estimate of now (a link-2 collision loads the elbow at
    // rest too: the squeeze path corrects a decision only while the robot moves into the contact)
    ReactionContext ctx = context(t, F_hat, st, det, ev.classified, ev.classification);
    ctx.chain = decided_chain_;
    ctx.squeeze = decided_squeeze_;
    plan = plan_reaction(config_.strategy, *robot_, st, ctx);
    add_notes(plan.notes);
  }
  // a plan along F^ (the retraction, RM + SO's translation) retraces instead: right after the brake
  // F^ is the braking's model error as much as the contact, and at a few N its direction need not
  // take a link off the person; the way back does (docs/clamping.md, "The brake back")
  const bool along_F = plan.name == Executed::kRetraction || plan.name == Executed::kRetractionStructureOpening;
  if (!shows || (!plan.zero_g && along_F)) {  // back out the way the robot came (it was free)
    Vec3 target;
    if (!retrace_target(st, target)) {  // no retrace fits: hold here
      ev.add_history(Executed::kHold);
      traj_ = hold(p0, t);
      return Outcome::kTrajectory;
    }
    ev.add_history(Executed::kRetrace);
    note(t, NoteCode::kRetraces, 0, std::hypot(target[0] - st.x[0], target[1] - st.x[1]));
    // a move away after the stop: the impedance terms get the room (ReactionSettings.return_share)
    return start(t, st, target, p0, Vec3::Zero(), Vec3::Zero(), config_.return_share);
  }
  if (plan.zero_g) return enter_zero_g(t, st, ZeroGReason::kStrategy, int(config_.strategy));
  ev.add_history(plan.name);
  return start(t, st, plan.target, p0, Vec3::Zero(), Vec3::Zero());
}

bool Planner::retrace_target(const ModelState& st, Vec3& target) const {
  // the task's pose the retraction distance (of translation) back along its path from the detection,
  // or its start: the way the robot came, which was free (beyond the start it never went); halved
  // until the straight path from here stays inside the limits with room
  const double t_det = events_.reaction_start_s;
  Vec3 p_det, v, a;
  task_.at(t_det, p_det, v, a);
  double d = config_.distance;
  for (int h = 0; h <= kMaxHalvings; ++h, d *= 0.5) {
    const Vec3 cand = task_back(t_det, p_det, d);
    if (std::hypot(cand[0] - st.x[0], cand[1] - st.x[1]) > 0.0 && path_inside(st.x, cand)) {
      target = cand;
      return true;
    }
  }
  return false;
}

Vec3 Planner::task_back(double t_det, const Vec3& p_det, double d) const {
  Vec3 p, v, a;
  const auto back = [&](double tb) {
    task_.at(tb, p, v, a);
    return std::hypot(p[0] - p_det[0], p[1] - p_det[1]);
  };
  double lo = task_.start_time, hi = t_det;
  if (!(hi > lo) || back(lo) <= d) {
    task_.at(lo, p, v, a);
    return p;
  }
  for (int k = 0; k < 48; ++k) {  // bisection on time: back(lo) > d >= back(hi)
    const double mid = 0.5 * (lo + hi);
    (back(mid) > d ? lo : hi) = mid;
  }
  task_.at(hi, p, v, a);
  return p;
}

bool Planner::path_inside(const Vec3& x, const Vec3& target) const {
  // np.linspace(1, 1 / kPathSamples, kPathSamples): k step + 1, the last exactly 1 / kPathSamples
  const Margins room = with_room(margins_);
  const double stop_s = 1.0 / kPathSamples;
  const double step_s = (stop_s - 1.0) / (kPathSamples - 1);
  for (int k = 0; k < kPathSamples; ++k) {
    const double sk = k == kPathSamples - 1 ? stop_s : k * step_s + 1.0;
    if (within(*robot_, x + sk * (target - x), room) != Violation::kNone) return false;
  }
  return true;
}

Outcome Planner::correct(double t, const Vec3& F_hat, const ModelState& st, const Detection& det, int chain) {
  Events& ev = events_;
  const int was = ev.decided_as == Decision::kCollision ? 0 : ev.decided_chain;
  ev.corrected_s = t;
  ev.decided_as = Decision::kClamping;
  ev.decided_chain = chain;
  ev.squeeze_chain = chain;
  clamped_ = chain;  // the at-rest floor now watches the chain found clamped
  const ReactionContext ctx = context(t, F_hat, st, det, ev.classified, ev.classification);
  const ReactionPlan plan = elbow_opening_plan(*robot_, st, ctx, chain);
  add_notes(plan.notes);
  note(t, NoteCode::kCorrected, chain, double(was));
  if (plan.zero_g) return enter_zero_g(t, st, ZeroGReason::kNoOpening);
  ev.add_history(Executed::kElbowOpening);
  return start(t, st, plan.target, st.x, st.xd, Vec3::Zero());
}

Outcome Planner::stop(double t, const ModelState& st) {
  Events& ev = events_;
  ev.press_stops += 1;
  ev.add_history(Executed::kHold);
  note(t, NoteCode::kPressedHarder, 0, ev.pressed_seen_N, ev.pressed_allowed_N);
  const Vec3 target = st.x;
  const MotionLimits limits =
      motor_limited(config_.limits, st, robot_->p.torque_limit, config_.torque_margin, Vec3::Zero());
  Trajectory braking;
  if (!reaction_trajectory(st.x, st.xd, Vec3::Zero(), target, limits, t, braking))
    return enter_zero_g(t, st, ZeroGReason::kNoTrajectory);
  traj_ = braking;
  ev.has_target = true;
  ev.target = target;
  braking_back_ = false;
  watching_ = false;  // the stop brakes: what it adds is the approach braking explains
  stopped_ = true;
  return Outcome::kTrajectory;
}

Outcome Planner::release(double t, const Vec3& F_hat, const ModelState& st, const Detection& det, int chain) {
  Events& ev = events_;
  ev.releases += 1;
  if (std::isnan(ev.release_s)) ev.release_s = t;
  clamped_ = chain;
  const ReactionContext ctx = context(t, F_hat, st, det, ev.classified, ev.classification);
  const ReactionPlan plan = elbow_opening_plan(*robot_, st, ctx, chain);
  add_notes(plan.notes);
  note(t, NoteCode::kReleased, chain, det.squeeze.opening_torque[chain - 1]);
  Vec3 target = plan.target;
  Executed name = Executed::kElbowOpening;
  bool found = !plan.zero_g;
  if (!found) {
    found = yield_target(ctx, st, target);
    name = Executed::kRetraction;
    note(t, found ? NoteCode::kYieldsInstead : NoteCode::kNoYieldingStep);
  }
  if (!found) {  // zero-g
    if (mode_ != Mode::kZeroG) return enter_zero_g(t, st, ZeroGReason::kNoOpening);
    return Outcome::kZeroG;
  }
  ev.add_history(name);
  if (mode_ == Mode::kReaction) {
    Vec3 p0, v0, a0;
    traj_.at(t, p0, v0, a0);
    return start(t, st, target, p0, v0, a0);
  }
  return start(t, st, target, st.x, Vec3::Zero(), Vec3::Zero());
}

Outcome Planner::start(double t, const ModelState& st, const Vec3& target, const Vec3& p0_desired,
                       const Vec3& v0_desired, const Vec3& a0_desired, double margin_share) {
  const ReactionConfig& s = config_;
  Vec3 p0, v0, a0;
  start_state(st, p0_desired, v0_desired, a0_desired, p0, v0, a0);
  const MotionLimits limits =
      motor_limited(s.limits, st, robot_->p.torque_limit, margin_share * s.torque_margin, target - p0);
  Trajectory reaction;
  if (!reaction_trajectory(p0, v0, a0, target, limits, t, reaction))  // line 21
    return enter_zero_g(t, st, ZeroGReason::kNoTrajectory);
  traj_ = reaction;
  events_.has_target = true;
  events_.target = target;
  braking_back_ = false;
  watch(t, st);
  return Outcome::kTrajectory;
}

void Planner::start_state(const ModelState& st, const Vec3& p0_desired, const Vec3& v0_desired,
                          const Vec3& a0_desired, Vec3& p0, Vec3& v0, Vec3& a0) const {
  // from the desired state (the paper, line 21) or the measured one (start_from)
  const bool desired = config_.start_from == StartFrom::kDesired;
  p0 = desired ? p0_desired : st.x;
  v0 = desired ? v0_desired : st.xd;
  a0 = desired ? a0_desired : Vec3::Zero();
}

void Planner::watch(double t, const ModelState& st) {
  // a reaction never presses harder: watched from its start, or once it has braked an approach
  watching_ = true;
  watch_since_ = t + (at_rest(st) ? 0.0 : config_.eps_g_grace_s);
  watch_ref_N_ = seen_N_;
  watch_eps_N_ = eps_N_;
  stopped_ = false;
}

bool Planner::yield_target(const ReactionContext& ctx, const ModelState& st, Vec3& target) const {
  // the platform gives way along F^ (eq. 15's retraction) by the retraction distance, the orientation
  // held; halved until the straight path stays inside the limits with room (control/planner.py)
  const Vec3& x = st.x;
  double d = config_.distance;
  for (int h = 0; h <= kMaxHalvings; ++h, d *= 0.5) {
    const Vec2 xy = retraction_target(x, ctx.F_hat, d);
    const Vec3 cand(xy[0], xy[1], x[2]);
    const double dx = cand[0] - x[0], dy = cand[1] - x[1];
    if (!(std::sqrt(dx * dx + dy * dy) > 0.0)) continue;
    if (path_inside(x, cand)) {
      target = cand;
      return true;
    }
  }
  return false;
}

Mode Planner::release_at_rest(Mode from, double t, const Vec3& F_hat, const ModelState& st, const Detection& det,
                              int chain) {
  if (std::isnan(events_.detection_s)) {  // a squeeze nothing else detected: found at rest
    events_.detection_s = t;
    events_.detection_path = DetectionPath::kAtRest;
  }
  return next_mode(from, Trigger::kLoadedAtRest, release(t, F_hat, st, det, chain));
}

bool Planner::probe_motion(double t, const Vec3& p0, const Vec3& target, Trajectory& out) const {
  // the reaction's limits with the turn's speed and acceleration: the other drives slide (on the bench
  // 0.04-0.12 rad/s in the turn's middle, above the friction model's 0.02 rad/s smoothing), gently
  // enough for the transient path
  MotionLimits limits = config_.limits;
  limits.velocity[2] = std::min(limits.velocity[2], config_.rest_probe_speed);
  limits.acceleration[2] = std::min(limits.acceleration[2], config_.rest_probe_acceleration);
  return reaction_trajectory(p0, Vec3::Zero(), Vec3::Zero(), target, limits, t, out);
}

bool Planner::start_probe(double t, const ModelState& st, int chain) {
  const double angle = config_.rest_probe_angle;
  if (!(angle > 0.0)) return false;
  // a turn of the platform about chain i's coupling joint leaves chain i's links where they are (a
  // squeeze in its elbow neither grows nor eases) and moves the other two drives: the static
  // friction they hold, which reads as an opening torque at elbow i, becomes the sliding friction
  // the model has; a straight line in (x, y, phi) to the turned pose, within 25 um of the arc
  const Vec2 C = st.chains.C.row(chain - 1).transpose();
  Vec3 p0, v0, a0;
  traj_.at(t, p0, v0, a0);
  for (const double d : {angle, -angle}) {
    const double c = std::cos(d), s = std::sin(d);
    const double rx = p0[0] - C[0], ry = p0[1] - C[1];
    const Vec3 target(C[0] + c * rx - s * ry, C[1] + s * rx + c * ry, p0[2] + d);
    Trajectory turn;
    if (!path_inside(p0, target) || !probe_motion(t, p0, target, turn)) continue;
    traj_ = turn;
    probe_chain_ = chain;
    probe_t0_ = t;
    probe_sum_Nm_ = 0.0;
    probe_n_ = 0;
    note(t, NoteCode::kProbes, chain, d, rest_floor_Nm_);
    events_.rest_probes += 1;
    return true;
  }
  return false;  // no turn fits: released at once
}

Mode Planner::end_probe(Mode from, double t, const Vec3& F_hat, const ModelState& st, const Detection& det) {
  const int i = probe_chain_ - 1;
  // the turn's first half still carries the reading at rest through the estimator's lag
  if (t >= probe_t0_ + 0.5 * (traj_.end_time() - probe_t0_)) {
    probe_sum_Nm_ += det.squeeze.opening_torque[i];
    probe_n_ += 1;
  }
  if (t < traj_.end_time()) return mode_;
  const int chain = probe_chain_;
  probe_chain_ = 0;
  const double mean = probe_n_ > 0 ? probe_sum_Nm_ / probe_n_ : 0.0;
  const double keep = config_.rest_probe_share * rest_floor_Nm_;
  if (mean >= keep) {  // still loaded with the other drives sliding: a squeeze
    note(t, NoteCode::kProbeLoaded, chain, mean, keep);
    return release_at_rest(from, t, F_hat, st, det, chain);
  }
  // the other drives' static friction: back to the task's goal, chain i free for this rest (its
  // links never moved, so nothing can have closed on it since)
  note(t, NoteCode::kProbeFree, chain, mean, keep);
  events_.rest_probes_free += 1;
  probed_free_[i] = true;
  Vec3 p0, v0, a0, goal, vg, ag;
  traj_.at(t, p0, v0, a0);
  task_.at(task_.end_time(), goal, vg, ag);
  Trajectory back;
  traj_ = probe_motion(t, p0, goal, back) ? back : hold(p0, t);
  return mode_;
}

}  // namespace parasafe
