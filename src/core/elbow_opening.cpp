#include "parasafe/elbow_opening.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "parasafe/features.hpp"

namespace parasafe {

namespace {
constexpr double kEps = std::numeric_limits<double>::epsilon();
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kDeg = kPi / 180.0;
double sign(double v) { return v > 0.0 ? 1.0 : (v < 0.0 ? -1.0 : (v == 0.0 ? 0.0 : v)); }  // NumPy's np.sign

Vec3 cross(const Vec3& a, const Vec3& b) {
  return Vec3(a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]);
}

// The quantities every subset shares, computed once per problem: the rows scaled by W^-1, the
// Gram products r_a . W^-1 r_b (as NumPy forms them, row a times scaled row b), the squared norms
// and the pairwise cross products of the rows (for the rank test)
struct Prepared {
  const StepConstraints& c;
  Vec3 w;
  std::array<Vec3, kMaxConstraints> rw;
  double G[kMaxConstraints][kMaxConstraints];
  double sq[kMaxConstraints];
  Vec3 cr[kMaxConstraints][kMaxConstraints];  // r_a x r_b for a < b

  Prepared(const StepConstraints& cons, const Vec3& weights) : c(cons), w(weights) {
    const int m = c.size;
    for (int a = 0; a < m; ++a)
      for (int j = 0; j < 3; ++j) rw[a][j] = c.rows(a, j) / w[j];
    for (int a = 0; a < m; ++a) {
      const Vec3 ra = c.rows.row(a).transpose();
      sq[a] = ra.squaredNorm();
      for (int b = 0; b < m; ++b) {
        G[a][b] = ra[0] * rw[b][0] + ra[1] * rw[b][1] + ra[2] * rw[b][2];
        if (b > a) cr[a][b] = cross(ra, c.rows.row(b).transpose());
      }
    }
  }
};

// NumPy's matrix_rank(R_S) == K, i.e. sigma_min > 3 eps sigma_max (3 = max(K, 3)), tested on bounds
// of the singular values from R_S's minors (e_1 = |R|_F^2, e_2 = sum of the squared 2x2 minors,
// e_3 = det^2, the elementary symmetric functions of sigma^2): sigma_min^2 >= e_K / e_(K-1) and
// sigma_max^2 <= e_1. A subset NumPy's SVD test skips is skipped here too; one with sigma_min /
// sigma_max below 9 eps may be skipped besides (its minimum-norm solution is then unbounded, never
// the optimum).
template <int K>
bool full_rank(const Prepared& p, const int* S) {
  double e1 = 0.0;
  for (int a = 0; a < K; ++a) e1 += p.sq[S[a]];
  if constexpr (K == 1) {
    return e1 > 0.0;
  } else if constexpr (K == 2) {
    const double e2 = p.cr[S[0]][S[1]].squaredNorm();
    return e2 > 9.0 * kEps * kEps * e1 * e1;
  } else {
    const Vec3& c01 = p.cr[S[0]][S[1]];
    const Vec3& c02 = p.cr[S[0]][S[2]];
    const Vec3& c12 = p.cr[S[1]][S[2]];
    const double e2 = c01.squaredNorm() + c02.squaredNorm() + c12.squaredNorm();
    const double det = p.c.rows.row(S[0]).dot(c12.transpose());
    return det * det > 9.0 * kEps * kEps * e1 * e2;
  }
}

// G x = b by Gaussian elimination with partial pivoting (the LU of LAPACK's gesv, NumPy's solve)
template <int K>
void solve_partial_pivot(double (&G)[K][K], double* b, double* x) {
  for (int col = 0; col < K; ++col) {
    int piv = col;
    for (int r = col + 1; r < K; ++r)
      if (std::abs(G[r][col]) > std::abs(G[piv][col])) piv = r;
    if (piv != col) {
      for (int k = 0; k < K; ++k) std::swap(G[col][k], G[piv][k]);
      std::swap(b[col], b[piv]);
    }
    for (int r = col + 1; r < K; ++r) {
      const double f = G[r][col] / G[col][col];
      for (int k = col + 1; k < K; ++k) G[r][k] -= f * G[col][k];
      b[r] -= f * b[col];
    }
  }
  for (int r = K - 1; r >= 0; --r) {
    double s = b[r];
    for (int k = r + 1; k < K; ++k) s -= G[r][k] * x[k];
    x[r] = s / G[r][r];
  }
}

// argmin |dx|_W subject to R_S dx = b_S (W = diag(w)): dx = W^-1 R^T (R W^-1 R^T)^-1 b, the K x K
// system solved by LU with partial pivoting
template <int K>
bool min_norm_subset(const Prepared& p, const int* S, Vec3& dx) {
  if (!full_rank<K>(p, S)) return false;
  Eigen::Matrix<double, K, 1> b, lambda;
  for (int a = 0; a < K; ++a) b[a] = p.c.rhs[S[a]];
  double G[K][K];
  for (int a = 0; a < K; ++a)
    for (int k = 0; k < K; ++k) G[a][k] = p.G[S[a]][S[k]];
  solve_partial_pivot<K>(G, b.data(), lambda.data());
  for (int j = 0; j < 3; ++j) {
    double s = 0.0;
    for (int a = 0; a < K; ++a) s += p.rw[S[a]][j] * lambda[a];
    dx[j] = s;
  }
  return true;
}

bool feasible(const StepConstraints& c, const Vec3& dx) {
  for (int k = 0; k < c.size; ++k) {
    const double lhs = c.rows(k, 0) * dx[0] + c.rows(k, 1) * dx[1] + c.rows(k, 2) * dx[2];
    if (!(lhs >= c.rhs[k] - 1e-12 * (1.0 + std::abs(c.rhs[k])))) return false;
  }
  return true;
}

struct Best {
  Vec3 dx = Vec3::Zero();
  double norm = kInf;
  bool found = false;
};

template <int K>
void try_subset(const Prepared& p, const int* S, Best& best, int* subsets) {
  Vec3 dx;
  if (subsets != nullptr) ++*subsets;
  if (!min_norm_subset<K>(p, S, dx)) return;
  const Vec3& w = p.w;
  const double norm = dx[0] * (w[0] * dx[0]) + dx[1] * (w[1] * dx[1]) + dx[2] * (w[2] * dx[2]);
  if (norm < best.norm && feasible(p.c, dx)) {
    best.dx = dx;
    best.norm = norm;
    best.found = true;
  }
}

Violation followed_step(const Robot& r, const Vec3& x, int chain, double angle, double clearance, const Vec3& w,
                        Vec3& step, OpeningWork& work) {
  // the step in increments of at most kIncrement of opening, each the linear solution at the pose
  // reached so far (on this bench a 5 deg opening takes 10-15 deg of rotation, over which the
  // first-order solution is off by a factor of two)
  Vec3 xi = x;
  Vec9 q0 = Vec9::Zero();
  int failed = -1;
  ++work.inverse_kinematics;
  if (inverse_kinematics(r, xi, q0, failed) != Status::kOk) return Violation::kNoInverseKinematics;
  Vec3 whole;
  ++work.linear_steps;
  Violation v = linear_step(r, q0, xi, chain, angle, clearance, w, whole, &work.subsets);
  if (v != Violation::kNone) return v;
  // as many increments as the whole step opens the elbow (the faces may ask for more than dq)
  Mat93 J;
  jacobian_q_x(r, chain_points(r, q0), xi[2], J);  // regular: linear_step succeeded at q0
  const Vec3 g = clamping_angle_gradient(J, chain);
  const double opening = g[0] * whole[0] + g[1] * whole[1] + g[2] * whole[2];
  const double increments = std::ceil(std::max(angle, opening) / kIncrement);
  if (!(increments <= kMaxIncrements)) return Violation::kStepTooLarge;
  const int n = std::max(1, int(increments));
  for (int k = 0; k < n; ++k) {
    Vec9 q = Vec9::Zero();
    ++work.inverse_kinematics;
    if (inverse_kinematics(r, xi, q, failed) != Status::kOk) return Violation::kNoInverseKinematics;
    Vec3 dx;
    ++work.linear_steps;
    v = linear_step(r, q, xi, chain, angle / n, clearance / n, w, dx, &work.subsets);
    if (v != Violation::kNone) return v;
    xi = xi + dx;
  }
  step = xi - x;
  return Violation::kNone;
}

}  // namespace

