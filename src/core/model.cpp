// The planar 3-RRR model (see model.hpp). Each formula is written once, here.
#include "parasafe/model.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace parasafe {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

double sign(double v) { return v > 0.0 ? 1.0 : (v < 0.0 ? -1.0 : 0.0); }
}  // namespace

double wrap_angle(double a) {
  // pi - mod(pi - a, 2 pi), the modulo taking the sign of the divisor (NumPy's np.mod)
  const double two_pi = 2.0 * kPi;
  double m = std::fmod(kPi - a, two_pi);
  if (m != 0.0 && m < 0.0) m += two_pi;
  return kPi - m;
}

double det3(const Mat3& M) {
  return M(0, 0) * (M(1, 1) * M(2, 2) - M(1, 2) * M(2, 1)) - M(0, 1) * (M(1, 0) * M(2, 2) - M(1, 2) * M(2, 0)) +
         M(0, 2) * (M(1, 0) * M(2, 1) - M(1, 1) * M(2, 0));
}

Mat3 inv3(const Mat3& M) {
  Mat3 inv;
  inv(0, 0) = M(1, 1) * M(2, 2) - M(1, 2) * M(2, 1);
  inv(0, 1) = M(0, 2) * M(2, 1) - M(0, 1) * M(2, 2);
  inv(0, 2) = M(0, 1) * M(1, 2) - M(0, 2) * M(1, 1);
  inv(1, 0) = M(1, 2) * M(2, 0) - M(1, 0) * M(2, 2);
  inv(1, 1) = M(0, 0) * M(2, 2) - M(0, 2) * M(2, 0);
  inv(1, 2) = M(0, 2) * M(1, 0) - M(0, 0) * M(1, 2);
  inv(2, 0) = M(1, 0) * M(2, 1) - M(1, 1) * M(2, 0);
  inv(2, 1) = M(0, 1) * M(2, 0) - M(0, 0) * M(2, 1);
  inv(2, 2) = M(0, 0) * M(1, 1) - M(0, 1) * M(1, 0);
  const double det = M(0, 0) * inv(0, 0) + M(0, 1) * inv(1, 0) + M(0, 2) * inv(2, 0);
  return inv / det;
}

Robot make_robot(const RobotParams& p) {
  Robot r;
  r.p = p;
  r.b_norm = std::sqrt(p.platform_joints.rowwise().squaredNorm().mean());
  for (int i = 0; i < kChains; ++i) {
    r.la[i] = p.i1[i] + p.m1[i] * p.c1[i] * p.c1[i] + p.i2[i] + p.m2[i] * (p.l1[i] * p.l1[i] + p.c2[i] * p.c2[i]);
    r.lb[i] = p.m2[i] * p.l1[i] * p.c2[i];
    r.ld[i] = p.i2[i] + p.m2[i] * p.c2[i] * p.c2[i];
    r.fv(i, 0) = p.active_viscous[i];
    r.fv(i, 1) = p.passive_viscous[i];
    r.fc(i, 0) = p.active_coulomb[i];
    r.fc(i, 1) = p.passive_coulomb[i];
  }
  r.M_platform = Mat3::Zero();
  r.M_platform(0, 0) = r.M_platform(1, 1) = p.m_platform;
  r.M_platform(2, 2) = p.i_platform;
  r.g_plane = p.gravity.head<2>();
  Vec9 q;
  int chain = -1;
  const Vec3 home = Vec3::Zero();
  if (inverse_kinematics(r, home, q, chain) == Status::kOk) {
    Vec3 delta, d_dqa;
    Mat3 d_dx;
    reduced_constraints(r, Vec3(q[0], q[3], q[6]), home, delta, d_dx, d_dqa);
    r.assembly = sign(det3(d_dx));
  }
  return r;
}

