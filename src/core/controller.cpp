#include "parasafe/controller.hpp"

#include <time.h>

#include <chrono>
#include <cmath>
#include <limits>

#include "parasafe/impedance.hpp"

namespace parasafe {

namespace {

Estimator make_estimator(const ControllerConfig& c, const Robot& robot) {
  switch (c.estimator) {
    case EstimatorKind::kKalman:
      return Estimator(MomentumKalman(c.kalman, c.kalman_gains, robot));
    case EstimatorKind::kFusion:
      return Estimator(ImuFusion(c.fusion, c.fusion_gains, robot));
    case EstimatorKind::kMomentum:
    default:
      return Estimator(MomentumObserver(c.momentum));
  }
}

double now_s() {
  using clock = std::chrono::steady_clock;
  return std::chrono::duration<double>(clock::now().time_since_epoch()).count();
}

double thread_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

bool finite(const Vec3& v) { return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]); }

}  // namespace

Controller::Controller(const Robot& robot, const Trajectory& task, const ControllerConfig& config,
                       const ClassifierRef& classifier)
    : robot_(robot),
      c_(config),
      velocity_(config.velocity),
      clock_(config.clock),
      estimator_(make_estimator(config, robot_)),
      detector_(config.detection, config.dt),
      supervisor_(robot_, config.supervisor),
      release_(config.release),
      planner_(robot_, task, config.K, config.reaction, classifier, config.margins, config.squeeze_lever_m,
               config.squeeze_distance_m, config.squeeze_rest_floor_Nm, config.stiffness_blend_s) {
  restart(task);
}

void Controller::restart(const Trajectory& task) {
  velocity_.reset();
  clock_.reset();
  estimator_.reset();
  detector_.reset();
  supervisor_.reset();
  release_.reset();
  planner_.reset(task);
  // field by field: the model's arrays stay as they are (has_model says they are not valid), and
  // the cycle count goes on (the Python side caches the model by it)
  cycle_.has_model = cycle_.model_fresh = cycle_.has_detection = false;
  cycle_.F_hat.setZero();
  cycle_.duration_s = cycle_.max_duration_s = cycle_.max_cpu_s = 0.0;
  cycle_.cpu_overruns = 0;
  Vec3 v, a;
  task.at(task.start_time, cycle_.x_d, v, a);
  release_F_.setZero();
  has_guess_ = false;
  noise_warned_ = false;
  no_model_ = false;
}

Mode Controller::mode() const { return supervisor_.tripped() ? supervisor_.safe_state() : planner_.mode(); }

// The model of this sample; on the first one the forward kinematics is seeded from the passive
// encoders, after that from the previous pose. False when the update failed (st.status says why)
// or gave non-finite dynamics (finite but absurd inputs).
bool Controller::update_model(const Measurement& m, double /*h*/, bool seed_from_passive, ModelState& st) {
  const Vec3& qd_a = velocity_.value();
  Vec3 x0 = x_guess_;
  if (seed_from_passive) {
    Vec9 q_guess = Vec9::Zero();
    for (int i = 0; i < kChains; ++i) {
      q_guess[3 * i] = m.qa[i];
      q_guess[3 * i + 1] = m.qp[i];
    }
    x0 = fk_seed(robot_, q_guess);
  }
  model_update(robot_, m.qa, qd_a, x0, st);
  if (st.status != Status::kOk) return false;
  if (seed_from_passive && (!finite(st.xd) || !st.C.allFinite() || !finite(st.F_fr))) {
    st.status = Status::kNoConvergence;
    return false;
  }
  return true;
}

