// A value held at its peak and decaying: held <- max(value, held decay), decay = exp(-h / tau) over
// a step of h s (tau 0: not held). The thresholds' motion term and the planner's watch hold theirs.
#pragma once

#include <algorithm>
#include <cmath>

namespace parasafe {

inline double hold_decay(double h, double tau) { return tau > 0.0 && h >= 0.0 ? std::exp(-h / tau) : 0.0; }

inline double peak_hold(double value, double held, double decay) { return std::max(value, held * decay); }

}  // namespace parasafe
