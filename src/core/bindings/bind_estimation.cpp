// Bindings of the core's state estimation: the velocity filter, the three wrench estimators (and
// the Estimator that holds one of them), the stiffness blend, and the integrator chain the
// estimators' design (Python, control/estimators/steady_state.py) shares with their prediction.
// Configs are plain structs filled by field name; per-cycle results are returned as copies.
#include <nanobind/eigen/dense.h>
#include <nanobind/stl/optional.h>

#include <optional>
#include <stdexcept>
#include <string>

#include "bindings.hpp"
#include "parasafe/estimator.hpp"
#include "parasafe/filters.hpp"
#include "parasafe/integrator_chain.hpp"
#include "parasafe/stiffness_schedule.hpp"

namespace nb = nanobind;
using namespace nb::literals;

namespace parasafe::bindings {

namespace {
using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

RowMatrix integrator_chain_matrix(double h, int n) {
  if (n < 1) throw std::invalid_argument("integrator_chain: order must be >= 1, got " + std::to_string(n));
  RowMatrix A(n, n);
  fill_integrator_chain(h, A);
  return A;
}

void bind_configs(nb::module_& m) {
  nb::class_<VelocityEstimatorConfig>(m, "VelocityEstimatorConfig", "control.filters.VelocityEstimator's dt, cutoff_hz")
      .def(nb::init<>())
      .def_rw("dt", &VelocityEstimatorConfig::dt)
      .def_rw("cutoff_hz", &VelocityEstimatorConfig::cutoff_hz);
  nb::class_<StiffnessScheduleConfig>(m, "StiffnessScheduleConfig", "control.impedance.StiffnessSchedule's blend (s)")
      .def(nb::init<>())
      .def_rw("blend", &StiffnessScheduleConfig::blend);
  nb::class_<MomentumConfig>(m, "MomentumConfig", "EstimatorSettings.gain (1/s per axis), ControllerSettings.dt (s)")
      .def(nb::init<>())
      .def_rw("gain", &MomentumConfig::gain)
      .def_rw("dt", &MomentumConfig::dt);
  nb::class_<KalmanConfig>(m, "KalmanConfig", "ControllerSettings.dt (s)")
      .def(nb::init<>())
      .def_rw("dt", &KalmanConfig::dt);
  nb::class_<KalmanGains>(m, "KalmanGains", "MomentumKalman.gain (3, 2), derived from KalmanSettings")
      .def(nb::init<>())
      .def_rw("gain", &KalmanGains::gain);
  nb::class_<ImuMountConfig>(m, "ImuMountConfig", "FusionSettings.mount (ImuMount): position (m), yaw (rad)")
      .def(nb::init<>())
      .def_rw("position", &ImuMountConfig::position)
      .def_rw("yaw", &ImuMountConfig::yaw);
  nb::class_<FusionConfig>(m, "FusionConfig", "ControllerSettings.dt (s), FusionSettings.mount and .max_wait_cycles")
      .def(nb::init<>())
      .def_rw("dt", &FusionConfig::dt)
      .def_rw("mount", &FusionConfig::mount)
      .def_rw("max_wait_cycles", &FusionConfig::max_wait_cycles);
  nb::class_<FusionGains>(m, "FusionGains", "ImuFusion's C_xy, C_phi (2, 4), K_x, K_y, K_phi (4, 2), K_*_pose (4,)")
      .def(nb::init<>())
      .def_rw("C_xy", &FusionGains::C_xy)
      .def_rw("C_phi", &FusionGains::C_phi)
      .def_rw("K_x", &FusionGains::K_x)
      .def_rw("K_y", &FusionGains::K_y)
      .def_rw("K_phi", &FusionGains::K_phi)
      .def_rw("K_x_pose", &FusionGains::K_x_pose)
      .def_rw("K_y_pose", &FusionGains::K_y_pose)
      .def_rw("K_phi_pose", &FusionGains::K_phi_pose);
}

void bind_filters(nb::module_& m) {
  nb::class_<VelocityEstimator>(m, "VelocityEstimator", "Backward difference + exact first-order low-pass")
      .def(nb::init<const VelocityEstimatorConfig&>(), "config"_a)
      .def(
          "reset",
          [](VelocityEstimator& v, std::optional<Vec3> q_last) {
            if (q_last)
              v.reset(*q_last);
            else
              v.reset();
          },
          "q_last"_a = nb::none())
      .def("update", [](VelocityEstimator& v, const Vec3& q, double h) { return Vec3(v.update(q, h)); }, "q"_a, "h"_a)
      .def_prop_ro("value", [](const VelocityEstimator& v) { return Vec3(v.value()); })
      .def_prop_ro("alpha", &VelocityEstimator::alpha);

  nb::class_<StiffnessSchedule>(m, "StiffnessSchedule", "Diagonal stiffness K(t) with a linear blend to a new value")
      .def(nb::init<const StiffnessScheduleConfig&, const Vec3&>(), "config"_a, "K"_a)
      .def("reset", &StiffnessSchedule::reset, "K"_a)
      .def("set", &StiffnessSchedule::set, "K_new"_a, "t"_a)
      .def("at", &StiffnessSchedule::at, "t"_a)
      .def_prop_ro("target", [](const StiffnessSchedule& s) { return Vec3(s.target()); });
}

void bind_estimators(nb::module_& m) {
  nb::class_<MomentumObserver>(m, "MomentumObserver", "Generalized-momentum observer, eq. (9)-(10)")
      .def(nb::init<const MomentumConfig&>(), "config"_a)
      .def("reset", &MomentumObserver::reset)
      .def(
          "update",
          [](MomentumObserver& e, const ModelState& st, const Vec3& F_m, double h) { return Vec3(e.update(st, F_m, h)); },
          "st"_a, "F_m"_a, "h"_a)
      .def_prop_ro("F_hat", [](const MomentumObserver& e) { return Vec3(e.F_hat()); });

  nb::class_<MomentumKalman>(m, "MomentumKalman", "Steady-state Kalman filter on the generalized momentum")
      .def(nb::init<const KalmanConfig&, const KalmanGains&, const Robot&>(), "config"_a, "gains"_a, "robot"_a,
           nb::keep_alive<1, 4>())
      .def("reset", &MomentumKalman::reset)
      .def(
          "update",
          [](MomentumKalman& e, const ModelState& st, const Vec3& F_m, double h) { return Vec3(e.update(st, F_m, h)); },
          "st"_a, "F_m"_a, "h"_a)
      .def_prop_ro("F_hat", [](const MomentumKalman& e) { return Vec3(e.F_hat()); })
      .def_prop_ro("momentum", [](const MomentumKalman& e) { return Vec3(e.momentum()); });

  nb::class_<ImuFusion>(m, "ImuFusion", "Kinematic Kalman filter on the FK pose and a platform IMU")
      .def(nb::init<const FusionConfig&, const FusionGains&, const Robot&>(), "config"_a, "gains"_a, "robot"_a,
           nb::keep_alive<1, 4>())
      .def("reset", &ImuFusion::reset)
      .def(
          "update",
          [](ImuFusion& e, const ModelState& st, const Vec3& F_m, double h, const ImuSample* imu,
             std::optional<double> t) { return Vec3(e.update(st, F_m, h, imu, t)); },
          "st"_a, "F_m"_a, "h"_a, "imu"_a.none() = nb::none(), "t"_a = nb::none())
      .def_prop_ro("F_hat", [](const ImuFusion& e) { return Vec3(e.F_hat()); })
      .def_prop_ro("lag_s", &ImuFusion::lag_s)
      .def_prop_ro("started", &ImuFusion::started)
      .def_prop_ro("state", [](const ImuFusion& e) { return Mat34(e.state()); })
      .def_prop_ro("records_waiting", &ImuFusion::records_waiting)
      .def_prop_ro("imu_pending", &ImuFusion::imu_pending)
      .def_prop_ro("capacity", &ImuFusion::capacity)
      .def_prop_ro("imu_dropped", &ImuFusion::imu_dropped);

  nb::enum_<EstimatorKind>(m, "EstimatorKind", nb::is_arithmetic())
      .value("MOMENTUM", EstimatorKind::kMomentum)
      .value("KALMAN", EstimatorKind::kKalman)
      .value("FUSION", EstimatorKind::kFusion);

  nb::class_<Estimator>(m, "Estimator", "One of the three wrench estimators, chosen at construction")
      .def(
          "__init__", [](Estimator* e, const MomentumConfig& c) { new (e) Estimator(MomentumObserver(c)); }, "config"_a)
      .def(
          "__init__",
          [](Estimator* e, const KalmanConfig& c, const KalmanGains& g, const Robot& r) {
            new (e) Estimator(MomentumKalman(c, g, r));
          },
          "config"_a, "gains"_a, "robot"_a, nb::keep_alive<1, 4>())
      .def(
          "__init__",
          [](Estimator* e, const FusionConfig& c, const FusionGains& g, const Robot& r) {
            new (e) Estimator(ImuFusion(c, g, r));
          },
          "config"_a, "gains"_a, "robot"_a, nb::keep_alive<1, 4>())
      .def_prop_ro("kind", &Estimator::kind)
      .def_prop_ro("uses_imu", &Estimator::uses_imu)
      .def("reset", &Estimator::reset)
      .def(
          "update",
          [](Estimator& e, const ModelState& st, const Vec3& F_m, double h, const ImuSample* imu,
             std::optional<double> t) { return Vec3(e.update(st, F_m, h, imu, t)); },
          "st"_a, "F_m"_a, "h"_a, "imu"_a.none() = nb::none(), "t"_a = nb::none())
      .def_prop_ro("F_hat", [](const Estimator& e) { return Vec3(e.F_hat()); })
      .def_prop_ro("lag_s", &Estimator::lag_s)
      .def_prop_ro("fusion", &Estimator::fusion, nb::rv_policy::reference_internal,
                   "the IMU fusion it runs (None for another kind)");
}
}  // namespace

void bind_estimation(nb::module_& m) {
  m.def("integrator_chain", &integrator_chain_matrix, "h"_a, "order"_a,
        "Transition matrix of `order` integrators over one step h (position, velocity, ...)");
  bind_configs(m);
  bind_filters(m);
  bind_estimators(m);
}

}  // namespace parasafe::bindings
