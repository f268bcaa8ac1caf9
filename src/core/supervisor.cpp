#include "parasafe/supervisor.hpp"

#include "parasafe/impedance.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace parasafe {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

bool finite(const Vec3& v) { return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]); }

double max_abs(const Vec3& v) {
  double m = std::abs(v[0]);
  for (int j = 1; j < 3; ++j) m = std::abs(v[j]) > m ? std::abs(v[j]) : m;
  return m;
}

// np.min: NaN when any element is NaN
double nan_min(const Vec3& v) {
  if (std::isnan(v[0]) || std::isnan(v[1]) || std::isnan(v[2])) return kNaN;
  return std::min(v[0], std::min(v[1], v[2]));
}

Trip trip_of(Fault f, double t) {
  Trip d;
  d.fault = f;
  d.t = t;
  return d;
}

Trip measurement_trip(Fault f, const Measurement& m) {
  Trip d = trip_of(f, m.t);
  d.qa = m.qa;
  d.qp = m.qp;
  d.tau = m.tau;
  return d;
}

}  // namespace

Mode safe_state_of(Fault f) {
  switch (f) {
    case Fault::kNone:
      return Mode::kTask;
    case Fault::kMeasurementNonfinite:
    case Fault::kMeasurementRange:
    case Fault::kEncoderJump:
    case Fault::kStaleMeasurement:
      return Mode::kSafeTorqueOff;  // the sensors cannot be trusted: a brake would act on garbage
    case Fault::kTorqueLimit:
    case Fault::kTorqueNonfinite:
    case Fault::kOverrun:
      return Mode::kSafeZeroG;
    case Fault::kFkFailed:
    case Fault::kSingularity:
    case Fault::kSingularityType1:
    case Fault::kSingularityType2:
    case Fault::kJointLimit:
    case Fault::kWorkspaceLimit:
    case Fault::kSelfCollision:
    case Fault::kImuMissing:
    case Fault::kImuInvalid:
    case Fault::kImuNonfinite:
    case Fault::kImuStale:
      return Mode::kSafeBrake;  // zero-g would coast on into the limit; an IMU fault blinds the estimator only
  }
  return Mode::kSafeTorqueOff;
}

Supervisor::Supervisor(const Robot& robot, const SupervisorConfig& config) : robot_(&robot), c_(config) { reset(); }

void Supervisor::reset() {
  trip_ = Trip();
  overruns_ = 0;
  stale_ = 0;
  has_last_seq_ = false;
  last_seq_ = 0;
  has_last_qa_ = false;
  last_qa_.setZero();
  has_imu_t_ = false;
  imu_t_ = 0.0;
  has_last_command_ = false;
  last_command_ = Command();
}

Fault Supervisor::trip(const Trip& detail) {
  if (trip_.fault == Fault::kNone) trip_ = detail;
  return trip_.fault;
}

Fault Supervisor::trip(Fault f, double t) { return trip(trip_of(f, t)); }

MeasurementCheck Supervisor::check_measurement(const Measurement& m, bool imu_required) {
  const double t = m.t;
  if (has_last_seq_ && m.seq == last_seq_) {
    ++stale_;
    if (stale_ > c_.max_stale_cycles) {
      Trip d = trip_of(Fault::kStaleMeasurement, t);
      d.value = stale_;
      d.limit = c_.max_stale_cycles;
      trip(d);
      return MeasurementCheck::kFault;
    }
    return MeasurementCheck::kStale;
  }
  stale_ = 0;
  has_last_seq_ = true;
  last_seq_ = m.seq;
  if (!(std::isfinite(t) && finite(m.qa) && finite(m.qp) && finite(m.tau))) {
    trip(measurement_trip(Fault::kMeasurementNonfinite, m));
    return MeasurementCheck::kFault;
  }
  const double angle = std::max(max_abs(m.qa), max_abs(m.qp));
  const double tau_max = c_.torque_readback_factor * robot_->p.torque_limit;
  if (angle > kPi || max_abs(m.tau) > tau_max) {
    Trip d = measurement_trip(Fault::kMeasurementRange, m);
    d.limit = tau_max;
    trip(d);
    return MeasurementCheck::kFault;
  }
  if (has_last_qa_) {
    const double jump = max_abs(m.qa - last_qa_);
    if (jump > c_.encoder_jump) {
      Trip d = trip_of(Fault::kEncoderJump, t);
      d.value = jump;
      d.limit = c_.encoder_jump;
      d.qa = m.qa;
      trip(d);
      return MeasurementCheck::kFault;
    }
  }
  has_last_qa_ = true;
  last_qa_ = m.qa;
  if (imu_required) return check_imu(m, t) == Fault::kNone ? MeasurementCheck::kNew : MeasurementCheck::kFault;
  return MeasurementCheck::kNew;
}

