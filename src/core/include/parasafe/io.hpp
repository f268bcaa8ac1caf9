// What crosses the boundary between the robot (or its twin) and the controller, once per cycle,
// and the modes and fault codes the controller reports (docs/controller_api.md).
#pragma once

#include <cstdint>

#include "parasafe/types.hpp"

namespace parasafe {

// Algorithm 1's modes and the supervisor's safe states, in the order logs index them.
enum class Mode : std::int8_t {
  kTask = 0,           // following the preplanned task trajectory (Algorithm 1, line 23)
  kReaction = 1,       // following a reaction trajectory (lines 4-21)
  kZeroG = 2,          // F_m = g_x (lines 1-3)
  kSafeZeroG = 3,      // supervisor: the robot yields to any force, the model is still valid
  kSafeBrake = 4,      // supervisor: damped braking to standstill
  kSafeTorqueOff = 5,  // supervisor: no torque, the sensors cannot be trusted
};
inline bool is_safe_state(Mode m) { return m == Mode::kSafeZeroG || m == Mode::kSafeBrake || m == Mode::kSafeTorqueOff; }

// The supervisor's reason codes (control.supervisor.Fault names them in Python).
enum class Fault : std::int8_t {
  kNone = 0,
  kMeasurementNonfinite,
  kMeasurementRange,
  kEncoderJump,
  kStaleMeasurement,
  kFkFailed,
  kSingularity,
  kSingularityType1,
  kSingularityType2,
  kJointLimit,
  kWorkspaceLimit,
  kSelfCollision,
  kTorqueLimit,
  kTorqueNonfinite,
  kOverrun,
  kImuMissing,
  kImuInvalid,
  kImuNonfinite,
  kImuStale,
};

// One reading of a platform IMU in its sensor frame (fixed to the platform): the specific force
// (an IMU at rest on the horizontal bench reads +9.81 m/s^2 along z) and the angular velocity.
struct ImuSample {
  double t = 0.0;         // s, when the sample was taken (sensor clock aligned to the bus clock)
  std::int64_t seq = -1;  // sample counter: a repeated value means no new sample this cycle
  Vec3 acc = Vec3::Zero();   // m/s^2
  Vec3 gyro = Vec3::Zero();  // rad/s
};

// Raw sensor readings of one 1 kHz cycle. Velocities are not measured: the controller
// differentiates the encoders, as the bench does.
struct Measurement {
  double t = 0.0;         // s
  std::int64_t seq = 0;   // sample counter; a repeated value means no new data arrived
  Vec3 qa = Vec3::Zero();   // rad, active joint encoders
  Vec3 qp = Vec3::Zero();   // rad, passive elbow encoders (seed the forward kinematics)
  Vec3 tau = Vec3::Zero();  // Nm, motor torques read back from the drive currents
  bool has_imu = false;
  ImuSample imu;
};

// The controller's output of one cycle and what it knew when it computed it.
struct Command {
  Vec3 tau = Vec3::Zero();    // Nm: always finite and within the motor limit
  Mode mode = Mode::kTask;
  Vec3 x = Vec3::Zero();      // pose from the forward kinematics
  Vec3 x_d = Vec3::Zero();    // desired pose
  Vec3 F_hat = Vec3::Zero();  // estimated external wrench (environment on robot)
  Fault fault = Fault::kNone;  // the supervisor's reason code, once tripped
};

}  // namespace parasafe
