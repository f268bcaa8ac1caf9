#include "parasafe/squeeze.hpp"

#include <cmath>
#include <limits>

#include "parasafe/chain.hpp"
#include "parasafe/peak_hold.hpp"

namespace parasafe {

namespace {
constexpr double kDwellTol = 1e-12;  // s: the dwell counts as reached within rounding of the summed h
}

QuasiStaticPath::QuasiStaticPath(const QuasiStaticConfig& config) : c_(config) { reset(); }

double QuasiStaticPath::alpha(double h) const {
  return c_.time_constant_s <= 0.0 ? 1.0 : 1.0 - std::exp(-h / c_.time_constant_s);
}

void QuasiStaticPath::reset() {
  torque_.setZero();
  residual_.setZero();
  force_.setZero();
  loaded_.setConstant(false);
  onset_set_ = false;
  q_cl_onset_.setZero();
  accel_ = 0.0;
  inertia_allow_.setZero();
  held_s_.setZero();
  rest_held_s_.setZero();
  out_ = SqueezeReading();
}

double QuasiStaticPath::threshold() const { return c_.elbow_torque_Nm() + c_.accel_gain_Nm * accel_; }

double QuasiStaticPath::threshold(int i) const {
  const double accel = c_.accel_gain_Nm * accel_;
  return c_.elbow_torque_Nm() + (inertia_allow_[i] > accel ? inertia_allow_[i] : accel);
}

const SqueezeReading& QuasiStaticPath::update(const Vec3& F_hat, const ModelState& st, const Vec3& xdd_d,
                                              double h) {
  if (!c_.enabled) return out_ = SqueezeReading();
  const double acc = std::hypot(xdd_d[0], xdd_d[1]) + c_.rotation_lever_m * std::abs(xdd_d[2]);
  accel_ = peak_hold(acc, accel_, hold_decay(h, c_.accel_hold_s));
  Vec3 tau_a, tau_p, res;
  chain_hypotheses(st.J_qx, c_.inertia_error * (st.M * xdd_d), tau_a, tau_p, res);
  const double a = alpha(h);
  for (int i = 0; i < kChains; ++i) {
    const double allow = std::isfinite(tau_p[i]) ? std::abs(tau_p[i]) : 0.0;
    inertia_allow_[i] = peak_hold(allow, inertia_allow_[i], 1.0 - a);  // forgotten as the low-pass forgets the error
  }
  return step(F_hat, st, h);
}

const SqueezeReading& QuasiStaticPath::update(const Vec3& F_hat, const ModelState& st, double h) {
  if (!c_.enabled) return out_ = SqueezeReading();
  return step(F_hat, st, h);
}

const SqueezeReading& QuasiStaticPath::step(const Vec3& F, const ModelState& st, double h) {
  Vec3 tau_a, tau_p, res;
  chain_hypotheses(st.J_qx, F, tau_a, tau_p, res);
  const double a = alpha(h);
  force_[0] = force_[0] + a * (F[0] - force_[0]);
  force_[1] = force_[1] + a * (F[1] - force_[1]);
  const double by_distance = c_.max_distance_m * std::hypot(force_[0], force_[1]);
  const double allowed = by_distance > c_.residual_floor_Nm ? by_distance : c_.residual_floor_Nm;
  const double rest_allowed = c_.rest_distance_m * std::hypot(force_[0], force_[1]);
  const double rest_floor = c_.rest_torque_Nm();
  const double onset = c_.onset_fraction * c_.elbow_torque_Nm();
  if (!onset_set_) {
    for (int i = 0; i < kChains; ++i) q_cl_onset_[i] = kPi - st.q[3 * i + 1];
    onset_set_ = true;
  }
  SqueezeReading& r = out_;
  r = SqueezeReading();
  int best = -1;
  double best_torque = -std::numeric_limits<double>::infinity();
  for (int i = 0; i < kChains; ++i) {
    const double tp = tau_p[i], ri = res[i];
    if (!(std::isfinite(tp) && std::isfinite(ri))) {  // type-I singularity: says nothing
      torque_[i] = 0.0;
      residual_[i] = std::numeric_limits<double>::infinity();
      loaded_[i] = false;
      held_s_[i] = 0.0;
      rest_held_s_[i] = 0.0;
      continue;
    }
    const double qp = st.q[3 * i + 1];
    const double opening = -std::copysign(1.0, std::sin(qp)) * tp;
    torque_[i] += a * (opening - torque_[i]);
    residual_[i] += a * (ri - residual_[i]);
    r.consistent[i] = std::abs(residual_[i]) <= allowed;
    r.rest_near[i] = std::abs(residual_[i]) <= rest_allowed;
    const bool over = r.rest_near[i] && torque_[i] >= rest_floor;
    rest_held_s_[i] = over ? rest_held_s_[i] + h : 0.0;
    r.above_floor[i] = over && rest_held_s_[i] >= c_.rest_dwell_s - kDwellTol;
    // the clamping angle when the squeeze began: how far the elbow has closed on the object since
    const double q_cl = kPi - qp;
    r.free[i] = !(torque_[i] > onset);
    if (r.free[i]) q_cl_onset_[i] = q_cl;
    const double closed = q_cl_onset_[i] - q_cl;
    r.closed_since_onset[i] = 0.0 > closed ? 0.0 : closed;  // Python's max(closed, 0.0)
    const double on = threshold(i);
    const double level = loaded_[i] ? c_.release_fraction * on : on;
    const bool condition = r.consistent[i] && torque_[i] >= level;
    held_s_[i] = condition ? held_s_[i] + h : 0.0;
    loaded_[i] = condition && (loaded_[i] || held_s_[i] >= c_.dwell_s - kDwellTol);
    if (loaded_[i] && torque_[i] > best_torque) {
      best = i;
      best_torque = torque_[i];
    }
  }
  r.opening_torque = torque_;
  r.residual = residual_;
  if (best >= 0) {
    r.loaded = true;
    r.chain = best + 1;
    r.squeeze_N = best_torque / c_.lever_m;
  }
  return r;
}

}  // namespace parasafe