Fault Supervisor::check_imu(const Measurement& m, double t) {
  if (!m.has_imu) {
    if (!has_imu_t_) {
      has_imu_t_ = true;
      imu_t_ = t;
    }
    const double age = t - imu_t_;
    if (age <= c_.imu_max_age_s) return Fault::kNone;
    Trip d = trip_of(Fault::kImuMissing, t);
    d.value = age;
    d.limit = c_.imu_max_age_s;
    return trip(d);
  }
  const ImuSample& imu = m.imu;
  if (!(std::isfinite(imu.t) && finite(imu.acc) && finite(imu.gyro))) {
    Trip d = trip_of(Fault::kImuNonfinite, t);
    d.imu = imu;
    return trip(d);
  }
  const double age = t - imu.t;
  imu_t_ = has_imu_t_ ? std::max(imu_t_, imu.t) : imu.t;
  has_imu_t_ = true;
  if (age > c_.imu_max_age_s) {
    Trip d = trip_of(Fault::kImuStale, t);
    d.value = age;
    d.limit = c_.imu_max_age_s;
    d.imu = imu;
    return trip(d);
  }
  return Fault::kNone;
}

bool Supervisor::check_model(const ModelState& st, double t) {
  if (st.status == Status::kOk) return false;
  const bool singular = st.status == Status::kSingular1 || st.status == Status::kSingular2;
  Trip d = trip_of(singular ? Fault::kSingularity : Fault::kFkFailed, t);
  d.status = st.status;
  d.value = st.status == Status::kSingular1 ? st.type1_min : st.type2;
  d.qa = st.qa;
  for (int i = 0; i < kChains; ++i) d.qp[i] = st.q[3 * i + 1];
  d.x = st.x;
  d.fk_step = st.fk_step;
  trip(d);
  return true;
}

Fault Supervisor::state_violation(const ModelState& st, Trip& d) const {
  const SupervisorConfig& s = c_;
  const double type1 = nan_min(st.type1);
  if (type1 < s.type1_min) {
    d.fault = Fault::kSingularityType1;
    d.value = type1;
    d.limit = s.type1_min;
    return d.fault;
  }
  if (st.type2 < s.type2_min) {
    d.fault = Fault::kSingularityType2;
    d.value = st.type2;
    d.limit = s.type2_min;
    return d.fault;
  }
  const double lo = robot_->p.qa_min + s.joint_limit_margin, hi = robot_->p.qa_max - s.joint_limit_margin;
  for (int i = 0; i < kChains; ++i)
    if (st.qa[i] < lo || st.qa[i] > hi) {
      d.fault = Fault::kJointLimit;
      d.qa = st.qa;
      return d.fault;
    }
  if (std::abs(st.x[0]) > s.workspace_xy || std::abs(st.x[1]) > s.workspace_xy || std::abs(st.x[2]) > s.workspace_phi) {
    d.fault = Fault::kWorkspaceLimit;
    d.x = st.x;
    d.x_limit = Vec3(s.workspace_xy, s.workspace_xy, s.workspace_phi);
    return d.fault;
  }
  const double dist = min_chain_distance(*robot_, st.chains);
  if (dist < s.chain_distance_min) {
    d.fault = Fault::kSelfCollision;
    d.value = dist;
    d.limit = s.chain_distance_min;
    return d.fault;
  }
  return Fault::kNone;
}

Fault Supervisor::check_state(const ModelState& st, double t) {
  Trip d = trip_of(Fault::kNone, t);
  if (state_violation(st, d) == Fault::kNone) return Fault::kNone;
  return trip(d);
}

Vec3 Supervisor::check_torque(const Vec3& tau, const ModelState& st, double t, const Vec3& qd_a) {
  const double lim = robot_->p.torque_limit;
  if (!finite(tau)) {
    Trip d = trip_of(Fault::kTorqueNonfinite, t);
    d.tau = tau;
    trip(d);
  } else if (max_abs(tau) > lim) {
    Trip d = trip_of(Fault::kTorqueLimit, t);
    d.tau = tau;
    d.limit = lim;
    trip(d);
  }
  if (tripped()) return safe_torque(&st, qd_a, nullptr);
  return tau;
}

