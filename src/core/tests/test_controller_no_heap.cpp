// The whole compiled cycle allocates nothing: a replaced global operator new counts every heap
// allocation inside Controller::step while 12,000 cycles (12 s at 1 kHz) of a clamping run go
// through it, once per estimator (the paper's momentum observer, the momentum Kalman filter, the
// IMU fusion): a straight task motion, then a squeeze on link 2 of chain 1 (its wrench on the
// platform passes through C_1) that the oracle classifies as the clamping of chain 1, the
// detection, the reaction (Algorithm 1 with the elbow opening, planned by Ruckig in the cycle), a
// push beyond eps_g (zero-g), lost frames bridged by the last command, and one non-finite encoder
// sample late in the run that trips the supervisor into a safe state, which keeps tracking the
// robot. The configuration is control.settings' defaults with the gains control.estimators designs
// (scripts/core_test_config.py writes them as core_config.py fills them). The plant is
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
#include "count_new.hpp"
#include "parasafe_test_config.hpp"

using namespace parasafe;
using namespace parasafe::test_config;

namespace {
const double deg = kPi / 180.0;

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
  // control.settings' defaults per estimator, their gains designed by control.estimators
  // (parasafe_test_config.hpp, written from Python at each build)
  const ControllerConfig momentum = momentum_defaults(), kalman = kalman_defaults(), fusion = fusion_defaults();
  const bool ok_momentum = run("momentum", robot, momentum);
  const bool ok_kalman = run("kalman", robot, kalman);
  const bool ok_fusion = run("fusion", robot, fusion);
  return ok_momentum && ok_kalman && ok_fusion ? 0 : 1;
}
