#include "parasafe/fusion.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

#include "parasafe/integrator_chain.hpp"

namespace parasafe {

namespace {
// s: time stamps within this are the same instant (the bus clock's rounding)
constexpr double kStampTol = 1e-9;

// The state transition (p, v, a, offset) over h s: three integrators, the offset held.
Mat4 transition(double h) {
  Mat4 A = Mat4::Identity();
  Eigen::Matrix3d chain;
  fill_integrator_chain(h, chain);
  A.topLeftCorner<3, 3>() = chain;
  return A;
}
}  // namespace

ImuFusion::ImuFusion(const FusionConfig& config, const FusionGains& gains, const Robot& robot)
    : config_(config), gains_(gains), robot_(&robot) {
  if (!(config.dt > 0.0)) throw std::invalid_argument("FusionConfig.dt must be > 0");
  if (config.max_wait_cycles < 1) throw std::invalid_argument("FusionConfig.max_wait_cycles must be >= 1");
  A_ = transition(config.dt);
  const std::size_t capacity = static_cast<std::size_t>(config.max_wait_cycles) + 1;
  records_ = Ring<Record>(capacity);
  imu_ = Ring<ImuSample>(capacity);
  reset();
}

void ImuFusion::reset() {
  F_hat_.setZero();
  has_state_ = false;
  state_.setZero();
  records_.clear();
  imu_.clear();
  imu_dropped_ = 0;
  has_last_seq_ = false;
  t_last_ = 0.0;
  phi_last_ = 0.0;
  lag_s_ = 0.0;
}

Vec2 ImuFusion::imu_to_origin(const ImuSample& sample, double phi, double omega, double alpha) const {
  // accelerometer sample -> acceleration of the platform origin in the base frame
  const double c = std::cos(phi + config_.mount.yaw), s = std::sin(phi + config_.mount.yaw);
  const Vec2 a_site = Vec2(c * sample.acc[0] - s * sample.acc[1], s * sample.acc[0] + c * sample.acc[1]) +
                      robot_->g_plane;  // it reads a - g
  const double cp = std::cos(phi), sp = std::sin(phi);
  const Vec2& r = config_.mount.position;
  const Vec2 rw(cp * r[0] - sp * r[1], sp * r[0] + cp * r[1]);
  // a_site = a_o + alpha x r + omega x (omega x r) = a_o + alpha perp(r) - omega^2 r
  return a_site - alpha * Vec2(-rw[1], rw[0]) + (omega * omega) * rw;
}

Mat34 ImuFusion::start(const Record& rec, const ImuSample* sample) const {
  Mat34 S = Mat34::Zero();  // at the FK pose, at rest
  S.col(0) = rec.x;
  if (sample != nullptr) {  // at rest: the first samples are the offsets
    S(2, 3) = sample->gyro[2];
    S.block<2, 1>(0, 3) = imu_to_origin(*sample, rec.x[2], 0.0, 0.0);
  }
  return S;
}

void ImuFusion::filter(const Record& rec, const ImuSample* sample) {
  Mat34 S;
  const bool measured = sample != nullptr || !has_state_;  // the first cycle starts at rest
  if (!has_state_) {
    S = start(rec, sample);
  } else {
    // predict over the time since the last filtered cycle: one cycle, or more after lost frames
    const double h = rec.t - t_last_;
    if (std::abs(h - config_.dt) < kStampTol)
      S = state_ * A_.transpose();
    else
      S = state_ * transition(h).transpose();
    const double dphi = rec.x[2] - phi_last_;  // the offset estimate turns with the platform
    const double c = std::cos(dphi), s = std::sin(dphi);
    const double bx = S(0, 3), by = S(1, 3);
    S(0, 3) = c * bx - s * by;
    S(1, 3) = s * bx + c * by;
    if (sample == nullptr) {
      const Vec4* K_pose[3] = {&gains_.K_x_pose, &gains_.K_y_pose, &gains_.K_phi_pose};
      for (int j = 0; j < 3; ++j) S.row(j) += (*K_pose[j] * (rec.x[j] - S(j, 0))).transpose();
    } else {
      const Vec2 y_phi(rec.x[2], sample->gyro[2]);
      const Vec2 innov_phi = y_phi - gains_.C_phi * S.row(2).transpose();
      S.row(2) += (gains_.K_phi * innov_phi).transpose();
      const Vec2 a_o = imu_to_origin(*sample, rec.x[2], S(2, 1), S(2, 2));
      const Mat42* K[2] = {&gains_.K_x, &gains_.K_y};
      for (int j = 0; j < 2; ++j) {
        const Vec2 y(rec.x[j], a_o[j]);
        const Vec2 innov = y - gains_.C_xy * S.row(j).transpose();
        S.row(j) += (*K[j] * innov).transpose();
      }
    }
  }
  const Vec3 n = rec.n + friction(*robot_, rec.J_qx, S.col(1));
  if (measured) {
    F_hat_ = rec.M * S.col(2) + n - rec.F_m;
  } else {
    // no acceleration measured this cycle: the last estimate holds, and the acceleration follows
    // the motors through eq. (4), a = M_x^-1 (F_m + F^ - n), where a kinematic prediction would
    // miss a torque step of this very cycle (docs/estimators.md, "Cycles without an IMU sample")
    S.col(2) = inv3(rec.M) * (rec.F_m + F_hat_ - n);
  }
  state_ = S;
  has_state_ = true;
  phi_last_ = rec.x[2];
  t_last_ = rec.t;
}

const Vec3& ImuFusion::update(const ModelState& st, const Vec3& F_m, double h, const ImuSample* imu,
                              std::optional<double> t) {
  const double t_now = t ? *t : (records_.empty() ? 0.0 : records_.back().t + h);
  for (std::size_t i = 0; i < records_.size(); ++i) ++records_[i].age;
  // at most max_wait_cycles records wait after an update (an older one is filtered), so this
  // ring of max_wait_cycles + 1 is never full here
  Record rec;
  rec.t = t_now;
  rec.x = st.x;
  rec.J_qx = st.J_qx;
  rec.M = st.M;
  rec.n = st.C * st.xd + st.g;
  rec.F_m = F_m;
  records_.push_back(rec);
  if (imu != nullptr && !(has_last_seq_ && imu->seq == last_seq_)) {
    has_last_seq_ = true;
    last_seq_ = imu->seq;
    if (imu_.full()) {
      imu_.pop_front();
      ++imu_dropped_;
    }
    imu_.push_back(*imu);
  }
  const double newest = imu_.empty() ? -std::numeric_limits<double>::infinity() : imu_.back().t;
  const double dt = config_.dt;
  while (!records_.empty()) {
    const Record& head = records_.front();
    // a sample belongs to the first encoder cycle at or after its instant: (t - dt, t]
    if (newest <= head.t - dt + kStampTol && head.age < config_.max_wait_cycles) break;  // it may still come
    while (!imu_.empty() && imu_.front().t <= head.t - dt + kStampTol)
      imu_.pop_front();  // older than this cycle: its cycle was filtered without it
    ImuSample sample;
    const bool paired = !imu_.empty() && imu_.front().t <= head.t + kStampTol;
    if (paired) {
      sample = imu_.front();
      imu_.pop_front();
    }
    filter(head, paired ? &sample : nullptr);
    lag_s_ = t_now - head.t;
    records_.pop_front();
  }
  return F_hat_;
}

}  // namespace parasafe
