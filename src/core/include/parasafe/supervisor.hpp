// The safety supervisor (control/supervisor.py): every fault leads to a defined safe state and a
// reason code, never a bad torque. Safe states: safe_zero_g (F_m = g_x - M_x xd / zero_g_damping_s,
// the robot yields to any force and comes to rest), safe_brake (joint-space damping to standstill;
// while braking, a loaded elbow is released: the brake yields and adds the estimated contact
// wrench, never outward near a limit), safe_torque_off (tau = 0, the sensors cannot be trusted).
// Zero-g and the brake add a virtual wall near the workspace and joint limits; without a model
// they damp the measured motor velocities alone. A trip latches the first fault until reset().
//
// What Python's check_measurement also rejects, non-numbers (a sequence number that is no integer,
// a time stamp that is no number, arrays of the wrong shape, a malformed IMU sample: imu_invalid),
// cannot reach a typed Measurement: that part stays with the Python side that fills it.
// Trip messages are text in Python; here a Trip record holds the code, the time and the numbers
// the message names (control.supervisor.core_trip_message formats it).
#pragma once

#include <cstdint>
#include <limits>

#include "parasafe/io.hpp"
#include "parasafe/model.hpp"

namespace parasafe {

enum class OverrunPolicy : std::int8_t { kCount = 0, kTrip = 1 };  // SupervisorSettings.overrun

// Fields named as control.supervisor.SupervisorSettings' (SI units, rad), and release_max, the
// module's RELEASE_MAX.
struct SupervisorConfig {
  double type1_min = 0.0;           // |sin qp_i| below this: type-I singularity
  double type2_min = 0.0;           // type-II measure below this
  double joint_limit_margin = 0.0;  // rad inside the active joints' limits
  double workspace_xy = 0.0;        // m, |x| and |y| at most this
  double workspace_phi = 0.0;       // rad, |phi| at most this
  double chain_distance_min = 0.0;  // m between links of different chains (self-collision)
  double encoder_jump = 0.0;        // rad in one cycle
  int max_stale_cycles = 0;         // cycles without new data that are bridged; one more trips
  double torque_readback_factor = 0.0;  // read-back torque beyond this x the motor limit is out of range
  double brake_damping = 0.0;       // Nm s/rad per active joint
  double release_damping = 0.0;     // Nm s/rad per active joint while braking yields to a squeeze
  double zero_g_damping_s = 0.1;    // s: safe_zero_g's damping M_x / this
  double wall_band_xy = 0.0;        // m: the virtual wall acts this far inside |x|, |y| <= workspace_xy
  double wall_band_phi = 0.0;       // rad: ... and inside |phi| <= workspace_phi
  double wall_band_joint = 0.0;     // rad: ... and inside the active joints' trip values
  Vec3 wall_stiffness = Vec3::Zero();  // N/m, N/m, Nm/rad: the wall's spring on x, y, phi
  double wall_joint_stiffness = 0.0;   // Nm/rad: the wall's spring at an active joint
  double cycle_budget_s = 0.0;      // s: a longer cycle is an overrun
  OverrunPolicy overrun = OverrunPolicy::kCount;
  double imu_max_age_s = 0.0;       // s: an older newest IMU sample is stale
  Vec3 release_max = Vec3::Zero();  // N, N, Nm: the most of F^ the brake adds to release a squeeze
};

// The safe state of each fault (control.supervisor.SAFE_STATE); kTask (no safe state) for kNone.
Mode safe_state_of(Fault f);

// A trip: the fault, when, and the numbers its message names (NaN or zero where it names none).
struct Trip {
  Fault fault = Fault::kNone;
  double t = std::numeric_limits<double>::quiet_NaN();      // s, the sample's time stamp (NaN: an overrun)
  double value = std::numeric_limits<double>::quiet_NaN();  // stale cycles, encoder jump (rad), IMU age (s), min |sin qp|, type-II measure,
                       // chain distance (m), cycle time (s); a failed model: its type-II or type-I measure
  double limit = std::numeric_limits<double>::quiet_NaN();  // the limit value broke (the motor limit for tau, Nm)
  Vec3 qa = Vec3::Zero(), qp = Vec3::Zero(), tau = Vec3::Zero();  // the measurement's; tau: the command's
  Vec3 x = Vec3::Zero();        // m, m, rad: the pose (workspace limit, failed model)
  Vec3 x_limit = Vec3::Zero();  // the workspace: workspace_xy, workspace_xy, workspace_phi
  ImuSample imu;                // the IMU sample (IMU faults)
  Status status = Status::kOk;  // a failed model's status
  double fk_step = 0.0;         // a failed forward kinematics' last step
};

// What check_measurement made of a sample: new data, a repeated (stale, bridged) one, or a fault.
enum class MeasurementCheck : std::int8_t { kNew = 0, kStale = 1, kFault = 2 };

class Supervisor {
 public:
  // ``robot`` must outlive the supervisor (its limits and chain geometry are read every cycle).
  Supervisor(const Robot& robot, const SupervisorConfig& config);
  void reset();

