// Bindings of the reactive planner (planner.hpp) and what it records (events.hpp): constructed from
// the Python pieces' cores (Robot, Trajectory, FnnClassifier / OracleClassifier), stepped from Python
// for tests (copies out). Python's control/events.py formats the notes.
#include <nanobind/eigen/dense.h>
#include <nanobind/stl/tuple.h>
#include <nanobind/stl/vector.h>

#include <string>
#include <vector>

#include "bindings.hpp"
#include "parasafe/planner.hpp"

namespace nb = nanobind;
using namespace nb::literals;

namespace parasafe::bindings {

ClassifierRef classifier_from(const nb::handle& c) {
  ClassifierRef ref;
  if (c.is_none()) return ref;
  if (nb::isinstance<FnnClassifier>(c))
    ref.fnn = nb::cast<const FnnClassifier*>(c);
  else if (nb::isinstance<OracleClassifier>(c))
    ref.oracle = nb::cast<const OracleClassifier*>(c);
  else
    throw nb::type_error("classifier must be a _core.FnnClassifier, a _core.OracleClassifier or None");
  return ref;
}

void bind_planner(nb::module_& m) {
  m.attr("MAX_RELEASES") = kMaxReleases;
  m.attr("MAX_HISTORY") = kMaxHistory;
  m.attr("MAX_NOTES") = kMaxNotes;
  nb::enum_<ZeroGReason>(m, "ZeroGReason", nb::is_arithmetic())
      .value("EPS_G", ZeroGReason::kEpsG)
      .value("STRATEGY", ZeroGReason::kStrategy)
      .value("PERSISTS", ZeroGReason::kPersists)
      .value("NO_OPENING", ZeroGReason::kNoOpening)
      .value("STOPPED_YIELD", ZeroGReason::kStoppedYield)
      .value("NO_TRAJECTORY", ZeroGReason::kNoTrajectory);
  nb::enum_<DetectionPath>(m, "DetectionPath", nb::is_arithmetic())
      .value("NONE", DetectionPath::kNone)
      .value("TRANSIENT", DetectionPath::kTransient)
      .value("QUASI_STATIC", DetectionPath::kQuasiStatic)
      .value("AT_REST", DetectionPath::kAtRest);
  nb::enum_<Decision>(m, "Decision", nb::is_arithmetic())
      .value("NONE", Decision::kNone)
      .value("COLLISION", Decision::kCollision)
      .value("CLAMPING", Decision::kClamping);

  nb::class_<Events>(m, "Events", "What the planner saw and did (events.hpp; NaN: never, 0: no chain)")
      .def_ro("detection_s", &Events::detection_s)
      .def_ro("detection_path", &Events::detection_path)
      .def_ro("reaction_start_s", &Events::reaction_start_s)
      .def_prop_ro("history",
                   [](const Events& e) { return std::vector<Executed>(e.history, e.history + e.n_history); })
      .def_ro("history_dropped", &Events::history_dropped)
      .def_ro("classified", &Events::classified)
      .def_ro("classification", &Events::classification)
      .def_ro("zero_g_s", &Events::zero_g_s)
      .def_ro("has_features", &Events::has_features)
      .def_prop_ro("features",
                   [](const Events& e) {
                     Features z;
                     for (int k = 0; k < kFeatureCount; ++k) z[k] = e.features[k];
                     return z;
                   })
      .def_ro("has_target", &Events::has_target)
      .def_ro("target", &Events::target)
      .def_ro("squeeze_chain", &Events::squeeze_chain)
      .def_ro("decided_as", &Events::decided_as)
      .def_ro("decided_chain", &Events::decided_chain)
      .def_ro("releases", &Events::releases)
      .def_ro("release_s", &Events::release_s)
      .def_ro("pressed_harder_s", &Events::pressed_harder_s)
      .def_ro("press_stops", &Events::press_stops)
      .def_ro("pressed_seen_N", &Events::pressed_seen_N)
      .def_ro("pressed_allowed_N", &Events::pressed_allowed_N)
      .def_ro("corrected_s", &Events::corrected_s)
      .def_ro("rest_probes", &Events::rest_probes)
      .def_ro("rest_probes_free", &Events::rest_probes_free)
      .def_prop_ro("notes", [](const Events& e) { return std::vector<Note>(e.notes, e.notes + e.n_notes); })
      .def_ro("notes_dropped", &Events::notes_dropped);

  nb::class_<PlannerOutput>(m, "PlannerOutput", "What the planner commands this cycle")
      .def_ro("x_d", &PlannerOutput::x_d)
      .def_ro("xd_d", &PlannerOutput::xd_d)
      .def_ro("xdd_d", &PlannerOutput::xdd_d)
      .def_ro("zero_g", &PlannerOutput::zero_g)
      .def_ro("K", &PlannerOutput::K)
      .def_ro("settle_s", &PlannerOutput::settle_s);

  nb::class_<Planner>(m, "Planner", "The reactive motion planner, Algorithm 1 with our additions (planner.hpp)")
      .def(
          "__init__",
          [](Planner* p, const Robot& robot, const Trajectory& task, const Vec3& K_task, const ReactionConfig& config,
             nb::handle classifier, const Margins& margins, double squeeze_lever_m, double squeeze_distance_m,
             double squeeze_rest_floor_Nm, double stiffness_blend_s) {
            if (config.max_releases < 0 || config.max_releases > kMaxReleases)
              throw nb::value_error(("reaction max_releases must be in 0.." + std::to_string(kMaxReleases) +
                                     " (ReactionSettings' bound; events.hpp sizes the records by it), got " +
                                     std::to_string(config.max_releases))
                                        .c_str());
            new (p) Planner(robot, task, K_task, config, classifier_from(classifier), margins, squeeze_lever_m,
                            squeeze_distance_m, squeeze_rest_floor_Nm, stiffness_blend_s);
          },
          "robot"_a, "task"_a, "K_task"_a, "config"_a, "classifier"_a.none(), "margins"_a, "squeeze_lever_m"_a,
          "squeeze_distance_m"_a, "squeeze_rest_floor_Nm"_a, "stiffness_blend_s"_a, nb::keep_alive<1, 2>(), nb::keep_alive<1, 6>())
      .def("reset", &Planner::reset, "task"_a)
      .def(
          "desired",
          [](const Planner& p, double t) {
            Vec3 x, v, a;
            p.desired(t, x, v, a);
            return nb::make_tuple(x, v, a);
          },
          "t"_a)
      .def(
          "step",
          [](Planner& p, double t, const Vec3& F_hat, const Detection& det, const ModelState& st) {
            return p.step(t, F_hat, det, st);
          },
          "t"_a, "F_hat"_a, "det"_a, "st"_a)
      .def_prop_ro("mode", &Planner::mode)
      .def_prop_ro("events", [](const Planner& p) { return p.events(); })
      .def_prop_ro("trajectory", [](const Planner& p) { return p.trajectory(); })
      .def_prop_ro("margins", [](const Planner& p) { return p.margins(); });
}

}  // namespace parasafe::bindings