Margins with_room(const Margins& m) {
  Margins r;
  r.type1_min = 1.25 * m.type1_min;
  r.type2_min = 1.25 * m.type2_min;
  r.joint_limit_margin = m.joint_limit_margin + 3.0 * kDeg;
  r.workspace_xy = 0.9 * m.workspace_xy;
  r.workspace_phi = 0.9 * m.workspace_phi;
  r.chain_distance_min = m.chain_distance_min + 0.01;
  r.step_length_max = m.step_length_max;
  r.step_rotation_max = m.step_rotation_max;
  return r;
}

bool StepConstraints::add(const Vec3& row, double b) {
  if (size >= kMaxConstraints) return false;
  rows.row(size) = row.transpose();
  rhs[size] = b;
  ++size;
  return true;
}

bool min_norm_with_inequalities(const StepConstraints& c, const Vec3& w, Vec3& dx, int* subsets) {
  const Prepared p(c, w);
  Best best;
  const int m = c.size;
  int S[kMaxActive];
  for (S[0] = 0; S[0] < m; ++S[0]) try_subset<1>(p, S, best, subsets);
  for (S[0] = 0; S[0] < m; ++S[0])
    for (S[1] = S[0] + 1; S[1] < m; ++S[1]) try_subset<2>(p, S, best, subsets);
  for (S[0] = 0; S[0] < m; ++S[0])
    for (S[1] = S[0] + 1; S[1] < m; ++S[1])
      for (S[2] = S[1] + 1; S[2] < m; ++S[2]) try_subset<3>(p, S, best, subsets);
  if (best.found) dx = best.dx;
  return best.found;
}

