// Bindings of the compiled cycle (controller.hpp): its config, filled by control/core_config.py, and
// the controller, a Cycle the real-time loop drives or Python steps (control/controller.py).
#include <nanobind/eigen/dense.h>
#include <nanobind/stl/optional.h>

#include <optional>

#include "bindings.hpp"
#include "parasafe/controller.hpp"

namespace nb = nanobind;
using namespace nb::literals;

namespace parasafe::bindings {

void bind_controller(nb::module_& m) {
  using C = ControllerConfig;
  nb::class_<C>(m, "ControllerConfig", "everything the compiled cycle reads (control/core_config.py fills it)")
      .def(nb::init<>())
      .def_rw("dt", &C::dt)
      .def_rw("K", &C::K)
      .def_rw("D_xi", &C::D_xi)
      .def_rw("velocity", &C::velocity)
      .def_rw("clock", &C::clock)
      .def_rw("estimator", &C::estimator)
      .def_rw("momentum", &C::momentum)
      .def_rw("kalman", &C::kalman)
      .def_rw("kalman_gains", &C::kalman_gains)
      .def_rw("fusion", &C::fusion)
      .def_rw("fusion_gains", &C::fusion_gains)
      .def_rw("detection", &C::detection)
      .def_rw("supervisor", &C::supervisor)
      .def_rw("release", &C::release)
      .def_rw("reaction", &C::reaction)
      .def_rw("margins", &C::margins)
      .def_rw("squeeze_lever_m", &C::squeeze_lever_m)
      .def_rw("squeeze_distance_m", &C::squeeze_distance_m)
      .def_rw("squeeze_rest_floor_Nm", &C::squeeze_rest_floor_Nm)
      .def_rw("stiffness_blend_s", &C::stiffness_blend_s);

  nb::class_<Controller, Cycle>(m, "Controller", "the whole 1 kHz cycle, compiled (controller.hpp)")
      .def(
          "__init__",
          [](Controller* c, const Robot& robot, const Trajectory& task, const ControllerConfig& config,
             nb::handle classifier) { new (c) Controller(robot, task, config, classifier_from(classifier)); },
          "robot"_a, "task"_a, "config"_a, "classifier"_a.none(), nb::keep_alive<1, 5>())
      .def("restart", &Controller::restart, "task"_a)
      .def(
          "reject",
          [](Controller& c, double t, Fault fault) {
            Command cmd;
            c.reject(t, fault, cmd);
            return cmd;
          },
          "t"_a, "fault"_a)
      .def_prop_ro("mode", &Controller::mode)
      .def_prop_ro("model",
                   [](const Controller& c) -> std::optional<ModelState> {
                     if (!c.cycle().has_model) return std::nullopt;
                     return c.cycle().model;
                   })
      .def_prop_ro("model_fresh", [](const Controller& c) { return c.cycle().model_fresh; })
      .def_prop_ro("detection",
                   [](const Controller& c) -> std::optional<Detection> {
                     if (!c.cycle().has_detection) return std::nullopt;
                     return c.cycle().detection;
                   })
      .def_prop_ro("F_hat", [](const Controller& c) { return c.cycle().F_hat; })
      .def_prop_ro("x_d", [](const Controller& c) { return c.cycle().x_d; })
      .def_prop_ro("duration_s", [](const Controller& c) { return c.cycle().duration_s; })
      .def_prop_ro("max_duration_s", [](const Controller& c) { return c.cycle().max_duration_s; })
      .def_prop_ro("max_cpu_s", [](const Controller& c) { return c.cycle().max_cpu_s; })
      .def_prop_ro("cpu_overruns", [](const Controller& c) { return c.cycle().cpu_overruns; })
      .def_prop_ro("cycles", [](const Controller& c) { return c.cycle().cycles; })
      .def_prop_ro("noise_warned", &Controller::noise_warned)
      .def_prop_ro("noise_warned_t", &Controller::noise_warned_t)
      .def_prop_ro("noise_warned_sigma", &Controller::noise_warned_sigma)
      .def_prop_ro("noise_warned_raise", &Controller::noise_warned_raise)
      .def_prop_ro("no_model", &Controller::no_model)
      .def_prop_ro("supervisor", nb::overload_cast<>(&Controller::supervisor), nb::rv_policy::reference_internal)
      .def_prop_ro("planner", &Controller::planner, nb::rv_policy::reference_internal)
      .def_prop_ro("estimator", &Controller::estimator, nb::rv_policy::reference_internal)
      .def_prop_ro("detector", &Controller::detector, nb::rv_policy::reference_internal)
      .def_prop_ro("velocity", [](const Controller& c) { return c.velocity().value(); });
}

}  // namespace parasafe::bindings
