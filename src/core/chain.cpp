#include "parasafe/chain.hpp"

#include <cmath>
#include <limits>

namespace parasafe {

void chain_hypotheses(const Mat93& J, const Vec3& F, Vec3& tau_a, Vec3& tau_p, Vec3& residual) {
  // Cramer's rule on the force rows
  for (int i = 0; i < kChains; ++i) {
    const double ax = J(3 * i, 0), ay = J(3 * i, 1), am = J(3 * i, 2);
    const double px = J(3 * i + 1, 0), py = J(3 * i + 1, 1), pm = J(3 * i + 1, 2);
    const double det = ax * py - ay * px;
    if (std::abs(det) < kChainDetMin) {
      tau_a[i] = tau_p[i] = std::numeric_limits<double>::quiet_NaN();
      residual[i] = std::numeric_limits<double>::infinity();
      continue;
    }
    const double ta = (F[0] * py - F[1] * px) / det;
    const double tp = (ax * F[1] - ay * F[0]) / det;
    tau_a[i] = ta;
    tau_p[i] = tp;
    residual[i] = F[2] - ta * am - tp * pm;
  }
}

}  // namespace parasafe