  bool tripped() const { return trip_.fault != Fault::kNone; }
  Fault fault() const { return trip_.fault; }
  Mode safe_state() const { return safe_state_of(trip_.fault); }
  const Trip& trip_record() const { return trip_; }
  int overruns() const { return overruns_; }
  int stale() const { return stale_; }
  bool has_last_command() const { return has_last_command_; }
  const Command& last_command() const { return last_command_; }
  const SupervisorConfig& config() const { return c_; }

  // Latches ``detail`` if nothing has tripped yet; returns the latched (first) fault.
  Fault trip(const Trip& detail);
  Fault trip(Fault f, double t);

  // Stale (repeated sequence number: bridged up to max_stale_cycles, then a trip), non-finite,
  // out-of-range or jumping sensor data; with imu_required also a missing, non-finite or stale IMU.
  MeasurementCheck check_measurement(const Measurement& m, bool imu_required);
  // The IMU sample of the measurement at t: kNone, or the latched fault once it trips. A
  // measurement without one is bridged while the newest sample seen (before any: the first
  // measurement) is at most imu_max_age_s old.
  Fault check_imu(const Measurement& m, double t);
  // A failed model update (st.status): singularity (type I or II) or fk_failed; true when it tripped.
  bool check_model(const ModelState& st, double t);
  // Singularities, joint and workspace limits, distance between chains: kNone, or the latched fault.
  Fault check_state(const ModelState& st, double t);
  // The first limit st violates (kNone: none) with its numbers in ``detail``; trips nothing.
  Fault state_violation(const ModelState& st, Trip& detail) const;
  // The commanded torque, or the safe state's torque once it is non-finite or beyond the limit.
  Vec3 check_torque(const Vec3& tau, const ModelState& st, double t, const Vec3& qd_a);
  // Counts a cycle longer than the budget (a trip with OverrunPolicy::kTrip); keeps cmd for bridging.
  void check_overrun(double duration_s, const Command& cmd);
  // The current safe state's torque, finite and within the motor limit for any input. st: the
  // latest model (nullptr: none); release (safe_brake only): the filtered F^ while an elbow is loaded.
  Vec3 safe_torque(const ModelState* st, const Vec3& qd_a, const Vec3* release) const;
  // The virtual wall near the workspace and joint limits (zero away from them): the wrench on x, y,
  // phi and the torques at the active joints that push st back inside.
  void wall(const ModelState& st, const Vec3& qd_a, Vec3& F, Vec3& tau) const;
  // F without its components that push outward where the platform is in the wall's band.
  Vec3 toward_inside(const Vec3& x, const Vec3& F) const;

 private:
  const Robot* robot_;
  SupervisorConfig c_;
  Trip trip_;
  int overruns_ = 0;
  int stale_ = 0;
  bool has_last_seq_ = false;
  std::int64_t last_seq_ = 0;
  bool has_last_qa_ = false;
  Vec3 last_qa_ = Vec3::Zero();
  bool has_imu_t_ = false;
  double imu_t_ = 0.0;  // s: the newest IMU sample's time stamp (the first measurement's before one)
  bool has_last_command_ = false;
  Command last_command_;
};

}  // namespace parasafe
