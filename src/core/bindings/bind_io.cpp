// Bindings of what crosses the robot-controller boundary (io.hpp).
#include <nanobind/eigen/dense.h>

#include "bindings.hpp"
#include "parasafe/io.hpp"

namespace nb = nanobind;

namespace parasafe::bindings {

void bind_io(nb::module_& m) {
  nb::enum_<Mode>(m, "Mode", nb::is_arithmetic())
      .value("TASK", Mode::kTask)
      .value("REACTION", Mode::kReaction)
      .value("ZERO_G", Mode::kZeroG)
      .value("SAFE_ZERO_G", Mode::kSafeZeroG)
      .value("SAFE_BRAKE", Mode::kSafeBrake)
      .value("SAFE_TORQUE_OFF", Mode::kSafeTorqueOff);
  nb::enum_<Fault>(m, "Fault", nb::is_arithmetic())
      .value("NONE", Fault::kNone)
      .value("MEASUREMENT_NONFINITE", Fault::kMeasurementNonfinite)
      .value("MEASUREMENT_RANGE", Fault::kMeasurementRange)
      .value("ENCODER_JUMP", Fault::kEncoderJump)
      .value("STALE_MEASUREMENT", Fault::kStaleMeasurement)
      .value("FK_FAILED", Fault::kFkFailed)
      .value("SINGULARITY", Fault::kSingularity)
      .value("SINGULARITY_TYPE1", Fault::kSingularityType1)
      .value("SINGULARITY_TYPE2", Fault::kSingularityType2)
      .value("JOINT_LIMIT", Fault::kJointLimit)
      .value("WORKSPACE_LIMIT", Fault::kWorkspaceLimit)
      .value("SELF_COLLISION", Fault::kSelfCollision)
      .value("TORQUE_LIMIT", Fault::kTorqueLimit)
      .value("TORQUE_NONFINITE", Fault::kTorqueNonfinite)
      .value("OVERRUN", Fault::kOverrun)
      .value("IMU_MISSING", Fault::kImuMissing)
      .value("IMU_INVALID", Fault::kImuInvalid)
      .value("IMU_NONFINITE", Fault::kImuNonfinite)
      .value("IMU_STALE", Fault::kImuStale);
  nb::class_<ImuSample>(m, "ImuSample")
      .def(nb::init<>())
      .def_rw("t", &ImuSample::t)
      .def_rw("seq", &ImuSample::seq)
      .def_rw("acc", &ImuSample::acc)
      .def_rw("gyro", &ImuSample::gyro);
  nb::class_<Measurement>(m, "Measurement")
      .def(nb::init<>())
      .def_rw("t", &Measurement::t)
      .def_rw("seq", &Measurement::seq)
      .def_rw("qa", &Measurement::qa)
      .def_rw("qp", &Measurement::qp)
      .def_rw("tau", &Measurement::tau)
      .def_rw("has_imu", &Measurement::has_imu)
      .def_rw("imu", &Measurement::imu);
  nb::class_<Command>(m, "Command")
      .def(nb::init<>())
      .def_rw("tau", &Command::tau)
      .def_rw("mode", &Command::mode)
      .def_rw("x", &Command::x)
      .def_rw("x_d", &Command::x_d)
      .def_rw("F_hat", &Command::F_hat)
      .def_rw("fault", &Command::fault)
      // one copy of the four vectors (rows tau, x, x_d, F_hat) for the Python Command: a cycle's
      // four conversions cost more than the compiled cycle itself
      .def("rows", [](const Command& c) {
        Eigen::Matrix<double, 4, 3, Eigen::RowMajor> r;
        r.row(0) = c.tau.transpose();
        r.row(1) = c.x.transpose();
        r.row(2) = c.x_d.transpose();
        r.row(3) = c.F_hat.transpose();
        return r;
      });
}

}  // namespace parasafe::bindings
