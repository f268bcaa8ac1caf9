// The whole compiled cycle allocates nothing: a replaced global operator new counts every heap
// allocation inside Controller::step while 12,000 cycles (12 s at 1 kHz) of a clamping run go
// through it, once per estimator (the paper's momentum observer, the momentum Kalman filter, the
// IMU fusion): a straight task motion, then a squeeze on link 2 of chain 1 (its wrench on the
// platform passes through C_1) that the oracle classifies as the clamping of chain 1, the
// detection, the reaction (Algorithm 1 with the elbow opening, planned by Ruckig in the cycle), a
// push beyond eps_g (zero-g), lost frames bridged by the last command, and one non-finite encoder
// sample late in the run that trips the supervisor into a safe state, which keeps tracking the
// robot. The configuration is control.settings' defaults (core_config.py fills the same fields);
// the Kalman and fusion gains are designed here as control/estimators designs them. The plant is
// the model itself under the commanded torque and the contact's wrench (in a safe state it is
// moved by hand), the drives read back the command. Construction may allocate; only step() is
// counted. Fails on one allocation, or unless each run reached a detection, a reaction, an elbow
// opening (or at least its planned target), zero-g, the NaN sample's safe state, and in it a
// reported pose that follows the moved robot.
//
//   test_controller_no_heap
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <new>

#include <Eigen/Dense>

#include "parasafe/controller.hpp"
#include "parasafe/trajectory.hpp"
#include "bench_robot.hpp"
#include "count_new.hpp"
#include "reaction_defaults.hpp"

using namespace parasafe;

