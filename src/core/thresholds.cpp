#include "parasafe/thresholds.hpp"

#include <cmath>
#include <limits>

namespace parasafe {

Vec3 eps_r(const ThresholdConfig& c, const Vec3& xd_d, const Vec3& xdd_d) {
  Vec3 e;
  for (int j = 0; j < 3; ++j)
    e[j] = c.floor[j] + c.accel_gain[j] * std::abs(xdd_d[j]) + c.velocity_gain[j] * std::abs(xd_d[j]);
  return e;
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
