#include "parasafe/sample_clock.hpp"

namespace parasafe {

double SampleClock::elapsed(double t) {
  const bool first = !has_last_;
  const double last = last_;
  has_last_ = true;
  last_ = t;
  if (first) return c_.dt;
  const double h = t - last, n_max = c_.max_stale_cycles + 1;
  const double low = c_.dt > h ? c_.dt : h;      // Python's max(t - last, dt)
  const double high = n_max * c_.dt;
  return high < low ? high : low;                // Python's min(., n_max dt)
}

}  // namespace parasafe