Status inverse_kinematics(const Robot& r, const Vec3& x, Vec9& q, int& chain) {
  const RobotParams& p = r.p;
  const double c = std::cos(x[2]), s = std::sin(x[2]);
  chain = -1;
  for (int i = 0; i < kChains; ++i) {
    const double bx = p.platform_joints(i, 0), by = p.platform_joints(i, 1);
    const double dx = x[0] + c * bx - s * by - p.base_joints(i, 0);
    const double dy = x[1] + s * bx + c * by - p.base_joints(i, 1);
    const double cos_qp = (dx * dx + dy * dy - p.l1[i] * p.l1[i] - p.l2[i] * p.l2[i]) / (2.0 * p.l1[i] * p.l2[i]);
    if (std::abs(cos_qp) > 1.0) {
      chain = i;
      return Status::kUnreachable;
    }
    const double qp = p.elbow[i] * std::acos(cos_qp);
    if (std::abs(std::sin(qp)) < kType1Singular) {
      chain = i;
      return Status::kSingular1;
    }
    const double th1 = std::atan2(dy, dx) - std::atan2(p.l2[i] * std::sin(qp), p.l1[i] + p.l2[i] * std::cos(qp));
    q[3 * i] = wrap_angle(th1 - p.psi[i]);
    q[3 * i + 1] = qp;
    q[3 * i + 2] = wrap_angle(x[2] - th1 - qp);
  }
  return Status::kOk;
}

void reduced_constraints(const Robot& r, const Vec3& qa, const Vec3& x, Vec3& delta, Mat3& d_dx, Vec3& d_dqa) {
  // delta_red(qa, x) = |C_i(x) - B_i(qa)|^2 - l2_i^2
  const RobotParams& p = r.p;
  const double c = std::cos(x[2]), s = std::sin(x[2]);
  for (int i = 0; i < kChains; ++i) {
    const double th1 = p.psi[i] + qa[i];
    const double u1x = std::cos(th1), u1y = std::sin(th1);
    const double rbx = c * p.platform_joints(i, 0) - s * p.platform_joints(i, 1);
    const double rby = s * p.platform_joints(i, 0) + c * p.platform_joints(i, 1);
    const double wx = x[0] + rbx - p.base_joints(i, 0) - p.l1[i] * u1x;
    const double wy = x[1] + rby - p.base_joints(i, 1) - p.l1[i] * u1y;
    delta[i] = wx * wx + wy * wy - p.l2[i] * p.l2[i];
    d_dx(i, 0) = 2.0 * wx;
    d_dx(i, 1) = 2.0 * wy;
    d_dx(i, 2) = 2.0 * (wy * rbx - wx * rby);            // 2 w . perp(R b)
    d_dqa[i] = -2.0 * p.l1[i] * (wy * u1x - wx * u1y);  // -2 w . l1 perp(u1)
  }
}

Vec9 passive_from_pose(const Robot& r, const Vec3& qa, const Vec3& x) {
  const RobotParams& p = r.p;
  Vec9 q;
  const double c = std::cos(x[2]), s = std::sin(x[2]);
  for (int i = 0; i < kChains; ++i) {
    const double th1 = p.psi[i] + qa[i];
    const double wx = x[0] + c * p.platform_joints(i, 0) - s * p.platform_joints(i, 1) - p.base_joints(i, 0) -
                      p.l1[i] * std::cos(th1);
    const double wy = x[1] + s * p.platform_joints(i, 0) + c * p.platform_joints(i, 1) - p.base_joints(i, 1) -
                      p.l1[i] * std::sin(th1);
    const double th2 = std::atan2(wy, wx);
    q[3 * i] = qa[i];
    q[3 * i + 1] = wrap_angle(th2 - th1);
    q[3 * i + 2] = wrap_angle(x[2] - th2);
  }
  return q;
}

double type2_measure(const Mat3& d_dx, double b_norm) {
  // |det| of the reduced constraint Jacobian, rotation column scaled by the platform radius and
  // every row normalised: 1 for orthogonal constraint directions, 0 at a type-II singularity
  Mat3 rows;
  for (int i = 0; i < kChains; ++i) {
    const double r2 = d_dx(i, 2) / b_norm;
    const double n = std::sqrt(d_dx(i, 0) * d_dx(i, 0) + d_dx(i, 1) * d_dx(i, 1) + r2 * r2);
    rows(i, 0) = d_dx(i, 0) / n;
    rows(i, 1) = d_dx(i, 1) / n;
    rows(i, 2) = r2 / n;
  }
  return std::abs(det3(rows));
}

double type2_measure(const Robot& r, const Vec3& qa, const Vec3& x) {
  Vec3 delta, d_dqa;
  Mat3 d_dx;
  reduced_constraints(r, qa, x, delta, d_dx, d_dqa);
  return type2_measure(d_dx, r.b_norm);
}

