#include "parasafe/line_of_action.hpp"

#include <cmath>

namespace parasafe {

namespace {
double sign(double v) { return v > 0.0 ? 1.0 : (v < 0.0 ? -1.0 : (v == 0.0 ? 0.0 : v)); }  // NumPy's np.sign
}  // namespace

Vec2 minimal_lever(const Vec2& f, double m_z) {
  const double ff = f[0] * f[0] + f[1] * f[1];
  if (ff < kFMin * kFMin) return Vec2::Zero();
  return Vec2(m_z * f[1] / ff, m_z * -f[0] / ff);
}

Vec2 direction(const Vec2& f) {
  const double n = std::hypot(f[0], f[1]);
  if (n < kFMin) return Vec2::Zero();
  return Vec2(f[0] / n, f[1] / n);
}

Vec3 coupling_distances(const Vec3& F_ext, const Vec3& x, const Mat32& C) {
  const Vec2 f = F_ext.head<2>();
  const Vec2 r = minimal_lever(f, F_ext[2]);
  const Vec2 n = direction(f);
  Vec3 d;
  for (int i = 0; i < kChains; ++i) {
    const double rx = C(i, 0) - x[0] - r[0], ry = C(i, 1) - x[1] - r[1];
    d[i] = std::abs(rx * n[1] - ry * n[0]);
  }
  return d;
}

Vec2 retraction_target(const Vec3& x, const Vec3& F_ext, double distance) {
  const Vec2 n = direction(F_ext.head<2>());
  return Vec2(x[0] + distance * n[0], x[1] + distance * n[1]);
}

double opening_target(double phi, double dqp_dphi, double gamma) { return phi - sign(dqp_dphi) * std::abs(gamma); }

}  // namespace parasafe
