// Bindings of the core's detection pieces (filled as they are ported).
#include "bindings.hpp"

namespace nb = nanobind;

namespace parasafe::bindings {

void bind_detection(nb::module_& m) { (void)m; }

}  // namespace parasafe::bindings
