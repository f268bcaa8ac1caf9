#include "parasafe/thresholds.hpp"

#include "parasafe/peak_hold.hpp"

#include <cmath>
#include <limits>

namespace parasafe {

namespace {

Vec3 motion_term(const ThresholdConfig& c, const Vec3& xd_d, const Vec3& xdd_d) {
  Vec3 m;
  for (int j = 0; j < 3; ++j) m[j] = c.accel_gain[j] * std::abs(xdd_d[j]) + c.velocity_gain[j] * std::abs(xd_d[j]);
  return m;
}

}  // namespace

Vec3 eps_r(const ThresholdConfig& c, const Vec3& xd_d, const Vec3& xdd_d) { return c.floor + motion_term(c, xd_d, xdd_d); }

Vec3 HeldThreshold::update(const Vec3& xd_d, const Vec3& xdd_d, bool hold, double h) {
  const Vec3 m = motion_term(c_, xd_d, xdd_d);
  for (int j = 0; j < 3; ++j) held_[j] = hold ? peak_hold(m[j], held_[j], hold_decay(h, c_.motion_hold_s[j])) : m[j];
  return c_.floor + held_;
}

Vec3 eps_g(const ThresholdConfig& c, const Vec3& eps_r) {
  Vec3 e;
  for (int j = 0; j < 3; ++j) {
    const double a = c.eps_g_factor * eps_r[j], b = c.eps_g_min[j];
    e[j] = (std::isnan(a) || std::isnan(b)) ? std::numeric_limits<double>::quiet_NaN() : (a < b ? b : a);
  }
  return e;
}

bool exceeds(const Vec3& F, const Vec3& eps) {
  for (int j = 0; j < 3; ++j)
    if (std::abs(F[j]) >= eps[j]) return true;
  return false;
}

}  // namespace parasafe
