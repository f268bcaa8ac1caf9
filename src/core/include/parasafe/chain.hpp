// Per-chain hypotheses (docs/clamping.md): a contact on chain i's links reaches the platform as
// F = tau_a,i J_qx[qa_i, :] + tau_p,i J_qx[qp_i, :]. Solved per chain with the force rows exactly
// and the moment row left as the residual (the moment of F about the coupling joint C_i).
#pragma once

#include "parasafe/types.hpp"

namespace parasafe {

constexpr double kChainDetMin = 1e-9;  // |det| of a chain's force rows below this: its type-I singularity

// tau_a, tau_p (Nm) and residual (Nm) per chain; NaN torques and an infinite residual at a
// chain's type-I singularity
void chain_hypotheses(const Mat93& J_qx, const Vec3& F, Vec3& tau_a, Vec3& tau_p, Vec3& residual);

}  // namespace parasafe
