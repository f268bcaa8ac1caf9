#include "parasafe/features.hpp"

#include <cmath>
#include <cstring>
#include <limits>

#include "parasafe/chain.hpp"
#include "parasafe/line_of_action.hpp"

namespace parasafe {

const std::array<const char*, kFeatures> kFeatureNames = {
    "f_x",           "f_y",          "m_z",           "d_1",          "d_2",
    "d_3",           "cos_link2",    "sin_link2",     "f_axial_1",    "f_normal_1",
    "tau_active_1",  "tau_opening_1", "residual_1",   "f_axial_2",    "f_normal_2",
    "tau_active_2",  "tau_opening_2", "residual_2",   "f_axial_3",    "f_normal_3",
    "tau_active_3",  "tau_opening_3", "residual_3",   "f_axial_near", "f_normal_near",
    "tau_active_near", "tau_opening_near", "residual_near", "closing_rate_near"};

namespace {
constexpr double kUndefined = std::numeric_limits<double>::quiet_NaN();
double sign(double v) { return v > 0.0 ? 1.0 : (v < 0.0 ? -1.0 : (v == 0.0 ? 0.0 : v)); }  // NumPy's np.sign
bool valid_chain(int chain) { return chain >= 1 && chain <= kChains; }
}  // namespace

int feature_index(const char* name) {
  for (int k = 0; k < kFeatures; ++k)
    if (std::strcmp(kFeatureNames[k], name) == 0) return k;
  return -1;
}

Vec3 clamping_angle_gradient(const Mat93& J, int chain) {
  if (!valid_chain(chain)) return Vec3::Constant(kUndefined);
  const int r = 3 * (chain - 1) + 1;
  return Vec3(-J(r, 0), -J(r, 1), -J(r, 2));
}

double elbow_angle_rate(const Mat93& J, int chain) { return valid_chain(chain) ? J(3 * (chain - 1) + 1, 2) : kUndefined; }

ChainFrame chain_frame_features(const ChainPoints& c, const Vec9& q, const Mat93& J, const Vec3& F) {
  Vec3 tau_a, tau_p, residual;
  chain_hypotheses(J, F, tau_a, tau_p, residual);
  ChainFrame out;
  for (int i = 0; i < kChains; ++i) {
    double ex = c.C(i, 0) - c.B(i, 0), ey = c.C(i, 1) - c.B(i, 1);
    const double n = std::sqrt(ex * ex + ey * ey);
    ex /= n;
    ey /= n;
    const double s = sign(std::sin(q[3 * i + 1]));
    out(i, 0) = ex * F[0] + ey * F[1];
    // (C_i - B_i) x f > 0 turns link 2 about the elbow the way qp_i grows: closing for elbow = +1
    out(i, 1) = -s * (ex * F[1] - ey * F[0]);
    out(i, 2) = tau_a[i];
    out(i, 3) = -s * tau_p[i];
    out(i, 4) = residual[i];
  }
  return out;
}

Features contact_features(const ChainPoints& c, const Vec9& q, const Vec3& x, const Mat93& J, const Vec3& F,
                          const Vec3& xd) {
  const Vec3 d = coupling_distances(F, x, c.C);
  int i = 0;  // argmin d, the first of equal ones
  for (int k = 1; k < kChains; ++k)
    if (d[k] < d[i]) i = k;
  double ex = c.C(i, 0) - c.B(i, 0), ey = c.C(i, 1) - c.B(i, 1);
  const double len = std::hypot(ex, ey);
  ex /= len;
  ey /= len;
  const Vec2 n = direction(F.head<2>());
  ChainFrame chain = chain_frame_features(c, q, J, F);
  // a chain at its type-I singularity has no hypothesis: zeros, "no information"
  for (int r = 0; r < kChains; ++r)
    for (int k = 0; k < kChainFeatures; ++k)
      if (!std::isfinite(chain(r, k))) chain(r, k) = 0.0;
  Features z;
  z << F[0], F[1], F[2], d[0], d[1], d[2], ex * n[0] + ey * n[1], ex * n[1] - ey * n[0];
  for (int r = 0; r < kChains; ++r)
    for (int k = 0; k < kChainFeatures; ++k) z[kChainFramesAt + kChainFeatures * r + k] = chain(r, k);
  for (int k = 0; k < kChainFeatures; ++k) z[kNearestAt + k] = chain(i, k);
  const int row = 3 * i + 1;  // -(d q_cl,i / d x) xd = (qp_i row of J_qx) xd
  z[kClosingAt] = -(-J(row, 0) * xd[0] + -J(row, 1) * xd[1] + -J(row, 2) * xd[2]);
  return z;
}

Features contact_features(const ModelState& s, const Vec3& F) {
  return contact_features(s.chains, s.q, s.x, s.J_qx, F, s.xd);
}

}  // namespace parasafe