void Supervisor::check_overrun(double duration_s, const Command& cmd) {
  last_command_ = cmd;
  has_last_command_ = true;
  if (duration_s > c_.cycle_budget_s) {
    ++overruns_;
    if (c_.overrun == OverrunPolicy::kTrip) {
      Trip d = trip_of(Fault::kOverrun, kNaN);
      d.value = duration_s;
      d.limit = c_.cycle_budget_s;
      trip(d);
    }
  }
}

Vec3 Supervisor::toward_inside(const Vec3& x, const Vec3& F) const {
  const Vec3 limit(c_.workspace_xy, c_.workspace_xy, c_.workspace_phi);
  const Vec3 band(c_.wall_band_xy, c_.wall_band_xy, c_.wall_band_phi);
  Vec3 out = F;
  for (int j = 0; j < 3; ++j) {
    const double depth = std::max(band[j] - (limit[j] - std::abs(x[j])), 0.0);
    const double sign = x[j] < 0.0 ? -1.0 : 1.0;
    if (depth > 0.0 && F[j] * sign > 0.0) out[j] = 0.0;
  }
  return out;
}

void Supervisor::wall(const ModelState& st, const Vec3& qd_a, Vec3& F, Vec3& tau) const {
  const Vec3 limit(c_.workspace_xy, c_.workspace_xy, c_.workspace_phi);
  const Vec3 band(c_.wall_band_xy, c_.wall_band_xy, c_.wall_band_phi);
  for (int j = 0; j < 3; ++j) {
    const double depth = std::max(band[j] - (limit[j] - std::abs(st.x[j])), 0.0);
    const double sign = st.x[j] < 0.0 ? -1.0 : 1.0;
    const double K = c_.wall_stiffness[j];
    const bool outward = depth > 0.0 && st.xd[j] * sign > 0.0;
    F[j] = -K * depth * sign - (outward ? 2.0 * std::sqrt(K * st.M(j, j)) : 0.0) * st.xd[j];
  }
  const double lo = robot_->p.qa_min + c_.joint_limit_margin + c_.wall_band_joint;
  const double hi = robot_->p.qa_max - c_.joint_limit_margin - c_.wall_band_joint;
  for (int i = 0; i < kChains; ++i) {
    const double qa = st.qa[i], qd = qd_a[i];
    double t = c_.wall_joint_stiffness * (std::max(lo - qa, 0.0) - std::max(qa - hi, 0.0));
    if ((qa < lo && qd < 0.0) || (qa > hi && qd > 0.0)) t -= c_.brake_damping * qd;
    tau[i] = t;
  }
}

Vec3 Supervisor::safe_torque(const ModelState* st, const Vec3& qd_a, const Vec3* release) const {
  const double lim = robot_->p.torque_limit;
  const Mode mode = safe_state();
  Vec3 tau = Vec3::Zero();
  if (mode != Mode::kSafeZeroG && mode != Mode::kSafeBrake) return tau;
  // the model, where its gravity and Jacobian can be used
  const ModelState* model = (st != nullptr && finite(st->g) && st->J_xqa.allFinite()) ? st : nullptr;
  const bool qd_ok = finite(qd_a);
  if (model == nullptr) {  // no model: damp the measured motor velocities alone
    if (qd_ok) tau = -c_.brake_damping * qd_a;
  } else {
    Vec3 F = mode == Mode::kSafeZeroG ? zero_g_force(*model, c_.zero_g_damping_s) : model->g;
    bool releasing = false;
    if (mode == Mode::kSafeBrake && release != nullptr && finite(*release)) {
      releasing = true;
      F = F + toward_inside(model->x, release->cwiseMax(-c_.release_max).cwiseMin(c_.release_max));
    }
    Vec3 F_wall, tau_wall;
    wall(*model, qd_ok ? qd_a : Vec3::Zero().eval(), F_wall, tau_wall);
    tau = model->J_xqa.transpose() * (F + F_wall) + tau_wall;
    if (mode == Mode::kSafeBrake && qd_ok) tau = tau - (releasing ? c_.release_damping : c_.brake_damping) * qd_a;
  }
  for (int j = 0; j < 3; ++j) {
    const double v = std::isfinite(tau[j]) ? tau[j] : 0.0;
    tau[j] = v < -lim ? -lim : (v > lim ? lim : v);
  }
  return tau;
}

}  // namespace parasafe
