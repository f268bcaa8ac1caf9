// Bindings of the cycle's pieces that Python still calls one by one (impedance law, chain hypotheses).
#include <nanobind/eigen/dense.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/tuple.h>

#include <cstddef>

#include "bindings.hpp"
#include "parasafe/chain.hpp"
#include "parasafe/impedance.hpp"
#include "parasafe/trajectory.hpp"
#include "parasafe/transitions.hpp"

namespace nb = nanobind;
using namespace nb::literals;

namespace parasafe::bindings {

namespace {
using Array = nb::ndarray<const double, nb::c_contig, nb::device::cpu>;

// The trajectory of control/trajectory.py's Segments (its arrays per degree of freedom).
Trajectory trajectory_from(double start_time, double duration, const Mat3& initial, const Vec3& target,
                           const Vec3& origin, const Vec3& delta, const Array& brake_duration, const Array& brake_t,
                           const Array& brake_pvaj, const Array& t, const Array& pvaj, const Array& final_pva) {
  Trajectory tr;
  tr.start_time = start_time;
  tr.duration = duration;
  tr.initial_p = initial.row(0).transpose();
  tr.initial_v = initial.row(1).transpose();
  tr.initial_a = initial.row(2).transpose();
  tr.target = target;
  tr.origin = origin;
  tr.delta = delta;
  const std::size_t n = brake_duration.size();
  if (n != 0 && n != 1 && n != 3) throw nb::value_error("a trajectory has 0, 1 or 3 degrees of freedom");
  if (brake_t.size() != 2 * n || brake_pvaj.size() != 8 * n || t.size() != 7 * n || pvaj.size() != 28 * n ||
      final_pva.size() != 3 * n)
    throw nb::value_error("segment arrays of inconsistent sizes");
  tr.n_dof = static_cast<int>(n);
  for (std::size_t d = 0; d < n; ++d) {
    DofProfile& p = tr.dof[d];
    p.brake_duration = brake_duration.data()[d];
    for (int i = 0; i < kBrakePhases; ++i) {
      p.brake_t[i] = brake_t.data()[2 * d + i];
      for (int k = 0; k < 4; ++k) p.brake_pvaj[i][k] = brake_pvaj.data()[8 * d + 4 * i + k];
    }
    for (int i = 0; i < kProfilePhases; ++i) {
      p.t[i] = t.data()[7 * d + i];
      for (int k = 0; k < 4; ++k) p.pvaj[i][k] = pvaj.data()[28 * d + 4 * i + k];
    }
    for (int k = 0; k < 3; ++k) p.final_pva[k] = final_pva.data()[3 * d + k];
  }
  return tr;
}
nb::list list_of(const double* v, int n) {
  nb::list out;
  for (int i = 0; i < n; ++i) out.append(v[i]);
  return out;
}

nb::tuple phases_of(const Trajectory& tr) {
  nb::list initial, brake_duration, brake_t, brake_pvaj, t, pvaj, final_pva;
  for (const Vec3* row : {&tr.initial_p, &tr.initial_v, &tr.initial_a}) initial.append(list_of(row->data(), 3));
  for (int d = 0; d < tr.n_dof; ++d) {
    const DofProfile& p = tr.dof[d];
    brake_duration.append(p.brake_duration);
    brake_t.append(list_of(p.brake_t, kBrakePhases));
    nb::list bp, pp;
    for (int i = 0; i < kBrakePhases; ++i) bp.append(list_of(p.brake_pvaj[i], 4));
    for (int i = 0; i < kProfilePhases; ++i) pp.append(list_of(p.pvaj[i], 4));
    brake_pvaj.append(bp);
    t.append(list_of(p.t, kProfilePhases));
    pvaj.append(pp);
    final_pva.append(list_of(p.final_pva, 3));
  }
  return nb::make_tuple(initial, list_of(tr.origin.data(), 3), list_of(tr.delta.data(), 3), brake_duration, brake_t,
                        brake_pvaj, t, pvaj, final_pva);
}
}  // namespace

void bind_control(nb::module_& m) {
  nb::class_<Trajectory>(m, "Trajectory", "A jerk-limited trajectory as phases of constant jerk (trajectory.hpp)")
      .def(nb::new_(&trajectory_from), "start_time"_a, "duration"_a, "initial"_a, "target"_a, "origin"_a, "delta"_a,
           "brake_duration"_a, "brake_t"_a, "brake_pvaj"_a, "t"_a, "pvaj"_a, "final"_a)
      .def_ro("start_time", &Trajectory::start_time)
      .def_ro("duration", &Trajectory::duration)
      .def_ro("target", &Trajectory::target)
      .def_ro("n_dof", &Trajectory::n_dof)
      .def_prop_ro("end_time", &Trajectory::end_time)
      .def(
          "at",
          [](const Trajectory& tr, double t) {
            Vec3 p, v, a;
            tr.at(t, p, v, a);
            return nb::make_tuple(p, v, a);
          },
          "t"_a, "(position, velocity, acceleration) at absolute time t")
      .def("phases", &phases_of,
           "the arrays of control.trajectory.Segments, as nested lists: (initial, origin, delta, brake_duration, "
           "brake_t, brake_pvaj, t, pvaj, final)");
  nb::class_<MotionLimits>(m, "MotionLimits", "Per-axis limits (x, y, phi) of a jerk-limited trajectory")
      .def(nb::init<>())
      .def("__init__",
           [](MotionLimits* l, const Vec3& v, const Vec3& a, const Vec3& j) { new (l) MotionLimits{v, a, j}; },
           "velocity"_a, "acceleration"_a, "jerk"_a)
      .def_rw("velocity", &MotionLimits::velocity)
      .def_rw("acceleration", &MotionLimits::acceleration)
      .def_rw("jerk", &MotionLimits::jerk);
  m.def(
      "reaction_trajectory",
      [](const Vec3& p0, const Vec3& v0, const Vec3& a0, const Vec3& target, const MotionLimits& limits,
         double t0) -> std::optional<Trajectory> {
        Trajectory tr;
        if (!reaction_trajectory(p0, v0, a0, target, limits, t0, tr)) return std::nullopt;
        return tr;
      },
      "p0"_a, "v0"_a, "a0"_a, "target"_a, "limits"_a, "t0"_a,
      "Algorithm 1 line 21 by Ruckig's C++ library (trajectory.hpp); None when Ruckig finds no trajectory");
  m.def(
      "return_on_line",
      [](const Vec3& p0, const Vec3& v0, const Vec3& a0, const MotionLimits& limits, double t0,
         double return_share) -> std::optional<Trajectory> {
        Trajectory tr;
        if (!return_on_line(p0, v0, a0, limits, t0, tr, return_share)) return std::nullopt;
        return tr;
      },
      "p0"_a, "v0"_a, "a0"_a, "limits"_a, "t0"_a, "return_share"_a = 1.0,
      "The brake back (trajectory.hpp): on the line of v0 back to rest at p0; None for v0 = 0 or no trajectory");
  m.def(
      "transitions",
      []() {
        nb::list rows;
        for (std::size_t i = 0; i < kTransitionCount; ++i) {
          const Transition& tr = kTransitions[i];
          rows.append(nb::make_tuple(mode_name(tr.from), trigger_name(tr.trigger), trigger_doc(tr.trigger),
                                     action_name(tr.action), action_doc(tr.action), outcome_name(tr.outcome),
                                     mode_name(tr.to)));
        }
        return rows;
      },
      "The controller's transition table: (from, trigger, trigger's guard, action, what the action does, "
      "outcome, to) per row, in the order the core tries them");
  m.def("hold", &hold, "p"_a, "t0"_a);
  m.def("braking", &braking, "t0"_a, "p0"_a, "v0"_a, "a0"_a, "decel"_a);
  m.def("solve3", [](const Mat3& M, const Vec3& b) { return Vec3(inv3(M) * b); }, "M"_a, "b"_a,
        "x with M x = b for a 3x3 M far from singular (cofactor inverse)");
  m.def("sqrtm_spd", &sqrtm_spd, "M"_a);
  m.def("factorization_damping", &factorization_damping, "M"_a, "K"_a, "D_xi"_a);
  m.def("impedance_force", &impedance_force, "state"_a, "K"_a, "D_xi"_a, "x_d"_a, "xd_d"_a, "xdd_d"_a);
  m.def("zero_g_force", &zero_g_force, "state"_a, "settle_time"_a);
  m.def(
      "chain_hypotheses",
      [](const Mat93& J, const Vec3& F) {
        Vec3 ta, tp, res;
        chain_hypotheses(J, F, ta, tp, res);
        return nb::make_tuple(ta, tp, res);
      },
      "J_qx"_a, "F"_a);
}

}  // namespace parasafe::bindings