namespace {
const double deg = kPi / 180.0;

// control.settings.ControllerSettings' defaults, as control/core_config.py fills them (the
// momentum observer with the paper's fixed thresholds, DEFAULT_THRESHOLDS["momentum"])
ControllerConfig defaults() {
  ControllerConfig c;
  c.dt = 1e-3;
  c.K = Vec3(2000.0, 2000.0, 85.0);  // STIFFNESS_DEFAULT
  c.D_xi = Vec3::Ones();
  c.velocity = VelocityEstimatorConfig{c.dt, 30.0};  // filters.VELOCITY_CUTOFF_HZ
  c.clock = SampleClockConfig{c.dt, 3};
  c.estimator = EstimatorKind::kMomentum;
  c.momentum.gain = Vec3::Constant(20.0);  // OBSERVER_GAIN_DEFAULT
  c.momentum.dt = c.dt;
  ThresholdConfig& th = c.detection.thresholds;  // DEFAULT_THRESHOLDS["momentum"]: the paper's
  th.floor = Vec3(10.0, 10.0, 1.0);
  th.accel_gain = Vec3::Zero();
  th.velocity_gain = Vec3::Zero();
  th.eps_g_factor = 4.0;
  th.eps_g_min = Vec3(40.0, 40.0, 4.0);
  th.noise = Vec3::Zero();
  th.noise_gain = 6.0;
  th.noise_sigmas = 6.0;
  th.noise_mean_s = 0.01;
  th.noise_window_s = 0.2;
  th.noise_gate = 4.0;
  th.noise_warn_ratio = 3.0;
  th.arm_after_s = 0.01;
  th.motion_hold_s = Vec3(0.0, 0.0, 0.025);
  QuasiStaticConfig& qs = c.detection.quasi_static;
  qs.enabled = true;
  qs.squeeze_N = 15.0;
  qs.lever_m = 0.07;
  qs.time_constant_s = 0.02;
  qs.residual_floor_Nm = 0.05;
  qs.max_distance_m = 0.03;
  qs.release_fraction = 0.7;
  qs.dwell_s = 0.01;
  qs.onset_fraction = 0.3;
  qs.accel_gain_Nm = 0.1;
  qs.rotation_lever_m = 0.107;
  qs.accel_hold_s = 0.1;
  qs.inertia_error = 0.2;
  qs.rest_squeeze_N = 1.0;
  qs.rest_distance_m = 0.01;
  qs.rest_dwell_s = 0.1;
  SupervisorConfig& s = c.supervisor;
  s.type1_min = 0.2;
  s.type2_min = 0.05;
  s.joint_limit_margin = 2.0 * deg;
  s.workspace_xy = 0.25;
  s.workspace_phi = 40.0 * deg;
  s.chain_distance_min = 0.05;
  s.encoder_jump = 0.05;
  s.max_stale_cycles = 3;
  s.torque_readback_factor = 1.5;
  s.brake_damping = 5.0;
  s.release_damping = 1.0;
  s.zero_g_damping_s = 0.1;
  s.wall_band_xy = 0.02;
  s.wall_band_phi = 3.0 * deg;
  s.wall_band_joint = 3.0 * deg;
  s.wall_stiffness = Vec3(2.0e4, 2.0e4, 300.0);
  s.wall_joint_stiffness = 300.0;
  s.cycle_budget_s = 1e-3;
  s.overrun = OverrunPolicy::kCount;
  s.imu_max_age_s = 0.01;
  s.release_max = Vec3(20.0, 20.0, 2.0);  // supervisor.RELEASE_MAX
  c.release = BrakeReleaseConfig{0.05, 0.05, 0.05};  // core_config.RELEASE_FILTER_S, RELEASE_DONE_N; rest_speed
  c.reaction = reaction_defaults(Strategy::kAuto, 3);
  const ReactionConfig& r = c.reaction;
  c.margins = Margins{s.type1_min, s.type2_min, s.joint_limit_margin, s.workspace_xy, s.workspace_phi,
                      s.chain_distance_min, r.elbow_opening_step_max, r.elbow_opening_rotation_max};
  c.squeeze_lever_m = qs.lever_m;
  c.squeeze_distance_m = qs.max_distance_m;
  c.squeeze_rest_floor_Nm = qs.rest_torque_Nm();
  c.stiffness_blend_s = 0.010;  // impedance.STIFFNESS_BLEND_S
  return c;
}

// The steady-state gain K = P C' (C P C' + R)^-1 of x+ = A x + w (cov Q), y = C x + v (cov R), with
// P the a-priori covariance the filter converges to: the fixed point of its own recursion (the
// update in Joseph form, kept symmetric: the pose's variance is ~1e-12 beside the acceleration's),
// the solution of the DARE that Python's steady_state.steady_state_gain gets from SciPy.
template <int N, int M>
Eigen::Matrix<double, N, M> steady_state_gain(const Eigen::Matrix<double, N, N>& A,
                                              const Eigen::Matrix<double, M, N>& C,
                                              const Eigen::Matrix<double, N, N>& Q,
                                              const Eigen::Matrix<double, M, M>& R) {
  using MatN = Eigen::Matrix<double, N, N>;
  MatN P = Q;
  for (int it = 0; it < 1000000; ++it) {
    const Eigen::Matrix<double, N, M> K = P * C.transpose() * (C * P * C.transpose() + R).inverse();
    const MatN I = MatN::Identity() - K * C;
    MatN next = A * (I * P * I.transpose() + K * R * K.transpose()) * A.transpose() + Q;
    next = 0.5 * (next + next.transpose()).eval();
    const bool done = ((next - P).array().abs() <= 1e-13 * next.array().abs()).all();  // every entry
    P = next;
    if (done) break;
  }
  return P * C.transpose() * (C * P * C.transpose() + R).inverse();
}

// white_jerk_q(h, q, n): the process noise of n integrators driven by white noise of density q
template <int N>
Eigen::Matrix<double, N, N> white_jerk_q(double h, double q) {
  Eigen::Matrix<double, N, N> Q;
  const double fact[] = {1.0, 1.0, 2.0, 6.0};
  for (int i = 0; i < N; ++i)
    for (int j = 0; j < N; ++j) {
      const int a = N - 1 - i, b = N - 1 - j;
      Q(i, j) = q * std::pow(h, a + b + 1) / (fact[a] * fact[b] * (a + b + 1));
    }
  return Q;
}

// The momentum Kalman filter instead, as make_estimator builds it (control/estimators/kalman.py):
// per axis the steady-state gain of (p, F) with dp = F dt, F a random walk of density q
// (KalmanSettings.wrench_rate_density) and the momentum measured with 1 sigma inertia x
// velocity_noise, the inertia M_x's diagonal at home. Python solves the filter's DARE with SciPy
// (steady_state.steady_state_gain); here the Riccati recursion runs to its fixed point.
// Its thresholds: DEFAULT_THRESHOLDS["kalman"].
bool use_kalman(const Robot& r, ControllerConfig& c) {
  Vec9 q;
  int failed = -1;
  ModelState home;
  if (inverse_kinematics(r, Vec3::Zero(), q, failed) != Status::kOk) return false;
  model_update(r, Vec3(q[0], q[3], q[6]), Vec3::Zero(), Vec3::Zero(), home);
  if (home.status != Status::kOk) return false;
  const Vec3 velocity_noise(1.0e-3, 1.0e-3, 7.0e-3), density(2.8e1, 2.8e1, 1.6);  // KalmanSettings' defaults
  const double h = c.dt;
  for (int j = 0; j < 3; ++j) {
    Eigen::Matrix2d A;
    A << 1.0, h, 0.0, 1.0;
    const Eigen::Matrix<double, 1, 2> C(1.0, 0.0);
    const Eigen::Matrix<double, 1, 1> R =
        Eigen::Matrix<double, 1, 1>::Constant(std::pow(home.M(j, j) * velocity_noise[j], 2));
    const Eigen::Matrix2d Q = white_jerk_q<2>(h, density[j] * density[j]);
    c.kalman_gains.gain.row(j) = steady_state_gain<2, 1>(A, C, Q, R).transpose();
  }
  c.estimator = EstimatorKind::kKalman;
  c.kalman.dt = h;
  ThresholdConfig& th = c.detection.thresholds;
  th.floor = Vec3(5.63, 5.86, 0.62);
  th.accel_gain = Vec3(1.896, 1.989, 0.0);
  th.velocity_gain = Vec3::Zero();
  th.noise = Vec3(1.41, 1.40, 0.086);
  return c.kalman_gains.gain.allFinite();
}

// The IMU fusion instead, as control/estimators/fusion.py designs it (_axis_filter): per axis the
// state (p, v, a, offset), three integrators driven by white jerk (FusionSettings.jerk_density) and
// the offset a random walk; measured: the FK pose and the accelerometer a + b (x, y) or the gyro
// omega + b (phi); without an IMU sample the pose alone filters (p, v, a) and the offset is held.
// FusionSettings' defaults: the BMI088 data sheet's noise at 1 kHz, the mount at the platform's
// origin. Its thresholds: DEFAULT_THRESHOLDS["fusion"].
bool use_fusion(ControllerConfig& c) {
  const double h = c.dt, g0 = 9.80665, odr = 1000.0;
  const double accel_noise = 160e-6 * g0 * std::sqrt(0.5 * odr), gyro_noise = 0.014 * deg * std::sqrt(0.5 * odr);
  const Vec3 pose_noise(1.0e-6, 1.0e-6, 6.0e-6), jerk_density(5.0, 5.0, 30.0);
  const double accel_offset_density = 0.01, gyro_offset_density = 1e-3;
  using Mat4d = Eigen::Matrix4d;
  Mat4d A = Mat4d::Identity();
  A.topLeftCorner<3, 3>() << 1.0, h, h * h / 2.0, 0.0, 1.0, h, 0.0, 0.0, 1.0;
  Mat24 C_xy, C_phi;
  C_xy << 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0;
  C_phi << 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 1.0;
  Mat42 K[3];
  Vec4 K_pose[3];
  for (int j = 0; j < 3; ++j) {
    const Mat24& Cj = j < 2 ? C_xy : C_phi;
    const double rate_sigma = j < 2 ? accel_noise : gyro_noise;
    const double offset_q = std::pow(j < 2 ? accel_offset_density : gyro_offset_density, 2);
    Mat4d Q = Mat4d::Zero();
    Q.topLeftCorner<3, 3>() = white_jerk_q<3>(h, jerk_density[j] * jerk_density[j]);
    Q(3, 3) = offset_q * h;
    const Eigen::Matrix2d R = Eigen::Vector2d(pose_noise[j] * pose_noise[j], rate_sigma * rate_sigma).asDiagonal();
    K[j] = steady_state_gain<4, 2>(A, Eigen::Matrix<double, 2, 4>(Cj), Q, R);
    const Eigen::Matrix3d A3 = A.topLeftCorner<3, 3>(), Q3 = Q.topLeftCorner<3, 3>();
    const Eigen::Matrix<double, 1, 3> C3(1.0, 0.0, 0.0);
    const Eigen::Matrix<double, 1, 1> R3 = Eigen::Matrix<double, 1, 1>::Constant(pose_noise[j] * pose_noise[j]);
    K_pose[j] << steady_state_gain<3, 1>(A3, C3, Q3, R3), 0.0;
  }
  FusionGains& g = c.fusion_gains;
  g.C_xy = C_xy;
  g.C_phi = C_phi;
  g.K_x = K[0];
  g.K_y = K[1];
  g.K_phi = K[2];
  g.K_x_pose = K_pose[0];
  g.K_y_pose = K_pose[1];
  g.K_phi_pose = K_pose[2];
  c.estimator = EstimatorKind::kFusion;
  c.fusion.dt = h;
  c.fusion.mount = ImuMountConfig{};
  c.fusion.max_wait_cycles = 5;
  ThresholdConfig& th = c.detection.thresholds;
  th.floor = Vec3(4.02, 4.56, 0.46);
  th.accel_gain = Vec3(2.261, 1.672, 0.291);
  th.velocity_gain = Vec3::Zero();
  th.noise = Vec3(0.55, 0.55, 0.097);
  return g.K_x.allFinite() && g.K_y.allFinite() && g.K_phi.allFinite() && g.K_x_pose.allFinite() &&
         g.K_phi_pose.allFinite();
}

double ramp(double t, double t0, double rise) { return t < t0 ? 0.0 : (t < t0 + rise ? (t - t0) / rise : 1.0); }

// The model of the plant at pose x moving with xd (the controller's own model functions).
bool plant_model(const Robot& r, const Vec3& x, const Vec3& xd, Vec9& q, ModelState& st) {
  int failed = -1;
  if (inverse_kinematics(r, x, q, failed) != Status::kOk) return false;
  const Vec3 qa(q[0], q[3], q[6]);
  model_update(r, qa, Vec3::Zero(), x, st);  // J_xqa at x, then the joint velocities of xd
  if (st.status != Status::kOk) return false;
  model_update(r, qa, inv3(st.J_xqa) * xd, x, st);
  return st.status == Status::kOk;
}

struct Reached {
  int detections = 0;  // task -> reaction / zero-g switches (a new contact detected)
  bool reaction = false, zero_g = false, safe = false, elbow_opening = false, target = false;
  int bridged = 0;
  Mode safe_mode = Mode::kTask;
  Fault fault = Fault::kNone;
  long allocations = 0;
  int cycles = 0;
  double max_step_s = 0.0, max_step_t = 0.0, wall_s = 0.0;
  double max_F_hat = 0.0;
};
}  // namespace

