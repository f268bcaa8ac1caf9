// The quasi-static (squeeze) path (control/squeeze.py, docs/clamping.md): a chain's elbow loaded by
// a squeeze that the transient thresholds on F^ do not see. Per chain, every cycle: the opening
// torque -sgn(sin qp_i) tau_p,i and the residual of the hypothesis "F^ comes from chain i"
// (chain.hpp), low-passed; chain i is consistent when its residual is at most
// max(residual_floor_Nm, max_distance_m |f^|), and loaded when it is consistent and its torque has
// been at least the threshold (squeeze_N lever_m, raised while the commanded motion accelerates)
// for dwell_s; it stays loaded down to release_fraction of the threshold (hysteresis).
#pragma once

#include "parasafe/elbow_opening.hpp"
#include "parasafe/model.hpp"

namespace parasafe {

// m from the elbow: the far end of the stretch of link 2 where an object touches (the elbow opening's)
constexpr double kRestLever_m = kLevers[kLevers.size() - 1];

// Fields named as control.squeeze.QuasiStaticSettings' (SI units).
struct QuasiStaticConfig {
  bool enabled = false;
  double squeeze_N = 0.0;          // N of squeeze at lever_m: the threshold
  double lever_m = 0.0;            // m from the elbow along link 2 where the squeeze is read
  double time_constant_s = 0.0;    // s, first-order low-pass of the torque and the residual
  double residual_floor_Nm = 0.0;  // Nm: a residual below this is consistent with any chain
  double max_distance_m = 0.0;     // m: consistent when the line of action passes this close to C_i
  double release_fraction = 0.0;   // hysteresis: loaded until the torque falls below this x threshold
  double dwell_s = 0.0;            // s the condition must hold before the chain counts as loaded
  double onset_fraction = 0.0;     // the squeeze's onset: the last cycle the torque was below this x threshold
  double accel_gain_Nm = 0.0;      // Nm per m/s^2 of commanded acceleration added to the threshold
  double rotation_lever_m = 0.0;   // m: a platform rotation as the coupling joints' motion
  double accel_hold_s = 0.0;       // s: the acceleration is held at its peak, decaying with this
  double inertia_error = 0.0;      // share the model's inertia may be off: allows its opening torque
  double rest_squeeze_N = 0.0;     // N of squeeze at kRestLever_m: the floor at rest
  double rest_distance_m = 0.0;    // m: at rest, the line of action passes this close to C_i
  double rest_dwell_s = 0.0;       // s the floor condition must hold before the chain counts as above it

  double elbow_torque_Nm() const { return squeeze_N * lever_m; }  // Nm at the elbow: the threshold at rest
  double rest_torque_Nm() const { return rest_squeeze_N * kRestLever_m; }  // Nm: the floor for a robot at rest
};

// The quasi-static path's verdict in one cycle (chains numbered 1..3, 0: none).
struct SqueezeReading {
  bool loaded = false;                       // a chain's elbow is loaded beyond the threshold
  int chain = 0;                             // the loaded chain with the largest opening torque
  Vec3 opening_torque = Vec3::Zero();        // Nm per chain, filtered
  Vec3 residual = Vec3::Zero();              // Nm per chain, filtered
  Eigen::Matrix<bool, 3, 1> consistent = Eigen::Matrix<bool, 3, 1>::Constant(false);
  double squeeze_N = 0.0;                    // the loaded chain's opening torque / lever_m (0: none loaded)
  Vec3 closed_since_onset = Vec3::Zero();    // rad per chain, >= 0: how far the elbow closed since the onset
  Eigen::Matrix<bool, 3, 1> free = Eigen::Matrix<bool, 3, 1>::Constant(true);  // torque at most the onset level
  // the line of action within rest_distance_m of C_i (the test at rest, before the floor and its dwell)
  Eigen::Matrix<bool, 3, 1> rest_near = Eigen::Matrix<bool, 3, 1>::Constant(false);
  // above the floor for a robot at rest (rest_torque_Nm, the line of action within rest_distance_m)
  Eigen::Matrix<bool, 3, 1> above_floor = Eigen::Matrix<bool, 3, 1>::Constant(false);
};

class QuasiStaticPath {
 public:
  explicit QuasiStaticPath(const QuasiStaticConfig& config);
  void reset();
  // One new sample, h s after the last (the cycle, or more after lost frames: the filters and the
  // dwells count time): F^ the estimate, st this cycle's model, xdd_d the commanded acceleration
  // (raises the threshold); the overload without xdd_d leaves the held acceleration as it is.
  const SqueezeReading& update(const Vec3& F_hat, const ModelState& st, const Vec3& xdd_d, double h);
  const SqueezeReading& update(const Vec3& F_hat, const ModelState& st, double h);
  double threshold() const;  // Nm, this cycle's threshold on the opening torque, before the inertia term
  double threshold(int i) const;  // Nm, chain i's (0-based), with the inertia term
  const QuasiStaticConfig& config() const { return c_; }
  const SqueezeReading& last() const { return out_; }

 private:
  const SqueezeReading& step(const Vec3& F_hat, const ModelState& st, double h);
  double alpha(double h) const;  // the low-pass's weight of a new sample after h s

  QuasiStaticConfig c_;
  Vec3 torque_, residual_;  // Nm per chain, filtered
  Vec2 force_;              // N, filtered force of F^
  Eigen::Matrix<bool, 3, 1> loaded_;
  bool onset_set_;
  Vec3 q_cl_onset_;  // rad: each chain's clamping angle pi - qp_i when its squeeze began
  double accel_;     // m/s^2, the held commanded acceleration
  Vec3 inertia_allow_;  // Nm per chain: the opening torque of inertia_error M_x xdd_d, decaying with the low-pass
  Vec3 held_s_;      // s each chain's condition has held
  Vec3 rest_held_s_;  // s each chain's floor condition has held
  SqueezeReading out_;
};

}  // namespace parasafe
