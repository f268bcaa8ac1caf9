// Bindings of what Algorithm 1 computes at a detection: the line of action, the classifiers'
// features and inference, the reaction targets and the elbow-opening step. Arrays in, arrays out
// (copies); Python's parasafe.contact wrappers validate the arguments and format the notes.
#include <nanobind/eigen/dense.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/tuple.h>
#include <nanobind/stl/vector.h>

#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "bindings.hpp"
#include "parasafe/classifier.hpp"
#include "parasafe/elbow_opening.hpp"
#include "parasafe/features.hpp"
#include "parasafe/line_of_action.hpp"
#include "parasafe/reactions.hpp"

namespace nb = nanobind;
using namespace nb::literals;

namespace parasafe::bindings {

namespace {
using RowsX3 = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
using FeatureRows = Eigen::Matrix<double, Eigen::Dynamic, kFeatures, Eigen::RowMajor>;

std::vector<Note> notes_of(const PlanNotes& n) { return std::vector<Note>(n.items.begin(), n.items.begin() + n.size); }

Strategy strategy_from(const std::string& name) {
  for (int k = 0; k < kStrategies; ++k)
    if (name == strategy_name(Strategy(k))) return Strategy(k);
  throw std::invalid_argument("unknown reaction strategy '" + name + "'");
}

StartFrom start_from(const std::string& name) {
  if (name == "desired") return StartFrom::kDesired;
  if (name == "actual") return StartFrom::kActual;
  throw std::invalid_argument("start_from must be 'desired' or 'actual', got '" + name + "'");
}

StepConstraints constraints_from(const RowsX3& rows, const Eigen::VectorXd& rhs) {
  if (rows.rows() != rhs.size() || rows.rows() > kMaxConstraints)
    throw std::invalid_argument("rows (m, 3) and rhs (m,) with m <= " + std::to_string(kMaxConstraints));
  StepConstraints c;
  for (Eigen::Index k = 0; k < rows.rows(); ++k) c.add(rows.row(k).transpose(), rhs[k]);
  return c;
}
}  // namespace

void bind_reaction(nb::module_& m) {
  // ---------------------------------------------------------------- line of action, features
  m.attr("F_MIN") = kFMin;
  m.def("minimal_lever", &minimal_lever, "f"_a, "m_z"_a);
  m.def("direction", &direction, "f"_a);
  m.def("coupling_distances", &coupling_distances, "F_ext"_a, "x"_a, "C"_a);
  m.def("retraction_target", &retraction_target, "x"_a, "F_ext"_a, "distance"_a);
  m.def("opening_target", &opening_target, "phi"_a, "dqp_dphi"_a, "gamma"_a);

  nb::list names;
  for (const char* n : kFeatureNames) names.append(n);
  m.attr("FEATURE_NAMES") = nb::tuple(names);
  m.attr("CHAIN_FEATURES") = kChainFeatures;
  m.attr("CHAIN_FRAMES_AT") = kChainFramesAt;
  m.attr("NEAREST_AT") = kNearestAt;
  m.attr("CLOSING_AT") = kClosingAt;
  m.def("clamping_angle_gradient", &clamping_angle_gradient, "J_qx"_a, "chain"_a);
  m.def("elbow_angle_rate", &elbow_angle_rate, "J_qx"_a, "chain"_a);
  m.def(
      "chain_frame_features",
      [](const Robot& r, const Vec9& q, const Mat93& J, const Vec3& F) {
        return chain_frame_features(chain_points(r, q), q, J, F);
      },
      "robot"_a, "q"_a, "J_qx"_a, "F"_a);
  m.def(
      "contact_features",
      [](const Robot& r, const Vec9& q, const Vec3& x, const Mat93& J, const Vec3& F, const Vec3& xd) {
        return contact_features(chain_points(r, q), q, x, J, F, xd);
      },
      "robot"_a, "q"_a, "x"_a, "J_qx"_a, "F"_a, "xd"_a);
  m.def("contact_features_of_state", nb::overload_cast<const ModelState&, const Vec3&>(&contact_features), "state"_a,
        "F"_a);

  // ---------------------------------------------------------------- classifiers
  m.attr("MAX_ACTIVATION") = kMaxActivation;
  m.attr("FNN_MAGIC") = nb::bytes(kFnnMagic, sizeof(kFnnMagic));
  m.attr("FNN_VERSION") = kFnnVersion;
  nb::list nets;
  for (const char* n : kFnnNetworkNames) nets.append(n);
  m.attr("FNN_NETWORKS") = nb::tuple(nets);
  nb::list outputs, activations;  // the names of the FnnOutput and FnnActivation codes, in code order
  outputs.append("logistic");
  outputs.append("softmax");
  activations.append("tanh");
  m.attr("FNN_OUTPUTS") = outputs;
  m.attr("FNN_ACTIVATIONS") = activations;
  m.def(
      "crc32", [](nb::bytes b) { return crc32(static_cast<const std::uint8_t*>(b.data()), b.size()); }, "data"_a,
      "zlib's CRC-32: the weights file's and every bridge packet's checksum");

  // events.hpp's Classification, Note and codes are bound here (the pieces that make them)
  nb::class_<Classification>(m, "Classification", "Algorithm 1's answer (chain 0: none)")
      .def(nb::init<>())
      .def("__init__",
           [](Classification* c, bool clamping, int chain, double p_clamping, const Vec3& p_chain) {
             new (c) Classification{clamping, chain, p_clamping, p_chain};
           },
           "clamping"_a, "chain"_a = 0, "p_clamping"_a = kNaN, "p_chain"_a = Vec3::Constant(kNaN))
      .def_rw("clamping", &Classification::clamping)
      .def_rw("chain", &Classification::chain)
      .def_rw("p_clamping", &Classification::p_clamping)
      .def_rw("p_chain", &Classification::p_chain);

  nb::enum_<FnnStatus>(m, "FnnStatus", nb::is_arithmetic())
      .value("OK", FnnStatus::kOk)
      .value("CANNOT_READ", FnnStatus::kCannotRead)
      .value("TRUNCATED", FnnStatus::kTruncated)
      .value("BAD_MAGIC", FnnStatus::kBadMagic)
      .value("BAD_VERSION", FnnStatus::kBadVersion)
      .value("BAD_CHECKSUM", FnnStatus::kBadChecksum)
      .value("TRAILING_BYTES", FnnStatus::kTrailingBytes)
      .value("BAD_NETWORK", FnnStatus::kBadNetwork)
      .value("BAD_ACTIVATION", FnnStatus::kBadActivation)
      .value("BAD_OUTPUT", FnnStatus::kBadOutput)
      .value("BAD_CLASSES", FnnStatus::kBadClasses)
      .value("UNKNOWN_FEATURE", FnnStatus::kUnknownFeature)
      .value("DUPLICATE_FEATURE", FnnStatus::kDuplicateFeature)
      .value("BAD_SHAPE", FnnStatus::kBadShape)
      .value("NON_FINITE", FnnStatus::kNonFinite)
      .value("BAD_SCALE", FnnStatus::kBadScale)
      .value("TOO_WIDE", FnnStatus::kTooWide)
      .value("TOO_LARGE", FnnStatus::kTooLarge);
  nb::class_<FnnLoad>(m, "FnnLoad", "What FnnClassifier.load found")
      .def_ro("status", &FnnLoad::status)
      .def_ro("network", &FnnLoad::network)
      .def_ro("layer", &FnnLoad::layer)
      .def_ro("detail", &FnnLoad::detail)
      .def("ok", &FnnLoad::ok);

  nb::class_<FnnClassifier>(m, "FnnClassifier", "The two networks folded into one stack (classifier.hpp)")
      .def(nb::init<>())
      .def("load", &FnnClassifier::load, "path"_a)
      .def(
          "parse",
          [](FnnClassifier& c, nb::bytes b) { return c.parse(static_cast<const std::uint8_t*>(b.data()), b.size()); },
          "data"_a)
      .def_prop_ro("loaded", &FnnClassifier::loaded)
      .def("classify", &FnnClassifier::classify, "z"_a)
      .def(
          "probabilities",
          [](const FnnClassifier& c, const FeatureRows& X) {
            const std::size_t n0 = c.classes(0).size(), n1 = c.classes(1).size();
            Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> P0(X.rows(), n0), P1(X.rows(), n1);
            for (Eigen::Index k = 0; k < X.rows(); ++k) c.probabilities(X.row(k).transpose(), &P0(k, 0), &P1(k, 0));
            return nb::make_tuple(P0, P1);
          },
          "X"_a, "per row of X (n, 29): the probabilities of both networks' classes, in classes() order")
      .def("features", &FnnClassifier::features, "network"_a)
      .def("classes", &FnnClassifier::classes, "network"_a)
      .def("n_layers", &FnnClassifier::n_layers, "network"_a);

  nb::class_<OracleClassifier>(m, "OracleClassifier", "A fixed answer (the scenario's ground truth)")
      .def("__init__", [](OracleClassifier* o, bool clamping, int chain) { new (o) OracleClassifier{clamping, chain}; },
           "clamping"_a, "chain"_a = 0)
      .def_rw("clamping", &OracleClassifier::clamping)
      .def_rw("chain", &OracleClassifier::chain)
      .def("classify", &OracleClassifier::classify);

  // ---------------------------------------------------------------- elbow opening
  m.attr("PATH_SAMPLES") = kPathSamples;
  m.attr("MAX_HALVINGS") = kMaxHalvings;
  m.attr("INCREMENT") = kIncrement;
  m.attr("LEVERS") = nb::make_tuple(kLevers[0], kLevers[1]);
  m.attr("MAX_INCREMENTS") = kMaxIncrements;
  m.attr("MAX_CONSTRAINTS") = kMaxConstraints;

  nb::class_<Margins>(m, "Margins", "The limits a reaction stays inside (Python's Margins, field by field)")
      .def(nb::init<>())
      .def_rw("type1_min", &Margins::type1_min)
      .def_rw("type2_min", &Margins::type2_min)
      .def_rw("joint_limit_margin", &Margins::joint_limit_margin)
      .def_rw("workspace_xy", &Margins::workspace_xy)
      .def_rw("workspace_phi", &Margins::workspace_phi)
      .def_rw("chain_distance_min", &Margins::chain_distance_min)
      .def_rw("step_length_max", &Margins::step_length_max)
      .def_rw("step_rotation_max", &Margins::step_rotation_max);
  m.def("with_room", &with_room, "margins"_a);

  nb::enum_<Violation>(m, "Violation", nb::is_arithmetic())
      .value("NONE", Violation::kNone)
      .value("WORKSPACE", Violation::kWorkspace)
      .value("NO_INVERSE_KINEMATICS", Violation::kNoInverseKinematics)
      .value("JOINT_LIMIT", Violation::kJointLimit)
      .value("SINGULARITY_TYPE1", Violation::kSingularityType1)
      .value("SINGULARITY_TYPE2", Violation::kSingularityType2)
      .value("SELF_COLLISION", Violation::kSelfCollision)
      .value("NO_STEP", Violation::kNoStep)
      .value("STEP_TOO_LARGE", Violation::kStepTooLarge);
  nb::enum_<NoteCode>(m, "NoteCode", nb::is_arithmetic())
      .value("ZERO_G", NoteCode::kZeroG)
      .value("NO_CHAIN_ORIENTATION_KEPT", NoteCode::kNoChainOrientationKept)
      .value("NO_CHAIN_RETRACTION", NoteCode::kNoChainRetraction)
      .value("OPENING_HALVED", NoteCode::kOpeningHalved)
      .value("NO_OPENING_INSIDE_LIMITS", NoteCode::kNoOpeningInsideLimits)
      .value("RELEASED", NoteCode::kReleased)
      .value("YIELDS_INSTEAD", NoteCode::kYieldsInstead)
      .value("NO_YIELDING_STEP", NoteCode::kNoYieldingStep)
      .value("PRESSED_HARDER", NoteCode::kPressedHarder)
      .value("CORRECTED", NoteCode::kCorrected)
      .value("BRAKED_BACK", NoteCode::kBrakedBack)
      .value("RETRACES", NoteCode::kRetraces)
      .value("PROBES", NoteCode::kProbes)
      .value("PROBE_LOADED", NoteCode::kProbeLoaded)
      .value("PROBE_FREE", NoteCode::kProbeFree);
  nb::class_<Note>(m, "Note", "A note for the log: a code and its numbers (events.hpp)")
      .def_ro("t", &Note::t)
      .def_ro("code", &Note::code)
      .def_ro("i", &Note::i)
      .def_ro("a", &Note::a)
      .def_ro("b", &Note::b);

  m.def(
      "min_norm_with_inequalities",
      [](const RowsX3& rows, const Eigen::VectorXd& rhs, const Vec3& w) -> std::optional<Vec3> {
        Vec3 dx;
        if (!min_norm_with_inequalities(constraints_from(rows, rhs), w, dx)) return std::nullopt;
        return dx;
      },
      "rows"_a, "rhs"_a, "w"_a);
  m.def(
      "opening_constraints",
      [](const Robot& r, const Vec9& q, const Vec3& x, int chain, double angle, double clearance) {
        StepConstraints c;
        const Violation v = opening_constraints(r, q, x, chain, angle, clearance, c);
        return nb::make_tuple(v, RowsX3(c.rows.topRows(c.size)), Eigen::VectorXd(c.rhs.head(c.size)));
      },
      "robot"_a, "q"_a, "x"_a, "chain"_a, "angle"_a, "clearance"_a);
  m.def(
      "linear_step",
      [](const Robot& r, const Vec9& q, const Vec3& x, int chain, double angle, double clearance, const Vec3& w) {
        Vec3 dx = Vec3::Zero();
        const Violation v = linear_step(r, q, x, chain, angle, clearance, w, dx);
        return nb::make_tuple(v, dx);
      },
      "robot"_a, "q"_a, "x"_a, "chain"_a, "angle"_a, "clearance"_a, "w"_a);
  m.def("within", &within, "robot"_a, "x"_a, "margins"_a);

  nb::class_<OpeningWork>(m, "OpeningWork", "What one opening_step did")
      .def_ro("attempts", &OpeningWork::attempts)
      .def_ro("linear_steps", &OpeningWork::linear_steps)
      .def_ro("subsets", &OpeningWork::subsets)
      .def_ro("inverse_kinematics", &OpeningWork::inverse_kinematics);
  nb::class_<OpeningStep>(m, "OpeningStep", "The elbow-opening step (found false: none within the limits)")
      .def_ro("found", &OpeningStep::found)
      .def_ro("target", &OpeningStep::target)
      .def_ro("opening", &OpeningStep::opening)
      .def_ro("link1_away", &OpeningStep::link1_away)
      .def_ro("halvings", &OpeningStep::halvings)
      .def_prop_ro("notes", [](const OpeningStep& s) { return notes_of(s.notes); })
      .def_ro("work", &OpeningStep::work);
  m.def("opening_step", &opening_step, "robot"_a, "q"_a, "x"_a, "chain"_a, "angle"_a, "clearance"_a, "margins"_a);
  nb::class_<OpeningStepper>(m, "OpeningStepper", "The elbow-opening step in slices of one attempt")
      .def(nb::init<>())
      .def("start", &OpeningStepper::start, "robot"_a, "q"_a, "x"_a, "chain"_a, "angle"_a, "clearance"_a,
           "margins"_a, nb::keep_alive<1, 2>())
      .def("step", &OpeningStepper::step)
      .def_prop_ro("done", &OpeningStepper::done)
      .def("result", [](const OpeningStepper& s) { return s.result(); });

  // ---------------------------------------------------------------- reactions
  nb::enum_<Strategy>(m, "Strategy", nb::is_arithmetic())
      .value("NONE", Strategy::kNone)
      .value("ZERO_G", Strategy::kZeroG)
      .value("RETRACTION", Strategy::kRetraction)
      .value("STRUCTURE_OPENING", Strategy::kStructureOpening)
      .value("RETRACTION_STRUCTURE_OPENING", Strategy::kRetractionStructureOpening)
      .value("ELBOW_OPENING", Strategy::kElbowOpening)
      .value("AUTO", Strategy::kAuto);
  nb::enum_<Executed>(m, "Executed", nb::is_arithmetic())
      .value("NONE", Executed::kNone)
      .value("ZERO_G", Executed::kZeroG)
      .value("RETRACTION", Executed::kRetraction)
      .value("STRUCTURE_OPENING", Executed::kStructureOpening)
      .value("RETRACTION_STRUCTURE_OPENING", Executed::kRetractionStructureOpening)
      .value("ELBOW_OPENING", Executed::kElbowOpening)
      .value("HOLD", Executed::kHold)
      .value("BRAKE_BACK", Executed::kBrakeBack)
      .value("RETRACE", Executed::kRetrace);
  m.def("strategy_name", [](Strategy s) { return std::string(strategy_name(s)); }, "strategy"_a);
  m.def("strategy_from_name", &strategy_from, "name"_a);
  m.def("executed_name", [](Executed e) { return std::string(executed_name(e)); }, "executed"_a);
  m.def("needs_chain", &needs_chain, "strategy"_a);
  m.def("reacts", &reacts, "strategy"_a);

  nb::class_<ReactionConfig>(m, "ReactionConfig", "Python's ReactionSettings, field by field")
      .def(nb::init<>())
      .def_prop_rw(
          "strategy", [](const ReactionConfig& c) { return std::string(strategy_name(c.strategy)); },
          [](ReactionConfig& c, const std::string& name) { c.strategy = strategy_from(name); })
      .def_rw("stiffness", &ReactionConfig::stiffness)
      .def_rw("distance", &ReactionConfig::distance)
      .def_rw("opening_angle", &ReactionConfig::opening_angle)
      .def_prop_rw(
          "start_from",
          [](const ReactionConfig& c) { return std::string(c.start_from == StartFrom::kDesired ? "desired" : "actual"); },
          [](ReactionConfig& c, const std::string& name) { c.start_from = start_from(name); })
      .def_rw("limits", &ReactionConfig::limits)
      .def_rw("persist_s", &ReactionConfig::persist_s)
      .def_rw("eps_g_grace_s", &ReactionConfig::eps_g_grace_s)
      .def_rw("zero_g_settle_s", &ReactionConfig::zero_g_settle_s)
      .def_rw("torque_margin", &ReactionConfig::torque_margin)
      .def_rw("return_share", &ReactionConfig::return_share)
      .def_rw("rest_probe_angle", &ReactionConfig::rest_probe_angle)
      .def_rw("rest_probe_speed", &ReactionConfig::rest_probe_speed)
      .def_rw("rest_probe_acceleration", &ReactionConfig::rest_probe_acceleration)
      .def_rw("rest_probe_share", &ReactionConfig::rest_probe_share)
      .def_rw("elbow_opening_angle", &ReactionConfig::elbow_opening_angle)
      .def_rw("elbow_opening_max", &ReactionConfig::elbow_opening_max)
      .def_rw("rest_speed", &ReactionConfig::rest_speed)
      .def_rw("clearance", &ReactionConfig::clearance)
      .def_rw("elbow_opening_step_max", &ReactionConfig::elbow_opening_step_max)
      .def_rw("elbow_opening_rotation_max", &ReactionConfig::elbow_opening_rotation_max)
      .def_rw("release_settle_s", &ReactionConfig::release_settle_s)
      .def_rw("max_releases", &ReactionConfig::max_releases)
      .def_rw("press_factor", &ReactionConfig::press_factor)
      .def_rw("press_allowance_N", &ReactionConfig::press_allowance_N)
      .def_rw("press_hold_s", &ReactionConfig::press_hold_s)
      .def_rw("brake_back", &ReactionConfig::brake_back);
  nb::class_<ReactionContext>(m, "ReactionContext", "Everything a strategy may use at the detection")
      .def(nb::init<>())
      .def_rw("t", &ReactionContext::t)
      .def_rw("F_hat", &ReactionContext::F_hat)
      .def_rw("task_pose", &ReactionContext::task_pose)
      .def_rw("distance", &ReactionContext::distance)
      .def_rw("opening_angle", &ReactionContext::opening_angle)
      .def_rw("has_classification", &ReactionContext::has_classification)
      .def_rw("classification", &ReactionContext::classification)
      .def_rw("chain", &ReactionContext::chain)
      .def_rw("squeeze", &ReactionContext::squeeze)
      .def_rw("elbow_opening_angle", &ReactionContext::elbow_opening_angle)
      .def_rw("clearance", &ReactionContext::clearance)
      .def_rw("margins", &ReactionContext::margins);
  nb::class_<ReactionPlan>(m, "ReactionPlan", "A target pose, or zero-g, and the notes")
      .def_ro("name", &ReactionPlan::name)
      .def_ro("zero_g", &ReactionPlan::zero_g)
      .def_ro("target", &ReactionPlan::target)
      .def_prop_ro("notes", [](const ReactionPlan& p) { return notes_of(p.notes); });
  m.def("plan_reaction", &plan_reaction, "strategy"_a, "robot"_a, "state"_a, "ctx"_a);
  m.def("elbow_opening_plan", &elbow_opening_plan, "robot"_a, "state"_a, "ctx"_a, "chain"_a);
  m.def("acceleration_capacity", &acceleration_capacity, "state"_a, "u"_a, "cap"_a);
  m.def("motor_limited", &motor_limited, "limits"_a, "state"_a, "torque_limit"_a, "margin"_a, "direction"_a);
}

}  // namespace parasafe::bindings
