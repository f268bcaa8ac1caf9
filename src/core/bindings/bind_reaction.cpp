// Bindings of the core's reaction pieces (filled as they are ported).
#include "bindings.hpp"

namespace nb = nanobind;

namespace parasafe::bindings {

void bind_reaction(nb::module_& m) { (void)m; }

}  // namespace parasafe::bindings
