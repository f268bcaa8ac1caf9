// Bindings of the cycle's pieces that Python still calls one by one (impedance law, chain hypotheses).
#include <nanobind/eigen/dense.h>
#include <nanobind/stl/tuple.h>

#include "bindings.hpp"
#include "parasafe/chain.hpp"
#include "parasafe/impedance.hpp"

namespace nb = nanobind;
using namespace nb::literals;

namespace parasafe::bindings {

void bind_control(nb::module_& m) {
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