// One clamping run through a controller of ``config``; true when it allocated nothing and reached
// everything it must.
bool run(const char* name, const Robot& robot, const ControllerConfig& config) {
  const double dt = config.dt;
  // the task: a straight line at rest at both ends, planned with the task's default limits
  // (settings.TASK_LIMITS_DEFAULT), from 0.2 s on
  const Vec3 x0(0.01, -0.02, 0.05), x1(0.06, 0.01, 0.05);
  Trajectory task;
  if (!reaction_trajectory(x0, Vec3::Zero(), Vec3::Zero(), x1,
                           MotionLimits{Vec3(1.5, 1.5, 3.0), Vec3(12.0, 12.0, 20.0), Vec3(200.0, 200.0, 400.0)}, 0.2,
                           task)) {
    std::fprintf(stderr, "no task trajectory from (%g, %g, %g) to (%g, %g, %g)\n", x0[0], x0[1], x0[2], x1[0], x1[1],
                 x1[2]);
    return false;
  }
  const OracleClassifier clamping{true, 1};
  ClassifierRef classifier;
  classifier.oracle = &clamping;
  Controller ctrl(robot, task, config, classifier);

  // the contacts: a squeeze of 25 N on link 2 of chain 1 from 1.0 s (ramped over 0.1 s), which lets
  // go once the platform has moved 1-2 cm from where it started; at 5.0 s a 60 N push on the
  // platform towards the centre (beyond eps_g = 40 N, ramped over 20 ms) that lets go the same way;
  // lost frames (2 repeated samples) at 0.5 s, 2.0 s and 7.0 s; a NaN encoder sample at 9.0 s
  const double t_squeeze = 1.0, squeeze_N = 25.0, t_push = 5.0, push_N = 60.0, t_nan = 9.0;
  const int n_cycles = 12000;
  Vec3 x = x0, v = Vec3::Zero(), a = Vec3::Zero();  // the plant's pose, velocity, last acceleration
  // a platform IMU at the platform's origin (FusionSettings.mount), its sample one cycle late
  const bool with_imu = config.estimator == EstimatorKind::kFusion;
  ImuSample imu_sample;
  Vec3 squeeze_at = x0, push_at = x0, push_dir = Vec3::Zero();
  Vec9 q;
  ModelState plant;
  Measurement m;
  Command c;
  c.x_d = x0;
  Reached got;
  Mode last_mode = Mode::kTask;
  std::int64_t seq = 0;
  double track_err = 0.0;  // m, the safe state's reported pose against the plant's (NaN: none reported)
  int tracked = 0, untracked = 0;  // safe cycles on a new sample whose reported pose is within 1 nm / not
  const auto let_go = [](const Vec3& from, const Vec3& at) {  // 1 until 3 cm from where it started, 0 from 4 cm
    return std::fmin(1.0, std::fmax(0.0, 4.0 - (at - from).head<2>().norm() / 0.01));
  };
  const auto wall0 = std::chrono::steady_clock::now();
  for (int k = 0; k < n_cycles; ++k) {
    const double t = k * dt;
    if (!plant_model(robot, x, v, q, plant)) {
      std::fprintf(stderr, "%s: t = %g s: the plant's pose (%g, %g, %g) has no model\n", name, t, x[0], x[1], x[2]);
      return false;
    }
    Vec3 F_ext = Vec3::Zero();  // environment on the robot, at the platform's origin
    if (k == int(t_squeeze / dt)) squeeze_at = x;
    if (t >= t_squeeze) {  // on link 2 of chain 1, normal to it: its line of action passes through C_1
      const double f = squeeze_N * ramp(t, t_squeeze, 0.1) * let_go(squeeze_at, x);
      const Vec2 C1 = plant.chains.C.row(0).transpose(), n2 = plant.chains.n2.row(0).transpose();
      const Vec2 F = f * n2, r = C1 - x.head<2>();
      F_ext += Vec3(F[0], F[1], r[0] * F[1] - r[1] * F[0]);
    }
    if (k == int(t_push / dt)) push_at = x, push_dir = Vec3(-x[0], -x[1], 0.0) / x.head<2>().norm();
    if (t >= t_push) F_ext += push_N * ramp(t, t_push, 0.02) * let_go(push_at, x) * push_dir;
    const bool lost = (k >= 500 && k < 502) || (k >= 2000 && k < 2002) || (k >= 7000 && k < 7002);
    if (!lost) {
      m.t = t;
      m.seq = ++seq;
      m.qa = Vec3(q[0], q[3], q[6]);
      m.qp = Vec3(q[1], q[4], q[7]);
      m.tau = c.tau;  // the drives' read-back: the last command
      if (with_imu) {
        if (k == 0) imu_sample = ImuSample{0.0, 0, Vec3(0.0, 0.0, 9.81), Vec3::Zero()};  // at rest
        m.has_imu = true;
        m.imu = imu_sample;
        // this cycle's sample, read out next cycle: the specific force a - g in the sensor frame
        // (the base frame turned by phi), the rate
        const double cp = std::cos(x[2]), sp = std::sin(x[2]);
        const Vec2 f = a.head<2>() - robot.p.gravity.head<2>();
        imu_sample = ImuSample{t, k + 1, Vec3(cp * f[0] + sp * f[1], -sp * f[0] + cp * f[1], -robot.p.gravity[2]),
                               Vec3(0.0, 0.0, v[2])};
      }
      if (k == int(t_nan / dt)) m.qa[1] = std::numeric_limits<double>::quiet_NaN();
    }
    got.bridged += lost;
    const long before = heap_allocations();
    ctrl.step(m, c);
    got.allocations += heap_allocations() - before;
    ++got.cycles;
    if (ctrl.cycle().duration_s > got.max_step_s) got.max_step_s = ctrl.cycle().duration_s, got.max_step_t = t;
    got.max_F_hat = std::fmax(got.max_F_hat, c.F_hat.head<2>().norm());
    if (last_mode == Mode::kTask && (c.mode == Mode::kReaction || c.mode == Mode::kZeroG)) ++got.detections;
    got.reaction |= c.mode == Mode::kReaction;
    got.zero_g |= c.mode == Mode::kZeroG;
    if (is_safe_state(c.mode) && !got.safe) got.safe = true, got.safe_mode = c.mode, got.fault = c.fault;
    if (is_safe_state(c.mode) && !lost && k != int(t_nan / dt)) {
      const double e = (c.x - x).norm();
      if (e < 1e-9)
        ++tracked;
      else
        ++untracked;
      if (!(e <= track_err)) track_err = e;
    }
    last_mode = c.mode;
    // the plant's next cycle: the model's dynamics under the commanded torque and the contact,
    // M_x xdd + C_x xd + g_x + F_fr = F_m + F_ext (semi-implicit Euler); in a safe state moved by
    // hand at 1 cm/s
    const Vec3 v_last = v;
    if (is_safe_state(c.mode)) {
      v = Vec3(0.0, 0.01, 0.0);
    } else {
      const Vec3 F_m = inv3(plant.J_xqa.transpose()) * c.tau;
      v += dt * inv3(plant.M) * (F_m + F_ext - plant.C * v - plant.g - plant.F_fr);
    }
    x += dt * v;
    a = (v - v_last) / dt;
  }
  got.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  const Events& ev = ctrl.planner().events();
  for (int h = 0; h < ev.n_history; ++h) got.elbow_opening |= ev.history[h] == Executed::kElbowOpening;
  got.target = ev.has_target;
  const bool detected = !std::isnan(ev.detection_s);

  const long checked = heap_allocations();
  ::operator delete(::operator new(sizeof(double)));  // the counter counts: this one must show (a call, never elided)
  const long shown = heap_allocations() - checked;

  std::printf("%s: %d cycles in %.3f s (longest step %.1f us, at %.3f s), %d bridged frames\n", name, got.cycles,
              got.wall_s, 1e6 * got.max_step_s, got.max_step_t, got.bridged);
  const char* paths[] = {"no", "transient", "quasi-static", "at-rest"};
  std::printf("  detection at %.3f s (%s path), max |F^_xy| %.1f N, classified %d (clamping %d, chain %d)\n",
              ev.detection_s, paths[int(ev.detection_path)], got.max_F_hat, int(ev.classified),
              int(ev.classification.clamping), ev.classification.chain);
  std::printf("  history:");
  for (int h = 0; h < ev.n_history; ++h) std::printf(" %s", executed_name(ev.history[h]));
  std::printf(" (elbow opening %d, target %d), releases %d, zero-g %d at %.3f s, press stops %d\n",
              int(got.elbow_opening), int(got.target), ev.releases, int(got.zero_g), ev.zero_g_s, ev.press_stops);
  std::printf("  reaction %d (%d contacts from the task), safe state %d (mode %d, fault %d), final mode %d at "
              "(%g, %g, %g), tracked within %.2g m in %d of %d cycles\n",
              int(got.reaction), got.detections, int(got.safe), int(got.safe_mode), int(got.fault), int(c.mode), x[0],
              x[1], x[2], track_err, tracked, tracked + untracked);
  const Trip& trip = ctrl.supervisor().trip_record();
  std::printf("  trip at %.3f s: value %g, limit %g, qa (%g, %g, %g), tau (%g, %g, %g)\n", trip.t, trip.value,
              trip.limit, trip.qa[0], trip.qa[1], trip.qa[2], trip.tau[0], trip.tau[1], trip.tau[2]);
  std::printf("  %ld heap allocations in step(), the check one %ld\n", got.allocations, shown);

  bool ok = shown == 1 && got.allocations == 0;
  const struct {
    bool reached;
    const char* what;
  } needed[] = {{detected, "a detection"},
                {got.reaction, "a reaction (Mode::kReaction)"},
                {got.elbow_opening || got.target, "an elbow opening (or its planned target)"},
                {got.zero_g, "zero-g"},
                {got.safe && got.fault == Fault::kMeasurementNonfinite, "the safe state of the NaN sample"},
                {got.safe && tracked > 2000 && untracked == 0,
                 "a safe state that tracks the robot (the reported pose within 1 nm of the plant's)"}};
  for (const auto& n : needed)
    if (!n.reached) {
      std::fprintf(stderr, "%s: the run never reached %s\n", name, n.what);
      ok = false;
    }
  if (got.allocations != 0) std::fprintf(stderr, "%s: step() allocated %ld times\n", name, got.allocations);
  return ok;
}

