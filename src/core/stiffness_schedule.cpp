#include "parasafe/stiffness_schedule.hpp"

#include <algorithm>
#include <limits>

namespace parasafe {

StiffnessSchedule::StiffnessSchedule(const StiffnessScheduleConfig& config, const Vec3& K) : config_(config) {
  reset(K);
}

void StiffnessSchedule::reset(const Vec3& K) {
  from_ = K;
  to_ = K;
  t0_ = -std::numeric_limits<double>::infinity();
}

void StiffnessSchedule::set(const Vec3& K_new, double t) {
  from_ = at(t);
  to_ = K_new;
  t0_ = t;
}

Vec3 StiffnessSchedule::at(double t) const {
  if (config_.blend <= 0.0) return to_;
  const double s = std::min(std::max((t - t0_) / config_.blend, 0.0), 1.0);
  return from_ + s * (to_ - from_);
}

}  // namespace parasafe
