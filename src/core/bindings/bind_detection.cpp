// Bindings of the core's detection and supervision (thresholds.hpp, squeeze.hpp, detection.hpp,
// supervisor.hpp, brake_release.hpp, sample_clock.hpp): configs filled field by field from the
// Python settings dataclasses (same names), the classes stepped from Python for tests (copies out).
#include <nanobind/eigen/dense.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/tuple.h>

#include <optional>
#include <string>
#include <tuple>

#include "bindings.hpp"
#include "parasafe/brake_release.hpp"
#include "parasafe/detection.hpp"
#include "parasafe/sample_clock.hpp"
#include "parasafe/supervisor.hpp"

namespace nb = nanobind;
using namespace nb::literals;

namespace parasafe::bindings {

namespace {

void bind_thresholds(nb::module_& m) {
  nb::class_<ThresholdConfig>(m, "ThresholdConfig", "control.detection.ThresholdSettings' fields")
      .def(nb::init<>())
      .def_rw("floor", &ThresholdConfig::floor)
      .def_rw("accel_gain", &ThresholdConfig::accel_gain)
      .def_rw("velocity_gain", &ThresholdConfig::velocity_gain)
      .def_rw("eps_g_factor", &ThresholdConfig::eps_g_factor)
      .def_rw("eps_g_min", &ThresholdConfig::eps_g_min)
      .def_rw("noise", &ThresholdConfig::noise)
      .def_rw("noise_gain", &ThresholdConfig::noise_gain)
      .def_rw("noise_sigmas", &ThresholdConfig::noise_sigmas)
      .def_rw("noise_mean_s", &ThresholdConfig::noise_mean_s)
      .def_rw("noise_window_s", &ThresholdConfig::noise_window_s)
      .def_rw("noise_gate", &ThresholdConfig::noise_gate)
      .def_rw("noise_warn_ratio", &ThresholdConfig::noise_warn_ratio)
      .def_rw("arm_after_s", &ThresholdConfig::arm_after_s)
      .def_rw("motion_hold_s", &ThresholdConfig::motion_hold_s);
  m.def("eps_r", &eps_r, "config"_a, "xd_d"_a, "xdd_d"_a);
  nb::class_<HeldThreshold>(m, "HeldThreshold", "eps_r cycle by cycle, its motion term held in a task (thresholds.hpp)")
      .def(nb::init<const ThresholdConfig&>(), "config"_a)
      .def("reset", &HeldThreshold::reset)
      .def("update", &HeldThreshold::update, "xd_d"_a, "xdd_d"_a, "hold"_a = true, nb::kw_only(), "h"_a,
           "h: s since the last update");
  m.def("eps_g", &eps_g, "config"_a, "eps_r"_a);
  m.def("exceeds", &exceeds, "F"_a, "eps"_a);
}

void bind_squeeze(nb::module_& m) {
  nb::class_<QuasiStaticConfig>(m, "QuasiStaticConfig", "control.squeeze.QuasiStaticSettings' fields")
      .def(nb::init<>())
      .def_rw("enabled", &QuasiStaticConfig::enabled)
      .def_rw("squeeze_N", &QuasiStaticConfig::squeeze_N)
      .def_rw("lever_m", &QuasiStaticConfig::lever_m)
      .def_rw("rest_squeeze_N", &QuasiStaticConfig::rest_squeeze_N)
      .def_rw("rest_distance_m", &QuasiStaticConfig::rest_distance_m)
      .def_rw("rest_dwell_s", &QuasiStaticConfig::rest_dwell_s)
      .def_rw("time_constant_s", &QuasiStaticConfig::time_constant_s)
      .def_rw("residual_floor_Nm", &QuasiStaticConfig::residual_floor_Nm)
      .def_rw("max_distance_m", &QuasiStaticConfig::max_distance_m)
      .def_rw("release_fraction", &QuasiStaticConfig::release_fraction)
      .def_rw("dwell_s", &QuasiStaticConfig::dwell_s)
      .def_rw("onset_fraction", &QuasiStaticConfig::onset_fraction)
      .def_rw("accel_gain_Nm", &QuasiStaticConfig::accel_gain_Nm)
      .def_rw("rotation_lever_m", &QuasiStaticConfig::rotation_lever_m)
      .def_rw("accel_hold_s", &QuasiStaticConfig::accel_hold_s)
      .def_rw("inertia_error", &QuasiStaticConfig::inertia_error)
      .def_prop_ro("elbow_torque_Nm", &QuasiStaticConfig::elbow_torque_Nm);
  // writable, and constructible empty: a test or a replay can hand the planner a reading of its own
  nb::class_<SqueezeReading>(m, "SqueezeReading", "The quasi-static path's verdict in one cycle (chain 0: none)")
      .def(nb::init<>())
      .def_rw("loaded", &SqueezeReading::loaded)
      .def_rw("chain", &SqueezeReading::chain)
      .def_rw("opening_torque", &SqueezeReading::opening_torque)
      .def_rw("residual", &SqueezeReading::residual)
      .def_rw("consistent", &SqueezeReading::consistent)
      .def_rw("squeeze_N", &SqueezeReading::squeeze_N)
      .def_rw("closed_since_onset", &SqueezeReading::closed_since_onset)
      .def_rw("free", &SqueezeReading::free)
      .def_rw("rest_near", &SqueezeReading::rest_near)
      .def_rw("above_floor", &SqueezeReading::above_floor);
  nb::class_<QuasiStaticPath>(m, "QuasiStaticPath")
      .def(nb::init<const QuasiStaticConfig&>(), "config"_a)
      .def("reset", &QuasiStaticPath::reset)
      .def(
          "update",
          [](QuasiStaticPath& q, const Vec3& F_hat, const ModelState& st, std::optional<Vec3> xdd_d, double h) {
            return xdd_d ? q.update(F_hat, st, *xdd_d, h) : q.update(F_hat, st, h);
          },
          "F_hat"_a, "st"_a, "xdd_d"_a = nb::none(), nb::kw_only(), "h"_a, "h: s since the last sample")
      .def(
          "threshold",
          [](const QuasiStaticPath& q, std::optional<int> chain) {
            if (chain && (*chain < 0 || *chain >= kChains)) throw nb::index_error("chain must be 0, 1 or 2");
            return chain ? q.threshold(*chain) : q.threshold();
          },
          "chain"_a = nb::none());
}

void bind_detector(nb::module_& m) {
  nb::class_<DetectionConfig>(m, "DetectionConfig", "control.detection.DetectionSettings' fields")
      .def(nb::init<>())
      .def_rw("thresholds", &DetectionConfig::thresholds)
      .def_rw("quasi_static", &DetectionConfig::quasi_static);
  nb::class_<Detection>(m, "Detection", "What the detector says in one cycle (chain 0: none)")
      .def(nb::init<>())
      .def_rw("transient", &Detection::transient)
      .def_rw("gross", &Detection::gross)
      .def_rw("quasi_static", &Detection::quasi_static)
      .def_rw("armed", &Detection::armed)
      .def_rw("eps_r", &Detection::eps_r)
      .def_rw("eps_g", &Detection::eps_g)
      .def_rw("chain", &Detection::chain)
      .def_rw("squeeze", &Detection::squeeze)
      .def_prop_ro("detected", &Detection::detected);
  nb::class_<NoiseMonitor>(m, "NoiseMonitor", "The estimate's noise, online (detection.hpp)")
      .def(nb::init<const ThresholdConfig&, double>(), "config"_a, "dt"_a)
      .def("update", &NoiseMonitor::update, "F_hat"_a, "detected"_a, "gated"_a = true)
      .def_prop_ro("sigma", &NoiseMonitor::sigma, "N, N, Nm: 1 sigma")
      .def_prop_ro("raise_", [](const NoiseMonitor& n) { return n.raise(); })
      .def_prop_ro("warned", &NoiseMonitor::warned);
  nb::class_<Detector>(m, "Detector")
      .def(nb::init<const DetectionConfig&, double>(), "config"_a, "dt"_a)
      .def("reset", &Detector::reset)
      .def(
          "update",
          [](Detector& d, const Vec3& F_hat, const ModelState& st, const Vec3& xd_d, const Vec3& xdd_d,
             bool suspected, bool task, double h) { return d.update(F_hat, st, xd_d, xdd_d, suspected, task, h); },
          "F_hat"_a, "st"_a, "xd_d"_a, "xdd_d"_a, "suspected"_a = false, "task"_a = true, nb::kw_only(), "h"_a,
          "h: s since the last sample")
      .def_prop_ro("squeeze_threshold", [](const Detector& d) { return d.squeeze().threshold(); })
      .def_prop_ro("noise_raise", [](const Detector& d) { return d.noise().raise(); },
                   "N, N, Nm: how far the online noise raises the floor")
      .def_prop_ro("noise_sigma", [](const Detector& d) { return d.noise().sigma(); },
                   "N, N, Nm: the online noise estimate (1 sigma)")
      .def_prop_ro("noise_warned", [](const Detector& d) { return d.noise().warned(); },
                   "the noise has stayed above noise_warn_ratio x the calibrated level for noise_window_s");
}

void bind_supervisor(nb::module_& m) {
  nb::enum_<MeasurementCheck>(m, "MeasurementCheck", nb::is_arithmetic())
      .value("NEW", MeasurementCheck::kNew)
      .value("STALE", MeasurementCheck::kStale)
      .value("FAULT", MeasurementCheck::kFault);
  nb::class_<SupervisorConfig>(m, "SupervisorConfig",
                               "control.supervisor.SupervisorSettings' fields, and release_max (RELEASE_MAX)")
      .def(nb::init<>())
      .def_rw("type1_min", &SupervisorConfig::type1_min)
      .def_rw("type2_min", &SupervisorConfig::type2_min)
      .def_rw("joint_limit_margin", &SupervisorConfig::joint_limit_margin)
      .def_rw("workspace_xy", &SupervisorConfig::workspace_xy)
      .def_rw("workspace_phi", &SupervisorConfig::workspace_phi)
      .def_rw("chain_distance_min", &SupervisorConfig::chain_distance_min)
      .def_rw("encoder_jump", &SupervisorConfig::encoder_jump)
      .def_rw("max_stale_cycles", &SupervisorConfig::max_stale_cycles)
      .def_rw("torque_readback_factor", &SupervisorConfig::torque_readback_factor)
      .def_rw("brake_damping", &SupervisorConfig::brake_damping)
      .def_rw("release_damping", &SupervisorConfig::release_damping)
      .def_rw("zero_g_damping_s", &SupervisorConfig::zero_g_damping_s)
      .def_rw("wall_band_xy", &SupervisorConfig::wall_band_xy)
      .def_rw("wall_band_phi", &SupervisorConfig::wall_band_phi)
      .def_rw("wall_band_joint", &SupervisorConfig::wall_band_joint)
      .def_rw("wall_stiffness", &SupervisorConfig::wall_stiffness)
      .def_rw("wall_joint_stiffness", &SupervisorConfig::wall_joint_stiffness)
      .def_rw("cycle_budget_s", &SupervisorConfig::cycle_budget_s)
      .def_prop_rw(
          "overrun", [](const SupervisorConfig& c) { return std::string(c.overrun == OverrunPolicy::kTrip ? "trip" : "count"); },
          [](SupervisorConfig& c, const std::string& v) {
            if (v != "trip" && v != "count") throw nb::value_error("overrun must be 'trip' or 'count'");
            c.overrun = v == "trip" ? OverrunPolicy::kTrip : OverrunPolicy::kCount;
          })
      .def_rw("imu_max_age_s", &SupervisorConfig::imu_max_age_s)
      .def_rw("release_max", &SupervisorConfig::release_max);
  m.def("safe_state_of", &safe_state_of, "fault"_a, "the safe state of a fault (TASK: none, for NONE)");
  nb::class_<Trip>(m, "Trip", "A trip: its fault, time and the numbers its message names")
      .def(nb::init<>())
      .def_rw("fault", &Trip::fault)
      .def_rw("t", &Trip::t)
      .def_rw("value", &Trip::value)
      .def_rw("limit", &Trip::limit)
      .def_rw("qa", &Trip::qa)
      .def_rw("qp", &Trip::qp)
      .def_rw("tau", &Trip::tau)
      .def_rw("x", &Trip::x)
      .def_rw("x_limit", &Trip::x_limit)
      .def_rw("imu", &Trip::imu)
      .def_rw("status", &Trip::status)
      .def_rw("fk_step", &Trip::fk_step);
  nb::class_<Supervisor>(m, "Supervisor")
      .def(nb::init<const Robot&, const SupervisorConfig&>(), "robot"_a, "config"_a, nb::keep_alive<1, 2>())
      .def("reset", &Supervisor::reset)
      .def_prop_ro("tripped", &Supervisor::tripped)
      .def_prop_ro("fault", &Supervisor::fault)
      .def_prop_ro("safe_state", &Supervisor::safe_state)
      .def_prop_ro("trip_record", [](const Supervisor& s) { return s.trip_record(); })
      .def_prop_ro("overruns", &Supervisor::overruns)
      .def_prop_ro("stale", &Supervisor::stale)
      .def_prop_ro("last_command",
                   [](const Supervisor& s) {
                     return s.has_last_command() ? std::optional<Command>(s.last_command()) : std::nullopt;
                   })
      .def("trip", nb::overload_cast<Fault, double>(&Supervisor::trip), "fault"_a, "t"_a)
      .def("check_measurement", &Supervisor::check_measurement, "m"_a, "imu_required"_a = false)
      .def("check_imu", &Supervisor::check_imu, "m"_a, "t"_a)
      .def("check_model", &Supervisor::check_model, "st"_a, "t"_a)
      .def("check_state", &Supervisor::check_state, "st"_a, "t"_a)
      .def(
          "state_violation",
          [](const Supervisor& s, const ModelState& st) {
            Trip d;
            const Fault f = s.state_violation(st, d);
            return std::make_tuple(f, d);
          },
          "st"_a)
      .def("check_torque", &Supervisor::check_torque, "tau"_a, "st"_a, "t"_a, "qd_a"_a)
      .def("check_overrun", &Supervisor::check_overrun, "duration_s"_a, "cmd"_a)
      .def(
          "safe_torque",
          [](const Supervisor& s, const ModelState* st, const Vec3& qd_a, std::optional<Vec3> release) {
            return s.safe_torque(st, qd_a, release ? &*release : nullptr);
          },
          "st"_a.none(), "qd_a"_a, "release"_a = nb::none());
}

void bind_braking(nb::module_& m) {
  nb::class_<BrakeReleaseConfig>(m, "BrakeReleaseConfig",
                                 "control.controller's RELEASE_FILTER_S, RELEASE_DONE_N and ReactionSettings.rest_speed")
      .def(nb::init<>())
      .def_rw("release_filter_s", &BrakeReleaseConfig::release_filter_s)
      .def_rw("release_done_N", &BrakeReleaseConfig::release_done_N)
      .def_rw("rest_speed", &BrakeReleaseConfig::rest_speed);
  nb::class_<BrakeRelease>(m, "BrakeRelease")
      .def(nb::init<const BrakeReleaseConfig&>(), "config"_a)
      .def("reset", &BrakeRelease::reset)
      .def(
          "update",
          [](BrakeRelease& b, const Vec3& F_hat, const Detection& det, const Vec3& xd, double h) {
            Vec3 release;
            return b.update(F_hat, det, xd, h, release) ? std::optional<Vec3>(release) : std::nullopt;
          },
          "F_hat"_a, "det"_a, "xd"_a, "h"_a)
      .def_prop_ro("chain", &BrakeRelease::chain);
  nb::class_<SampleClockConfig>(m, "SampleClockConfig", "ControllerSettings.dt and SupervisorSettings.max_stale_cycles")
      .def(nb::init<>())
      .def_rw("dt", &SampleClockConfig::dt)
      .def_rw("max_stale_cycles", &SampleClockConfig::max_stale_cycles);
  nb::class_<SampleClock>(m, "SampleClock")
      .def(nb::init<const SampleClockConfig&>(), "config"_a)
      .def("reset", &SampleClock::reset)
      .def("elapsed", &SampleClock::elapsed, "t"_a);
}

}  // namespace

void bind_detection(nb::module_& m) {
  bind_thresholds(m);
  bind_squeeze(m);
  bind_detector(m);
  bind_supervisor(m);
  bind_braking(m);
}

}  // namespace parasafe::bindings