void Controller::step(const Measurement& m, Command& c) {
  const double t_start = now_s();
  cpu_start_ = thread_cpu_s();  // inside the wall-clock interval: CPU time <= wall time
  const MeasurementCheck check = supervisor_.check_measurement(m, estimator_.uses_imu());
  if (check == MeasurementCheck::kStale && supervisor_.has_last_command()) {
    c = supervisor_.last_command();  // bridge a lost frame with the last command
    return;
  }
  bool have_st = false;
  double h = c_.dt;
  if (check == MeasurementCheck::kNew && !supervisor_.tripped()) {
    // time since the last new sample: 1 ms, or more after lost frames (bridged above)
    h = clock_.elapsed(m.t);
    velocity_.update(m.qa, h);
    if (update_model(m, h, !has_guess_, st_)) {
      have_st = true;
      has_guess_ = true;
      x_guess_ = st_.x;
      supervisor_.check_state(st_, m.t);
    } else {
      supervisor_.check_model(st_, m.t);
    }
  }
  if (supervisor_.tripped() || !have_st) {
    // every safe state acts on the robot as it moves now: each new sample that passed the checks
    // updates the velocity, the model and the estimate (never the trip cycle's)
    const Vec3* release = nullptr;
    if (check == MeasurementCheck::kNew) {
      if (supervisor_.safe_state() == Mode::kSafeBrake)
        release = braking(m, have_st);
      else
        tracking(m, have_st);
      have_st = cycle_.model_fresh;
    }
    c.tau = supervisor_.safe_torque(have_st ? &st_ : nullptr, velocity_.value(), release);
    c.x = have_st ? st_.x : Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
    c.x_d = cycle_.x_d;
    c.F_hat = cycle_.F_hat;
    finish(c, have_st, t_start);
    return;
  }
  const Vec3 F_m_measured = inv3(st_.J_xqa.transpose()) * m.tau;  // J_xqa^-T tau
  const Vec3& F_hat = estimator_.update(st_, F_m_measured, h, m.has_imu ? &m.imu : nullptr, m.t);
  Vec3 x_d, xd_d, xdd_d;
  planner_.desired(m.t, x_d, xd_d, xdd_d);
  // eps_r's motion term is held while the robot follows its task: a reaction is judged with the
  // planner's own allowances (ReactionSettings.press_hold_s, persist_s)
  const Detection& det = detector_.update(F_hat, st_, xd_d, xdd_d, false, planner_.mode() == Mode::kTask, h);
  if (detector_.noise().warned() && !noise_warned_) {  // once, with the numbers the log states
    noise_warned_ = true;
    noise_t_ = m.t;
    noise_sigma_ = detector_.noise().sigma();
    noise_raise_ = detector_.noise().raise();
  }
  const PlannerOutput& out = planner_.step(m.t, F_hat, det, st_);
  const Vec3 F_m = out.zero_g ? zero_g_force(st_, out.settle_s)
                              : impedance_force(st_, out.K, c_.D_xi, out.x_d, out.xd_d, out.xdd_d);
  const Vec3 tau = st_.J_xqa.transpose() * F_m;
  c.tau = supervisor_.check_torque(tau, st_, m.t, velocity_.value());
  cycle_.F_hat = F_hat;
  cycle_.x_d = out.x_d;
  cycle_.detection = det;
  cycle_.has_detection = true;
  c.x = st_.x;
  c.x_d = out.x_d;
  c.F_hat = F_hat;
  finish(c, true, t_start);
}

void Controller::reject(double t, Fault fault, Command& c) {
  const double t_start = now_s();
  cpu_start_ = thread_cpu_s();
  supervisor_.trip(fault, t);
  c.tau = supervisor_.safe_torque(nullptr, velocity_.value(), nullptr);
  c.x = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
  c.x_d = cycle_.x_d;
  c.F_hat = cycle_.F_hat;
  finish(c, false, t_start);
}

// In a safe state, on a new sample that passed the checks: the velocity, the model and the estimate
// follow the robot. have_st: this cycle's model came with the trip in this cycle; else (the cycles
// after it) the sample is differentiated and the model updated here. False when there is no model:
// the safe state then damps the measured motor velocities alone.
bool Controller::tracking(const Measurement& m, bool have_st) {
  double h = c_.dt;
  cycle_.model_fresh = false;
  if (!have_st) {
    h = clock_.elapsed(m.t);
    velocity_.update(m.qa, h);
    bool ok = false;
    if (has_guess_) {
      ok = update_model(m, h, false, st_);
      if (!ok) no_model_ = true;
    }
    if (!ok) return false;
    x_guess_ = st_.x;
  }
  cycle_.model_fresh = true;
  const Vec3 F_m_measured = inv3(st_.J_xqa.transpose()) * m.tau;
  const Vec3& F_hat = estimator_.update(st_, F_m_measured, h, m.has_imu ? &m.imu : nullptr, m.t);
  const Vec3 zero = Vec3::Zero();
  const Detection& det = detector_.update(F_hat, st_, zero, zero, true, false, h);  // a safe state learns no noise
  cycle_.F_hat = F_hat;
  cycle_.detection = det;
  cycle_.has_detection = true;
  last_h_ = h;
  return true;
}

// While braking: tracking, and while the squeeze path finds an elbow loaded the brake adds the
// filtered estimate (brake_release.hpp) so that the robot yields to the squeeze.
const Vec3* Controller::braking(const Measurement& m, bool have_st) {
  if (!tracking(m, have_st)) return nullptr;
  if (!release_.update(cycle_.F_hat, cycle_.detection, st_.xd, last_h_, release_F_)) return nullptr;
  return &release_F_;
}

void Controller::finish(Command& c, bool have_st, double t_start) {
  c.mode = mode();
  c.fault = supervisor_.fault();
  cycle_.model_fresh = have_st;
  if (have_st) {
    cycle_.model = st_;
    cycle_.has_model = true;
  }
  ++cycle_.cycles;
  const double cpu = thread_cpu_s() - cpu_start_;
  cycle_.duration_s = now_s() - t_start;
  if (cycle_.duration_s > cycle_.max_duration_s) cycle_.max_duration_s = cycle_.duration_s;
  if (cpu > cycle_.max_cpu_s) cycle_.max_cpu_s = cpu;
  if (cpu > supervisor_.config().cycle_budget_s) ++cycle_.cpu_overruns;
  supervisor_.check_overrun(cycle_.duration_s, c);
}

}  // namespace parasafe