Violation opening_constraints(const Robot& r, const Vec9& q, const Vec3& x, int chain, double angle, double clearance,
                              StepConstraints& c) {
  c.size = 0;
  if (chain < 1 || chain > kChains) return Violation::kNoInverseKinematics;
  const ChainPoints cp = chain_points(r, q);
  Mat93 J;
  if (jacobian_q_x(r, cp, x[2], J) < kType1Singular) return Violation::kNoInverseKinematics;
  const int i = chain - 1;
  const double ax = r.p.base_joints(i, 0) - cp.B(i, 0), ay = r.p.base_joints(i, 1) - cp.B(i, 1);
  const double bx = cp.C(i, 0) - cp.B(i, 0), by = cp.C(i, 1) - cp.B(i, 1);
  const double l1 = std::sqrt(ax * ax + ay * ay), l2 = std::sqrt(bx * bx + by * by);
  const Vec2 e1(ax / l1, ay / l1), e2(bx / l2, by / l2);
  const double s = sign(e1[0] * e2[1] - e1[1] * e2[0]);
  // the links' normals pointing into the elbow (towards the other link)
  const Vec2 n1(s * -e1[1], s * e1[0]), n2(-s * -e2[1], -s * e2[0]);
  c.add(clamping_angle_gradient(J, chain), angle);
  for (int link = 1; link <= 2; ++link) {
    const Vec2& n = link == 1 ? n1 : n2;
    const double length = link == 1 ? l1 : l2;
    for (double lever : kLevers) {
      const double frac = link == 1 ? 1.0 - lever / length : lever / length;
      if (!(frac >= 0.0 && frac <= 1.0)) return Violation::kNoInverseKinematics;
      const auto CJ = contact_jacobian(r, cp, J, chain, link, frac);  // eq. (3b)
      c.add(Vec3(-(n[0] * CJ(0, 0) + n[1] * CJ(1, 0)), -(n[0] * CJ(0, 1) + n[1] * CJ(1, 1)),
                 -(n[0] * CJ(0, 2) + n[1] * CJ(1, 2))),
            clearance);
    }
  }
  return Violation::kNone;
}

Violation linear_step(const Robot& r, const Vec9& q, const Vec3& x, int chain, double angle, double clearance,
                      const Vec3& w, Vec3& dx, int* subsets) {
  StepConstraints c;
  const Violation v = opening_constraints(r, q, x, chain, angle, clearance, c);
  if (v != Violation::kNone) return v;
  return min_norm_with_inequalities(c, w, dx, subsets) ? Violation::kNone : Violation::kNoStep;
}