Status forward_kinematics(const Robot& r, const Vec3& qa, const Vec3& x0, Vec3& x, Vec9& q, int& iterations,
                          double& last_step) {
  // Newton-Raphson on the reduced constraints; the pose must then close the loops and lie in the
  // working mode and in the assembly mode of the home pose
  x = x0;
  last_step = kInf;
  Status status = Status::kNoConvergence;
  iterations = kFkMaxIter;
  Vec3 delta, d_dqa;
  Mat3 d_dx;
  for (int k = 1; k <= kFkMaxIter; ++k) {
    reduced_constraints(r, qa, x, delta, d_dx, d_dqa);
    if (type2_measure(d_dx, 1.0) < kType2Singular) {
      iterations = k;
      q.setZero();
      return Status::kSingular2;
    }
    const Vec3 step = inv3(d_dx) * delta;
    x -= step;
    last_step = step.cwiseAbs().maxCoeff();
    if (last_step < kFkTol) {
      status = Status::kOk;
      iterations = k;
      break;
    }
  }
  q = passive_from_pose(r, qa, x);
  if (status != Status::kOk || !x.allFinite()) return Status::kNoConvergence;
  reduced_constraints(r, qa, x, delta, d_dx, d_dqa);
  if (delta.cwiseAbs().maxCoeff() > kFkResidualTol) return Status::kWrongMode;
  for (int i = 0; i < kChains; ++i)
    if (sign(q[3 * i + 1]) != r.p.elbow[i]) return Status::kWrongMode;
  if (r.assembly != 0.0 && sign(det3(d_dx)) != r.assembly) return Status::kWrongAssembly;
  x[2] = wrap_angle(x[2]);
  return Status::kOk;
}

Status jacobian_x_qa(const Robot& r, const Vec3& qa, const Vec3& x, Mat3& J, double& measure) {
  // J_xqa = -(d delta_red / dx)^-1 d delta_red / dqa, eq. (2)
  Vec3 delta, d_dqa;
  Mat3 d_dx;
  reduced_constraints(r, qa, x, delta, d_dx, d_dqa);
  measure = type2_measure(d_dx, r.b_norm);
  if (measure < kType2Singular) {
    J.setZero();
    return Status::kSingular2;
  }
  J = inv3(d_dx);
  for (int i = 0; i < kChains; ++i)
    for (int k = 0; k < kChains; ++k) J(i, k) *= -d_dqa[k];
  return Status::kOk;
}

ChainPoints chain_points(const Robot& r, const Vec9& q) {
  const RobotParams& p = r.p;
  ChainPoints c;
  for (int i = 0; i < kChains; ++i) {
    const double th1 = p.psi[i] + q[3 * i];
    const double th2 = th1 + q[3 * i + 1];
    c.u1(i, 0) = std::cos(th1);
    c.u1(i, 1) = std::sin(th1);
    c.u2(i, 0) = std::cos(th2);
    c.u2(i, 1) = std::sin(th2);
    c.n1(i, 0) = -c.u1(i, 1);
    c.n1(i, 1) = c.u1(i, 0);
    c.n2(i, 0) = -c.u2(i, 1);
    c.n2(i, 1) = c.u2(i, 0);
    c.B(i, 0) = p.base_joints(i, 0) + p.l1[i] * c.u1(i, 0);
    c.B(i, 1) = p.base_joints(i, 1) + p.l1[i] * c.u1(i, 1);
    c.C(i, 0) = c.B(i, 0) + p.l2[i] * c.u2(i, 0);
    c.C(i, 1) = c.B(i, 1) + p.l2[i] * c.u2(i, 1);
  }
  return c;
}

double jacobian_q_x(const Robot& r, const ChainPoints& c, double phi, Mat93& J) {
  // per chain [a p] [qa_dot, qp_dot]^T = [I, perp(R b)] x_dot with a = dC/dqa, p = dC/dqp;
  // det [a p] = l1 l2 sin(qp); qc_dot = phi_dot - qa_dot - qp_dot
  const RobotParams& p = r.p;
  const double cs = std::cos(phi), sn = std::sin(phi);
  double worst = kInf;
  for (int i = 0; i < kChains; ++i) {
    const double px = p.l2[i] * c.n2(i, 0), py = p.l2[i] * c.n2(i, 1);
    const double ax = p.l1[i] * c.n1(i, 0) + px, ay = p.l1[i] * c.n1(i, 1) + py;
    double det = ax * py - ay * px;
    worst = std::min(worst, std::abs(det) / (p.l1[i] * p.l2[i]));
    if (worst < kType1Singular) det = 1.0;  // the caller reports the singularity
    const double rbx = cs * p.platform_joints(i, 0) - sn * p.platform_joints(i, 1);
    const double rby = sn * p.platform_joints(i, 0) + cs * p.platform_joints(i, 1);
    const int k = 3 * i;
    J(k, 0) = py / det;
    J(k, 1) = -px / det;
    J(k, 2) = -(px * rbx + py * rby) / det;
    J(k + 1, 0) = -ay / det;
    J(k + 1, 1) = ax / det;
    J(k + 1, 2) = (ax * rbx + ay * rby) / det;
    for (int j = 0; j < 3; ++j) J(k + 2, j) = -J(k, j) - J(k + 1, j);
    J(k + 2, 2) += 1.0;
  }
  return worst;
}

