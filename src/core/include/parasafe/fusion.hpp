// Fusion of a platform IMU with the encoders and the motor currents (docs/estimators.md): per
// platform axis a kinematic Kalman filter on (p, v, a, offset) with the FK pose and the IMU
// (accelerometer on x, y; gyro on phi) as measurements, with the constant gains designed in Python
// (control/estimators/fusion.py, SciPy's DARE). Then eq. (4): F^ = M_x a^ + C_x xd + g_x + F_fr,x - F_m,
// with the friction at the filter's velocity.
//
// The IMU sample arrives a bus cycle or more after it was taken: each encoder cycle waits as a
// record (the model terms and F_m of that cycle) until the IMU sample of its instant arrives, paired
// by time stamp (a sample belongs to the first encoder cycle at or after its instant, (t - dt, t]),
// or for at most max_wait_cycles cycles, then it is filtered without. F^ is consistent and late by
// the IMU's latency. Both queues are rings of max_wait_cycles + 1 entries, allocated at construction:
//  - records: one is added per update and one older than max_wait_cycles is always filtered, so at
//    most max_wait_cycles + 1 ever wait (the ring never fills);
//  - IMU samples: those not yet paired. With at most one new sample per cycle, stamped no later than
//    the encoders, at most one per waiting record can be pending. A stream that breaks this (stamps
//    ahead of the encoders' clock) fills the ring; then the oldest pending sample is dropped and
//    counted (imu_dropped): the newest samples are the ones the waiting records can still use.
// The robot is assumed at rest when the filter starts (the first IMU sample sets the offsets).
#pragma once

#include <cstdint>
#include <optional>

#include "parasafe/io.hpp"
#include "parasafe/model.hpp"
#include "parasafe/ring.hpp"

namespace parasafe {

using Vec4 = Eigen::Matrix<double, 4, 1>;
using Mat4 = Eigen::Matrix<double, 4, 4, Eigen::RowMajor>;
using Mat24 = Eigen::Matrix<double, 2, 4, Eigen::RowMajor>;
using Mat42 = Eigen::Matrix<double, 4, 2, Eigen::RowMajor>;
using Mat34 = Eigen::Matrix<double, 3, 4, Eigen::RowMajor>;

// Python: FusionSettings.mount (ImuMount)
struct ImuMountConfig {
  Vec2 position = Vec2::Zero();  // m, the sensor in the platform frame
  double yaw = 0.0;              // rad, the sensor's x axis from the platform's
};

// Python: ControllerSettings.dt (s) and FusionSettings.mount, .max_wait_cycles
struct FusionConfig {
  double dt = 0.0;
  ImuMountConfig mount;
  int max_wait_cycles = 0;
};

// Derived in Python from FusionSettings at construction (ImuFusion's attributes of the same names):
// the measurement matrices of the axis filters (rows: FK pose, IMU) and their steady-state gains,
// with an IMU sample (4 x 2) and without (pose only, 4: the offset's entry is zero, it is held).
struct FusionGains {
  Mat24 C_xy = Mat24::Zero();
  Mat24 C_phi = Mat24::Zero();
  Mat42 K_x = Mat42::Zero();
  Mat42 K_y = Mat42::Zero();
  Mat42 K_phi = Mat42::Zero();
  Vec4 K_x_pose = Vec4::Zero();
  Vec4 K_y_pose = Vec4::Zero();
  Vec4 K_phi_pose = Vec4::Zero();
};

class ImuFusion {
 public:
  // `robot` (the controller's model: gravity, friction) must outlive the filter. Throws on dt <= 0
  // or max_wait_cycles < 1.
  ImuFusion(const FusionConfig& config, const FusionGains& gains, const Robot& robot);

  void reset();
  // One cycle: this cycle's model state, motor wrench F_m (N, N, Nm), the time h since the previous
  // update (s), the IMU sample of the measurement (nullptr: none) and the encoders' time stamp t (s;
  // without it, the last record's time + h, or 0 with no record waiting). Returns the estimate of the
  // newest encoder cycle whose IMU sample has arrived (or waited max_wait_cycles).
  const Vec3& update(const ModelState& st, const Vec3& F_m, double h, const ImuSample* imu,
                     std::optional<double> t);
  const Vec3& F_hat() const { return F_hat_; }
  double lag_s() const { return lag_s_; }  // s, how far behind the newest encoder sample F^ is
  bool started() const { return has_state_; }
  const Mat34& state() const { return state_; }  // rows x, y, phi; columns (p, v, a, offset)
  std::size_t records_waiting() const { return records_.size(); }
  std::size_t imu_pending() const { return imu_.size(); }
  std::size_t capacity() const { return records_.capacity(); }  // of each ring
  std::int64_t imu_dropped() const { return imu_dropped_; }      // samples dropped from a full ring
  const FusionConfig& config() const { return config_; }
  const FusionGains& gains() const { return gains_; }

 private:
  struct Record {  // one encoder cycle waiting for its IMU sample: what F^ needs at that instant
    double t = 0.0;
    Vec3 x = Vec3::Zero();  // FK pose
    Mat93 J_qx = Mat93::Zero();
    Mat3 M = Mat3::Zero();
    Vec3 n = Vec3::Zero();  // C_x xd + g_x (the friction is added at the filter's velocity)
    Vec3 F_m = Vec3::Zero();
    int age = 0;  // cycles since it was recorded
  };

  Vec2 imu_to_origin(const ImuSample& sample, double phi, double omega, double alpha) const;
  Mat34 start(const Record& rec, const ImuSample* sample) const;
  void filter(const Record& rec, const ImuSample* sample);

  FusionConfig config_;
  FusionGains gains_;
  const Robot* robot_;
  Mat4 A_;  // the transition over the nominal cycle
  Ring<Record> records_;
  Ring<ImuSample> imu_;
  std::int64_t imu_dropped_ = 0;
  bool has_last_seq_ = false;
  std::int64_t last_seq_ = 0;
  bool has_state_ = false;
  Mat34 state_ = Mat34::Zero();
  double t_last_ = 0.0;    // s, time stamp of the last filtered cycle
  double phi_last_ = 0.0;  // rad, its platform angle
  double lag_s_ = 0.0;
  Vec3 F_hat_ = Vec3::Zero();
};

}  // namespace parasafe
