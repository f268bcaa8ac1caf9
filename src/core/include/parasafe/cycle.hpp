// What a real-time loop drives once per cycle: one measurement in, one command out. The
// controller (controller.hpp) is one; a test can plug in another.
#pragma once

#include "parasafe/io.hpp"

namespace parasafe {

class Cycle {
 public:
  virtual ~Cycle() = default;
  // One cycle: never throws, never allocates, returns within the cycle.
  virtual void step(const Measurement& measurement, Command& command) = 0;
};

}  // namespace parasafe