Mat93 jacobian_q_x_dot(const Robot& r, const ChainPoints& c, double phi, const Mat93& J, const Vec3& xd) {
  // per chain J_dot = G^-1 (H_dot - G_dot J_ap)
  const RobotParams& p = r.p;
  Mat93 Jd;
  const double cs = std::cos(phi), sn = std::sin(phi);
  for (int i = 0; i < kChains; ++i) {
    const int k = 3 * i;
    const double qad = J(k, 0) * xd[0] + J(k, 1) * xd[1] + J(k, 2) * xd[2];
    const double qpd = J(k + 1, 0) * xd[0] + J(k + 1, 1) * xd[1] + J(k + 1, 2) * xd[2];
    const double th1d = qad, th2d = qad + qpd;
    const double px = p.l2[i] * c.n2(i, 0), py = p.l2[i] * c.n2(i, 1);
    const double ax = p.l1[i] * c.n1(i, 0) + px, ay = p.l1[i] * c.n1(i, 1) + py;
    const double pdx = -p.l2[i] * c.u2(i, 0) * th2d, pdy = -p.l2[i] * c.u2(i, 1) * th2d;
    const double adx = -p.l1[i] * c.u1(i, 0) * th1d + pdx, ady = -p.l1[i] * c.u1(i, 1) * th1d + pdy;
    const double det = ax * py - ay * px;
    const double rbx = cs * p.platform_joints(i, 0) - sn * p.platform_joints(i, 1);
    const double rby = sn * p.platform_joints(i, 0) + cs * p.platform_joints(i, 1);
    for (int j = 0; j < 3; ++j) {
      // rhs = H_dot - G_dot J_ap with H_dot = [0, 0, -R b phi_dot]
      const double hx = j == 2 ? -rbx * xd[2] : 0.0;
      const double hy = j == 2 ? -rby * xd[2] : 0.0;
      const double rx = hx - (adx * J(k, j) + pdx * J(k + 1, j));
      const double ry = hy - (ady * J(k, j) + pdy * J(k + 1, j));
      Jd(k, j) = (py * rx - px * ry) / det;
      Jd(k + 1, j) = (-ay * rx + ax * ry) / det;
      Jd(k + 2, j) = -Jd(k, j) - Jd(k + 1, j);
    }
  }
  return Jd;
}

Vec3 pose_from_points(const Mat32& b, const Mat32& C) {
  // the platform pose that best maps the local coupling joints onto C: 2-D Kabsch
  const double cb0 = (b(0, 0) + b(1, 0) + b(2, 0)) / 3, cb1 = (b(0, 1) + b(1, 1) + b(2, 1)) / 3;
  const double cc0 = (C(0, 0) + C(1, 0) + C(2, 0)) / 3, cc1 = (C(0, 1) + C(1, 1) + C(2, 1)) / 3;
  double sin_sum = 0.0, cos_sum = 0.0;
  for (int i = 0; i < kChains; ++i) {
    const double bx = b(i, 0) - cb0, by = b(i, 1) - cb1, cx = C(i, 0) - cc0, cy = C(i, 1) - cc1;
    sin_sum += bx * cy - by * cx;
    cos_sum += bx * cx + by * cy;
  }
  const double phi = std::atan2(sin_sum, cos_sum);
  const double c = std::cos(phi), s = std::sin(phi);
  return Vec3(cc0 - (c * cb0 - s * cb1), cc1 - (s * cb0 + c * cb1), phi);
}

Vec3 fk_seed(const Robot& r, const Vec9& q_guess) {
  return pose_from_points(r.p.platform_joints, chain_points(r, q_guess).C);
}

