// Bindings of the model (model.hpp): arrays in, arrays out (copies); Python's parasafe.model
// validates the arguments and turns status codes into errors.
#include <nanobind/eigen/dense.h>
#include <nanobind/stl/tuple.h>

#include "bindings.hpp"
#include "parasafe/model.hpp"

namespace nb = nanobind;
using namespace nb::literals;

namespace parasafe::bindings {

namespace {
Robot robot_from(const Mat32& base_joints, const Mat32& platform_joints, const Vec3& psi, const Vec3& l1,
                 const Vec3& l2, const Vec3& elbow, const Vec3& m1, const Vec3& m2, const Vec3& c1, const Vec3& c2,
                 const Vec3& i1, const Vec3& i2, double m_platform, double i_platform, const Vec3& gravity,
                 const Vec3& active_viscous, const Vec3& active_coulomb, const Vec3& passive_viscous,
                 const Vec3& passive_coulomb, double qa_min, double qa_max, double torque_limit) {
  RobotParams p;
  p.base_joints = base_joints;
  p.platform_joints = platform_joints;
  p.psi = psi;
  p.l1 = l1;
  p.l2 = l2;
  p.elbow = elbow;
  p.m1 = m1;
  p.m2 = m2;
  p.c1 = c1;
  p.c2 = c2;
  p.i1 = i1;
  p.i2 = i2;
  p.m_platform = m_platform;
  p.i_platform = i_platform;
  p.gravity = gravity;
  p.active_viscous = active_viscous;
  p.active_coulomb = active_coulomb;
  p.passive_viscous = passive_viscous;
  p.passive_coulomb = passive_coulomb;
  p.qa_min = qa_min;
  p.qa_max = qa_max;
  p.torque_limit = torque_limit;
  return make_robot(p);
}
}  // namespace

void bind_model(nb::module_& m) {
  nb::enum_<Status>(m, "Status", nb::is_arithmetic())
      .value("OK", Status::kOk)
      .value("UNREACHABLE", Status::kUnreachable)
      .value("SINGULAR1", Status::kSingular1)
      .value("SINGULAR2", Status::kSingular2)
      .value("NO_CONVERGENCE", Status::kNoConvergence)
      .value("WRONG_MODE", Status::kWrongMode)
      .value("WRONG_ASSEMBLY", Status::kWrongAssembly);
  m.attr("TYPE1_SINGULAR") = kType1Singular;
  m.attr("TYPE2_SINGULAR") = kType2Singular;
  m.attr("FK_MAX_ITER") = kFkMaxIter;
  m.attr("COULOMB_SMOOTHING") = kCoulombSmoothing;

  nb::class_<ChainPoints>(m, "ChainPoints", "Link directions and points of the three chains (each (3, 2), chain i in row i - 1)")
      .def_ro("u1", &ChainPoints::u1)
      .def_ro("u2", &ChainPoints::u2)
      .def_ro("n1", &ChainPoints::n1)
      .def_ro("n2", &ChainPoints::n2)
      .def_ro("B", &ChainPoints::B)
      .def_ro("C", &ChainPoints::C);

  nb::class_<ModelState>(m, "ModelState", "One cycle's model (model_update)")
      .def_ro("status", &ModelState::status)
      .def_ro("fk_step", &ModelState::fk_step)
      .def_ro("fk_iterations", &ModelState::fk_iterations)
      .def_ro("qa", &ModelState::qa)
      .def_ro("q", &ModelState::q)
      .def_ro("x", &ModelState::x)
      .def_ro("xd", &ModelState::xd)
      .def_ro("J_qx", &ModelState::J_qx)
      .def_ro("J_xqa", &ModelState::J_xqa)
      .def_ro("M", &ModelState::M)
      .def_ro("C", &ModelState::C)
      .def_ro("g", &ModelState::g)
      .def_ro("F_fr", &ModelState::F_fr)
      .def_ro("type1", &ModelState::type1)
      .def_ro("type1_min", &ModelState::type1_min)
      .def_ro("type2", &ModelState::type2)
      .def_ro("chains", &ModelState::chains);

  nb::class_<Robot>(m, "Robot", "The model's constants of one planar 3-RRR robot")
      .def(nb::new_(&robot_from), "base_joints"_a, "platform_joints"_a, "psi"_a, "l1"_a, "l2"_a, "elbow"_a, "m1"_a,
           "m2"_a, "c1"_a, "c2"_a, "i1"_a, "i2"_a, "m_platform"_a, "i_platform"_a, "gravity"_a, "active_viscous"_a,
           "active_coulomb"_a, "passive_viscous"_a, "passive_coulomb"_a, "qa_min"_a, "qa_max"_a, "torque_limit"_a)
      .def_prop_ro("assembly", [](const Robot& r) { return r.assembly; })
      .def_prop_ro("b_norm", [](const Robot& r) { return r.b_norm; })
      .def_prop_ro("torque_limit", [](const Robot& r) { return r.p.torque_limit; })
      .def_prop_ro("base_joints", [](const Robot& r) { return r.p.base_joints; })
      .def_prop_ro("platform_joints", [](const Robot& r) { return r.p.platform_joints; })
      .def_prop_ro("psi", [](const Robot& r) { return r.p.psi; })
      .def_prop_ro("l1", [](const Robot& r) { return r.p.l1; })
      .def_prop_ro("l2", [](const Robot& r) { return r.p.l2; })
      .def("inverse_kinematics",
           [](const Robot& r, const Vec3& x) {
             Vec9 q = Vec9::Zero();
             int chain = -1;
             const Status s = inverse_kinematics(r, x, q, chain);
             return nb::make_tuple(s, q, chain);
           })
      .def("forward_kinematics",
           [](const Robot& r, const Vec3& qa, const Vec3& x0) {
             Vec3 x;
             Vec9 q = Vec9::Zero();
             int it = 0;
             double step = 0.0;
             const Status s = forward_kinematics(r, qa, x0, x, q, it, step);
             return nb::make_tuple(s, x, q, it, step);
           })
      .def("fk_seed", [](const Robot& r, const Vec9& q_guess) { return fk_seed(r, q_guess); })
      .def("reduced_constraints",
           [](const Robot& r, const Vec3& qa, const Vec3& x) {
             Vec3 delta, d_dqa;
             Mat3 d_dx;
             reduced_constraints(r, qa, x, delta, d_dx, d_dqa);
             return nb::make_tuple(delta, d_dx, d_dqa);
           })
      .def("type2_measure", [](const Robot& r, const Vec3& qa, const Vec3& x) { return type2_measure(r, qa, x); })
      .def("jacobian_x_qa",
           [](const Robot& r, const Vec3& qa, const Vec3& x) {
             Mat3 J;
             double measure = 0.0;
             const Status s = jacobian_x_qa(r, qa, x, J, measure);
             return nb::make_tuple(s, J, measure);
           })
      .def("chain_points", [](const Robot& r, const Vec9& q) { return chain_points(r, q); })
      .def("jacobian_q_x",
           [](const Robot& r, const Vec9& q, double phi) {
             Mat93 J;
             const double worst = jacobian_q_x(r, chain_points(r, q), phi, J);
             return nb::make_tuple(J, worst);
           })
      .def("jacobian_q_x_dot",
           [](const Robot& r, const Vec9& q, double phi, const Mat93& J, const Vec3& xd) {
             return jacobian_q_x_dot(r, chain_points(r, q), phi, J, xd);
           })
      .def("mass_matrix", [](const Robot& r, const Vec9& q, const Mat93& J) { return mass_matrix(r, q, J); })
      .def("coriolis_matrix", [](const Robot& r, const Vec9& q, const Mat93& J, const Mat93& Jd,
                                 const Vec3& xd) { return coriolis_matrix(r, q, J, Jd, xd); })
      .def("gravity", [](const Robot& r, const Vec9& q, const Mat93& J) { return gravity(r, chain_points(r, q), J); })
      .def("friction", [](const Robot& r, const Mat93& J, const Vec3& xd,
                          double smoothing) { return friction(r, J, xd, smoothing); },
           "J"_a, "xd"_a, "smoothing"_a = kCoulombSmoothing)
      .def("min_chain_distance", [](const Robot& r, const Vec9& q) { return min_chain_distance(r, chain_points(r, q)); })
      .def("link_point",
           [](const Robot& r, const Vec9& q, int chain, int link, double s) {
             return link_point(r, chain_points(r, q), chain, link, s);
           })
      .def("contact_jacobian",
           [](const Robot& r, const Vec9& q, const Mat93& J, int chain, int link, double s) {
             return contact_jacobian(r, chain_points(r, q), J, chain, link, s);
           })
      .def("model_update",
           [](const Robot& r, const Vec3& qa, const Vec3& qd_a, const Vec3& x0) {
             ModelState s;
             model_update(r, qa, qd_a, x0, s);
             return s;
           });
  m.def("wrap_angle", &wrap_angle);
  m.def("pose_from_points", &pose_from_points);
  m.def("point_segment_distance", &point_segment_distance);
  m.def("segment_segment_distance", &segment_segment_distance);
}

}  // namespace parasafe::bindings
