// parasafe._core: the compiled real-time core (docs/core.md).
#include "bindings.hpp"

// the compiler that built the core, named with its family (__VERSION__ alone is a bare number on g++)
#if defined(__clang__)
#define PARASAFE_COMPILER "clang " __clang_version__
#elif defined(__GNUC__)
#define PARASAFE_COMPILER "g++ " __VERSION__
#else
#define PARASAFE_COMPILER "unknown"
#endif

NB_MODULE(_core, m) {
  m.doc() = "parasafe's real-time core: the 1 kHz cycle, compiled (C++17, Eigen)";
  m.attr("compiler") = PARASAFE_COMPILER;
  parasafe::bindings::bind_io(m);
  // before the parts whose classes derive from its Cycle (a cycle the real-time loop drives)
  parasafe::bindings::bind_bridge(m);
  parasafe::bindings::bind_model(m);
  parasafe::bindings::bind_control(m);
  parasafe::bindings::bind_estimation(m);
  parasafe::bindings::bind_detection(m);
  parasafe::bindings::bind_reaction(m);
  parasafe::bindings::bind_planner(m);  // after the pieces it records (Classification, Note, Executed)
  parasafe::bindings::bind_controller(m);  // last: it holds them all
}
