// The classifiers' inputs at a detection (Algorithm 1, lines 9-13; docs/classifiers.md), computed
// here once for the planner, the data set generator and training alike: the estimated wrench, the
// coupling joints' distances from its line of action (eq. 16), the force's angle to link 2 of the
// nearest chain, every chain's hypothesis in its own link-2 frame (docs/clamping.md), the nearest
// chain's again, and how fast its elbow closes.
#pragma once

#include <array>

#include "parasafe/model.hpp"

namespace parasafe {

constexpr int kChainFeatures = 5;  // per chain: f_axial, f_normal, tau_active, tau_opening, residual
// the layout of contact_features: the wrench and d (6), the link-2 angle (2), every chain's frame,
// the nearest chain's frame, its closing rate
constexpr int kChainFramesAt = 8;
constexpr int kNearestAt = kChainFramesAt + kChains * kChainFeatures;
constexpr int kClosingAt = kNearestAt + kChainFeatures;
constexpr int kFeatures = kClosingAt + 1;
using Features = Eigen::Matrix<double, kFeatures, 1>;
using ChainFrame = Eigen::Matrix<double, kChains, kChainFeatures, Eigen::RowMajor>;

// The names of contact_features' entries, in its order (Python's FEATURE_NAMES and the classifier
// file's input names are these)
extern const std::array<const char*, kFeatures> kFeatureNames;
int feature_index(const char* name);  // -1 when unknown

// d q_cl,i / d x (per m, per m, per rad) of chain 1..3: the clamping angle pi - qp_i moves with
// minus the qp_i row of J_qx (eq. 1). NaN for another chain number.
Vec3 clamping_angle_gradient(const Mat93& J_qx, int chain);
// d qp_i / d phi with the platform position held: the quantity of eq. (20). NaN for another chain.
double elbow_angle_rate(const Mat93& J_qx, int chain);

// Per chain i (row i - 1): the force f of F in chain i's link-2 frame (along link 2 from the elbow
// to C_i, and normal to it, signed so that f_normal > 0 opens the elbow), tau_a,i, the opening
// torque -sgn(sin qp_i) tau_p,i and the residual moment about C_i (N, N, Nm, Nm, Nm). A chain at
// its type-I singularity has NaN torques and an infinite residual (chain_hypotheses).
ChainFrame chain_frame_features(const ChainPoints& c, const Vec9& q, const Mat93& J_qx, const Vec3& F);

// The 29 features (kFeatureNames) of the wrench F at the configuration (q, x) moving at xd (the
// closing rate: -(d q_cl,i / d x) xd of the nearest chain; pass zeros at rest). Entries a chain's
// type-I singularity leaves undefined are 0 ("no information"): a network never sees a non-finite
// input. c = chain_points(q), J_qx at (q, x).
Features contact_features(const ChainPoints& c, const Vec9& q, const Vec3& x, const Mat93& J_qx, const Vec3& F,
                          const Vec3& xd);
// the same from one cycle's model
Features contact_features(const ModelState& s, const Vec3& F);

}  // namespace parasafe