double point_segment_distance(const Vec2& p, const Vec2& a, const Vec2& b) {
  const double ex = b[0] - a[0], ey = b[1] - a[1];
  double t = ((p[0] - a[0]) * ex + (p[1] - a[1]) * ey) / (ex * ex + ey * ey);
  t = std::min(std::max(t, 0.0), 1.0);
  const double dx = p[0] - a[0] - t * ex, dy = p[1] - a[1] - t * ey;
  return std::sqrt(dx * dx + dy * dy);
}

double segment_segment_distance(const Vec2& p0, const Vec2& p1, const Vec2& q0, const Vec2& q1) {
  // 0 if they cross, else the smallest endpoint-to-segment distance (two planar segments that do
  // not cross are closest at an endpoint of one of them)
  auto orient = [](const Vec2& o, const Vec2& a, const Vec2& b) {
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
  };
  if (orient(p0, p1, q0) * orient(p0, p1, q1) < 0 && orient(q0, q1, p0) * orient(q0, q1, p1) < 0) return 0.0;
  return std::min(std::min(point_segment_distance(p0, q0, q1), point_segment_distance(p1, q0, q1)),
                  std::min(point_segment_distance(q0, p0, p1), point_segment_distance(q1, p0, p1)));
}

double min_chain_distance(const Robot& r, const ChainPoints& c) {
  double best = kInf;
  for (int i = 0; i < kChains; ++i)
    for (int j = i + 1; j < kChains; ++j)
      for (int la = 0; la < 2; ++la) {
        const Vec2 pa0 = la == 0 ? Vec2(r.p.base_joints.row(i)) : Vec2(c.B.row(i));
        const Vec2 pa1 = la == 0 ? Vec2(c.B.row(i)) : Vec2(c.C.row(i));
        for (int lb = 0; lb < 2; ++lb) {
          const Vec2 pb0 = lb == 0 ? Vec2(r.p.base_joints.row(j)) : Vec2(c.B.row(j));
          const Vec2 pb1 = lb == 0 ? Vec2(c.B.row(j)) : Vec2(c.C.row(j));
          best = std::min(best, segment_segment_distance(pa0, pa1, pb0, pb1));
        }
      }
  return best;
}

Mat3 mass_matrix(const Robot& r, const Vec9& q, const Mat93& J) {
  // M_x = M_P + sum_i J_i^T M_i J_i (J_i: the qa_i, qp_i rows of J_qx)
  Mat3 M = r.M_platform;
  for (int i = 0; i < kChains; ++i) {
    const double bc = r.lb[i] * std::cos(q[3 * i + 1]);
    const double m00 = r.la[i] + 2.0 * bc, m01 = r.ld[i] + bc, m11 = r.ld[i];
    const int k = 3 * i;
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b)
        M(a, b) += J(k, a) * (m00 * J(k, b) + m01 * J(k + 1, b)) + J(k + 1, a) * (m01 * J(k, b) + m11 * J(k + 1, b));
  }
  return M;
}

Mat3 coriolis_matrix(const Robot& r, const Vec9& q, const Mat93& J, const Mat93& Jd, const Vec3& xd) {
  // C_x = sum_i J_i^T (M_i J_i_dot + C_i J_i), so that dM_x/dt = C_x + C_x^T
  Mat3 C = Mat3::Zero();
  for (int i = 0; i < kChains; ++i) {
    const int k = 3 * i;
    const double qad = J(k, 0) * xd[0] + J(k, 1) * xd[1] + J(k, 2) * xd[2];
    const double qpd = J(k + 1, 0) * xd[0] + J(k + 1, 1) * xd[1] + J(k + 1, 2) * xd[2];
    const double qp = q[3 * i + 1];
    const double bc = r.lb[i] * std::cos(qp);
    const double m00 = r.la[i] + 2.0 * bc, m01 = r.ld[i] + bc, m11 = r.ld[i];
    const double h = -r.lb[i] * std::sin(qp);
    const double c00 = h * qpd, c01 = h * (qad + qpd), c10 = -h * qad;
    for (int b = 0; b < 3; ++b) {
      const double t0 = m00 * Jd(k, b) + m01 * Jd(k + 1, b) + c00 * J(k, b) + c01 * J(k + 1, b);
      const double t1 = m01 * Jd(k, b) + m11 * Jd(k + 1, b) + c10 * J(k, b);
      for (int a = 0; a < 3; ++a) C(a, b) += J(k, a) * t0 + J(k + 1, a) * t1;
    }
  }
  return C;
}