int main() {
  const Robot robot = bench();
  const ControllerConfig momentum = defaults();
  ControllerConfig kalman = defaults();
  if (!use_kalman(robot, kalman)) {
    std::fprintf(stderr, "no steady-state Kalman gain\n");
    return 2;
  }
  const Mat32& g = kalman.kalman_gains.gain;
  std::printf("kalman gains (p, F): x (%.6g, %.6g), y (%.6g, %.6g), phi (%.6g, %.6g)\n", g(0, 0), g(0, 1), g(1, 0),
              g(1, 1), g(2, 0), g(2, 1));
  ControllerConfig fusion = defaults();
  if (!use_fusion(fusion)) {
    std::fprintf(stderr, "no steady-state fusion gains\n");
    return 2;
  }
  const FusionGains& fg = fusion.fusion_gains;
  std::printf("fusion gains: K_x (%.6g, %.6g; %.6g, %.6g; %.6g, %.6g; %.6g, %.6g), K_phi_pose (%.6g, %.6g, %.6g)\n",
              fg.K_x(0, 0), fg.K_x(0, 1), fg.K_x(1, 0), fg.K_x(1, 1), fg.K_x(2, 0), fg.K_x(2, 1), fg.K_x(3, 0),
              fg.K_x(3, 1), fg.K_phi_pose[0], fg.K_phi_pose[1], fg.K_phi_pose[2]);
  std::printf("  K_phi (%.6g, %.6g; %.6g, %.6g; %.6g, %.6g; %.6g, %.6g)\n", fg.K_phi(0, 0), fg.K_phi(0, 1),
              fg.K_phi(1, 0), fg.K_phi(1, 1), fg.K_phi(2, 0), fg.K_phi(2, 1), fg.K_phi(3, 0), fg.K_phi(3, 1));
  const bool ok_momentum = run("momentum", robot, momentum);
  const bool ok_kalman = run("kalman", robot, kalman);
  const bool ok_fusion = run("fusion", robot, fusion);
  return ok_momentum && ok_kalman && ok_fusion ? 0 : 1;
}
