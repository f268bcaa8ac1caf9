// The planar 3-RRR model: kinematics (paper Sec. II-A, eq. 1-3) and operational-space dynamics
// (eq. 4, subsystem method). Conventions (docs/design.md): chain i starts at the base joint A_i,
// link 1 has the absolute angle theta1 = psi_i + qa_i, link 2 theta2 = theta1 + qp_i, and the
// platform orientation is phi = theta2 + qc_i; the coupling joint is C_i = P + R(phi) b_i.
// q = [qa1, qp1, qc1, ..., qa3, qp3, qc3]. Functions return status codes, never throw.
#pragma once

#include "parasafe/types.hpp"

namespace parasafe {

enum class Status : int {
  kOk = 0,
  kUnreachable = 1,
  kSingular1 = 2,  // type-I: a leg stretched or folded
  kSingular2 = 3,  // type-II: the platform's constraint directions parallel
  kNoConvergence = 4,
  kWrongMode = 5,      // converged outside the working mode (signs of qp_i)
  kWrongAssembly = 6,  // converged in another assembly mode (across a type-II singularity)
};

// A configuration is treated as numerically singular below these measures; the supervisor uses
// larger, physically chosen margins.
constexpr double kType1Singular = 1e-6;  // |sin qp_i|
constexpr double kType2Singular = 1e-6;  // normalised |det| of the reduced constraint Jacobian
constexpr double kFkTol = 1e-12;         // m and rad, Newton step at convergence
constexpr int kFkMaxIter = 10;
constexpr double kFkResidualTol = 1e-10;  // m^2, reduced constraint residual accepted after convergence
// Coulomb friction in the model is smoothed as tanh(qd / v): the measured velocity is noisy around
// zero and a discontinuous compensation would chatter; 0.02 rad/s is below any task's joint speed.
constexpr double kCoulombSmoothing = 0.02;  // rad/s

// The numbers of one robot (SI, rad), as the robot file gives them (docs/robot_file.md).
struct RobotParams {
  Mat32 base_joints;      // A_i
  Mat32 platform_joints;  // b_i in the platform frame
  Vec3 psi;               // base frame angle: direction of qa_i = 0
  Vec3 l1, l2;
  Vec3 elbow;  // +1 / -1: the sign of qp_i (working mode)
  Vec3 m1, m2, c1, c2, i1, i2;
  double m_platform = 0.0, i_platform = 0.0;
  Vec3 gravity = Vec3::Zero();  // m/s^2, base frame
  Vec3 active_viscous, active_coulomb, passive_viscous, passive_coulomb;
  double qa_min = 0.0, qa_max = 0.0;  // rad, active joint limits
  double torque_limit = 0.0;          // Nm per motor
};

// Constants derived once from the parameters: the legs' inertia terms and the assembly mode.
struct Robot {
  RobotParams p;
  double b_norm = 0.0;  // RMS coupling-joint radius: scales the rotation column of the type-II measure
  // Assembly mode: sign of det(d delta_red / dx) at the home pose x = 0 (0: home unreachable).
  double assembly = 0.0;
  Vec3 la, lb, ld;  // per leg: M_i = [[a + 2 b cos qp, d + b cos qp], [d + b cos qp, d]]
  Mat3 M_platform;
  Vec2 g_plane;
  Mat32 fv, fc;  // friction per chain at (qa_i, qp_i): viscous, Coulomb
};

Robot make_robot(const RobotParams& p);

// Link directions and points of the three chains for one configuration.
struct ChainPoints {
  Mat32 u1, u2, n1, n2;  // unit vectors of link 1 and 2, and those turned by +90 deg
  Mat32 B, C;            // elbows, coupling joints
};

// Everything the controller needs from the model in one cycle.
struct ModelState {
  Status status = Status::kOk;
  double fk_step = 0.0;
  int fk_iterations = 0;
  Vec3 qa = Vec3::Zero();
  Vec9 q = Vec9::Zero();
  Vec3 x = Vec3::Zero();
  Vec3 xd = Vec3::Zero();
  Mat93 J_qx = Mat93::Zero();
  Mat3 J_xqa = Mat3::Zero();
  Mat3 M = Mat3::Zero();
  Mat3 C = Mat3::Zero();
  Vec3 g = Vec3::Zero();
  Vec3 F_fr = Vec3::Zero();
  Vec3 type1 = Vec3::Zero();  // |sin qp_i|
  double type1_min = 0.0;     // smallest |det| / (l1 l2) of the legs' Jacobians
  double type2 = 0.0;         // type-II measure in [0, 1]
  ChainPoints chains;
};

double wrap_angle(double a);  // (-pi, pi]
double det3(const Mat3& M);
Mat3 inv3(const Mat3& M);  // cofactors; callers guarantee M is far from singular

Status inverse_kinematics(const Robot& r, const Vec3& x, Vec9& q, int& chain);
void reduced_constraints(const Robot& r, const Vec3& qa, const Vec3& x, Vec3& delta, Mat3& d_dx, Vec3& d_dqa);
Vec9 passive_from_pose(const Robot& r, const Vec3& qa, const Vec3& x);
Status forward_kinematics(const Robot& r, const Vec3& qa, const Vec3& x0, Vec3& x, Vec9& q, int& iterations,
                          double& last_step);
Vec3 fk_seed(const Robot& r, const Vec9& q_guess);  // rigid fit of the platform to the serial C_i
double type2_measure(const Mat3& d_dx, double b_norm);
double type2_measure(const Robot& r, const Vec3& qa, const Vec3& x);
Status jacobian_x_qa(const Robot& r, const Vec3& qa, const Vec3& x, Mat3& J, double& measure);
ChainPoints chain_points(const Robot& r, const Vec9& q);
double jacobian_q_x(const Robot& r, const ChainPoints& c, double phi, Mat93& J);  // returns min |det|/(l1 l2)
Mat93 jacobian_q_x_dot(const Robot& r, const ChainPoints& c, double phi, const Mat93& J, const Vec3& xd);
Vec3 pose_from_points(const Mat32& b, const Mat32& C);
double point_segment_distance(const Vec2& p, const Vec2& a, const Vec2& b);
double segment_segment_distance(const Vec2& p0, const Vec2& p1, const Vec2& q0, const Vec2& q1);
double min_chain_distance(const Robot& r, const ChainPoints& c);

Mat3 mass_matrix(const Robot& r, const Vec9& q, const Mat93& J);
Mat3 coriolis_matrix(const Robot& r, const Vec9& q, const Mat93& J, const Mat93& Jd, const Vec3& xd);
Vec3 gravity(const Robot& r, const ChainPoints& c, const Mat93& J);
Vec3 friction(const Robot& r, const Mat93& J, const Vec3& xd, double smoothing = kCoulombSmoothing);

// One cycle's model: FK seeded at x0, Jacobians, M_x, C_x, g_x, F_fr,x at x_dot = J_xqa qd_a.
// On failure ``s.status`` says why and the fields after the failure are zero.
void model_update(const Robot& r, const Vec3& qa, const Vec3& qd_a, const Vec3& x0, ModelState& s);

// A point on a link and its Jacobian (eq. 3b): chain 1..3, link 1 (from A_i) or 2 (from B_i),
// s in [0, 1] from the link's proximal joint.
Vec2 link_point(const Robot& r, const ChainPoints& c, int chain, int link, double s);
Eigen::Matrix<double, 2, 3, Eigen::RowMajor> contact_jacobian(const Robot& r, const ChainPoints& c, const Mat93& J,
                                                              int chain, int link, double s);

}  // namespace parasafe