Vec3 gravity(const Robot& r, const ChainPoints& c, const Mat93& J) {
  // g_x = dU/dx with U = -sum m r_com . g (zero on the horizontal bench)
  const RobotParams& p = r.p;
  Vec3 g(-p.m_platform * r.g_plane[0], -p.m_platform * r.g_plane[1], 0.0);
  for (int i = 0; i < kChains; ++i) {
    const double n1g = c.n1(i, 0) * r.g_plane[0] + c.n1(i, 1) * r.g_plane[1];
    const double n2g = c.n2(i, 0) * r.g_plane[0] + c.n2(i, 1) * r.g_plane[1];
    const double ga = -(p.m1[i] * p.c1[i] + p.m2[i] * p.l1[i]) * n1g - p.m2[i] * p.c2[i] * n2g;
    const double gp = -p.m2[i] * p.c2[i] * n2g;
    for (int k = 0; k < 3; ++k) g[k] += J(3 * i, k) * ga + J(3 * i + 1, k) * gp;
  }
  return g;
}

Vec3 friction(const Robot& r, const Mat93& J, const Vec3& xd, double smoothing) {
  // F_fr,x = J_qx^T tau_fr: viscous + smoothed Coulomb friction at (qa_i, qp_i)
  Vec3 F = Vec3::Zero();
  for (int i = 0; i < kChains; ++i)
    for (int j = 0; j < 2; ++j) {
      const int k = 3 * i + j;
      const double qd = J(k, 0) * xd[0] + J(k, 1) * xd[1] + J(k, 2) * xd[2];
      const double tau = r.fv(i, j) * qd + r.fc(i, j) * std::tanh(qd / smoothing);
      for (int a = 0; a < 3; ++a) F[a] += J(k, a) * tau;
    }
  return F;
}

void model_update(const Robot& r, const Vec3& qa, const Vec3& qd_a, const Vec3& x0, ModelState& s) {
  s = ModelState();
  s.qa = qa;
  s.status = forward_kinematics(r, qa, x0, s.x, s.q, s.fk_iterations, s.fk_step);
  if (s.status != Status::kOk) return;
  if (jacobian_x_qa(r, qa, s.x, s.J_xqa, s.type2) != Status::kOk) {
    s.status = Status::kSingular2;
    return;
  }
  s.xd = s.J_xqa * qd_a;
  s.chains = chain_points(r, s.q);
  s.type1_min = jacobian_q_x(r, s.chains, s.x[2], s.J_qx);
  for (int i = 0; i < kChains; ++i) s.type1[i] = std::abs(std::sin(s.q[3 * i + 1]));
  if (s.type1_min < kType1Singular) {
    s.status = Status::kSingular1;
    return;
  }
  const Mat93 Jd = jacobian_q_x_dot(r, s.chains, s.x[2], s.J_qx, s.xd);
  s.M = mass_matrix(r, s.q, s.J_qx);
  s.C = coriolis_matrix(r, s.q, s.J_qx, Jd, s.xd);
  s.g = gravity(r, s.chains, s.J_qx);
  s.F_fr = friction(r, s.J_qx, s.xd);
}

Vec2 link_point(const Robot& r, const ChainPoints& c, int chain, int link, double s) {
  const int k = chain - 1;
  if (link == 1) return Vec2(r.p.base_joints.row(k)) + s * r.p.l1[k] * Vec2(c.u1.row(k));
  return Vec2(c.B.row(k)) + s * r.p.l2[k] * Vec2(c.u2.row(k));
}

Eigen::Matrix<double, 2, 3, Eigen::RowMajor> contact_jacobian(const Robot& r, const ChainPoints& c, const Mat93& J,
                                                              int chain, int link, double s) {
  // d(point)/d(qa_i, qp_i) (the point ignores qc_i) times the qa_i, qp_i rows of J_qx
  const int k = chain - 1;
  Mat2 Jp;
  if (link == 1) {
    Jp.col(0) = s * r.p.l1[k] * Vec2(c.n1.row(k));
    Jp.col(1).setZero();
  } else {
    const Vec2 d_qp = s * r.p.l2[k] * Vec2(c.n2.row(k));
    Jp.col(0) = r.p.l1[k] * Vec2(c.n1.row(k)) + d_qp;
    Jp.col(1) = d_qp;
  }
  return Jp * J.middleRows<2>(3 * k);
}

}  // namespace parasafe