Violation within(const Robot& r, const Vec3& x, const Margins& m) {
  if (std::abs(x[0]) > m.workspace_xy || std::abs(x[1]) > m.workspace_xy || std::abs(x[2]) > m.workspace_phi)
    return Violation::kWorkspace;
  Vec9 q = Vec9::Zero();
  int failed = -1;
  if (inverse_kinematics(r, x, q, failed) != Status::kOk) return Violation::kNoInverseKinematics;
  for (int i = 0; i < kChains; ++i)
    if (std::min(q[3 * i] - r.p.qa_min, r.p.qa_max - q[3 * i]) < m.joint_limit_margin) return Violation::kJointLimit;
  double type1 = kInf;
  for (int i = 0; i < kChains; ++i) type1 = std::min(type1, std::abs(std::sin(q[3 * i + 1])));
  if (type1 < m.type1_min) return Violation::kSingularityType1;
  if (type2_measure(r, Vec3(q[0], q[3], q[6]), x) < m.type2_min) return Violation::kSingularityType2;
  if (min_chain_distance(r, chain_points(r, q)) < m.chain_distance_min) return Violation::kSelfCollision;
  return Violation::kNone;
}

void OpeningStepper::start(const Robot& r, const Vec9& q, const Vec3& x, int chain, double angle, double clearance,
                           const Margins& margins) {
  r_ = &r;
  q_ = q;
  x_ = x;
  chain_ = chain;
  angle_ = angle;
  clearance_ = clearance;
  m_ = with_room(margins);
  out_ = OpeningStep{};
  done_ = false;
  if (chain < 1 || chain > kChains || !std::isfinite(angle) || !std::isfinite(clearance)) {
    out_.notes.add(Note{0.0, NoteCode::kNoOpeningInsideLimits, 0, 0.0, 0.0});
    done_ = true;
    return;
  }
  double r_p = 0.0;  // the coupling joints' mean radius on the platform
  for (int k = 0; k < kChains; ++k) r_p += std::hypot(r.p.platform_joints(k, 0), r.p.platform_joints(k, 1));
  r_p /= kChains;
  w_ = Vec3(1.0, 1.0, r_p * r_p);
  side_ = sign(std::sin(q[3 * (chain - 1) + 1]));
}

bool OpeningStepper::step() {
  if (done_ || r_ == nullptr) return true;
  const Robot& r = *r_;
  const int i = chain_ - 1;
  ++out_.work.attempts;
  Vec3 dx = Vec3::Zero();
  Violation why = followed_step(r, x_, chain_, angle_, clearance_, w_, dx, out_.work);
  if (why == Violation::kNone) {
    // a step beyond its bounds is cut to them on its straight path (the first part of the same motion)
    const double length = std::hypot(dx[0], dx[1]), turn = std::abs(dx[2]);
    double scale = 1.0;
    if (length > m_.step_length_max) scale = m_.step_length_max / length;
    if (turn * scale > m_.step_rotation_max) scale = m_.step_rotation_max / turn;
    if (scale < 1.0) dx = scale * dx;
  }
  for (int k = 0; why == Violation::kNone && k < kPathSamples; ++k) {
    // np.linspace(1, 1 / kPathSamples, kPathSamples)
    const double s =
        k == kPathSamples - 1 ? 1.0 / kPathSamples : 1.0 + k * ((1.0 / kPathSamples - 1.0) / (kPathSamples - 1));
    ++out_.work.inverse_kinematics;
    why = within(r, Vec3(x_[0] + s * dx[0], x_[1] + s * dx[1], x_[2] + s * dx[2]), m_);
  }
  if (why == Violation::kNone) {
    out_.target = x_ + dx;
    Vec9 q1 = Vec9::Zero();
    int failed = -1;
    ++out_.work.inverse_kinematics;
    inverse_kinematics(r, out_.target, q1, failed);  // within() solved it at s = 1
    out_.found = true;
    out_.opening = (kPi - q1[3 * i + 1]) - (kPi - q_[3 * i + 1]);
    out_.link1_away = -side_ * (q1[3 * i] - q_[3 * i]);
    done_ = true;
    return true;
  }
  out_.notes.add(Note{0.0, NoteCode::kOpeningHalved, int(why), angle_, 0.0});
  ++out_.halvings;
  angle_ = 0.5 * angle_;
  clearance_ = 0.5 * clearance_;
  if (out_.halvings > kMaxHalvings) {
    out_.notes.add(Note{0.0, NoteCode::kNoOpeningInsideLimits, 0, 0.0, 0.0});
    done_ = true;
  }
  return done_;
}

OpeningStep opening_step(const Robot& r, const Vec9& q, const Vec3& x, int chain, double angle, double clearance,
                         const Margins& margins) {
  OpeningStepper stepper;
  stepper.start(r, q, x, chain, angle, clearance, margins);
  while (!stepper.step()) {
  }
  return stepper.result();
}

}  // namespace parasafe
