// Bindings of the core's estimation pieces (filled as they are ported).
#include "bindings.hpp"

namespace nb = nanobind;

namespace parasafe::bindings {

void bind_estimation(nb::module_& m) { (void)m; }

}  // namespace parasafe::bindings
