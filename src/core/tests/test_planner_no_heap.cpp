// The planner's cycle allocates nothing: a replaced global operator new counts every heap
// allocation while Planner::step runs 60000 cycles of piecewise-constant random situations (the
// estimate, the detector's verdicts and squeeze reading, the robot at rest or moving into the
// contact) for every strategy with a clamping and a collision oracle, reset every 2000 cycles (the
// reset is the construction's: it may allocate, it is not counted). Fails on one allocation, or
// unless the runs reached every action: reactions, zero-g, releases, stops, a correction and a probe
// at rest.
//
//   test_planner_no_heap
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <new>

#include "parasafe/planner.hpp"
#include "count_new.hpp"
#include "parasafe_test_config.hpp"

using namespace parasafe;
using namespace parasafe::test_config;

namespace {
double uniform(unsigned& s, double lo, double hi) {  // a small LCG: no <random> state to construct
  s = s * 1664525u + 1013904223u;
  return lo + (hi - lo) * (s >> 8) / double(1u << 24);
}
}  // namespace

int main() {
  const Robot r = bench();
  const ControllerConfig d = momentum_defaults();  // the controller's margins, stiffness and squeeze path
  const OracleClassifier clamping{true, 1}, collision{false, 0};
  const Vec3 x0(0.01, -0.02, 0.05);
  Vec9 q;
  int failed = -1;
  if (inverse_kinematics(r, x0, q, failed) != Status::kOk) return 2;
  ModelState rest, moving;
  model_update(r, Vec3(q[0], q[3], q[6]), Vec3::Zero(), x0, rest);
  if (rest.status != Status::kOk) return 2;
  const Trajectory task = hold(x0, 0.0);
  unsigned seed = 7;
  long during = 0;
  int reactions = 0, zero_gs = 0, releases = 0, stops = 0, corrections = 0, brake_backs = 0, probes = 0, cycles = 0;
  double sink = 0.0;
  for (int s = 1; s < kStrategies; ++s)
    for (const OracleClassifier* oracle : {&clamping, &collision}) {
      ClassifierRef ref;
      ref.oracle = oracle;
      const ReactionConfig config = reaction_defaults(Strategy(s), kMaxReleases);
      Planner planner(r, task, d.K, config, ref, d.margins, d.squeeze_lever_m, d.squeeze_distance_m,
                      d.squeeze_rest_floor_Nm, d.stiffness_blend_s);
      for (int run = 0; run < 5; ++run) {
        planner.reset(task);
        Detection det;
        Vec3 F = Vec3::Zero();
        bool is_moving = false;
        const long before = heap_allocations();
        for (int k = 0, left = 0; k < 2000; ++k, --left) {
          if (left <= 0) {  // a new situation for the next 20-300 cycles
            left = 20 + int(uniform(seed, 0.0, 280.0));
            const double level = uniform(seed, 0.0, 1.0);
            const double ang = uniform(seed, -kPi, kPi), mag = level < 0.3 ? 1.0 : (level < 0.85 ? 25.0 : 80.0);
            F = Vec3(mag * std::cos(ang), mag * std::sin(ang), uniform(seed, -0.5, 0.5));
            det.eps_r = Vec3(8.0 + uniform(seed, 0.0, 4.0), 8.0, 0.8);
            det.eps_g = Vec3(40.0, 40.0, 4.0);
            det.transient = mag > 8.0;
            det.gross = mag > 40.0;
            const int chain = int(uniform(seed, 0.0, 4.0));  // 0: none
            det.quasi_static = chain != 0 && level > 0.5;
            det.chain = det.quasi_static ? chain : 0;
            det.squeeze = SqueezeReading();
            det.squeeze.loaded = det.quasi_static;
            det.squeeze.chain = det.chain;
            det.squeeze.squeeze_N = det.quasi_static ? uniform(seed, 5.0, 40.0) : 0.0;
            for (int i = 0; i < kChains; ++i) {
              det.squeeze.opening_torque[i] = uniform(seed, -0.5, 2.0);
              det.squeeze.free[i] = det.squeeze.opening_torque[i] < 0.3;
              det.squeeze.above_floor[i] = det.squeeze.opening_torque[i] > 1.0;
              det.squeeze.closed_since_onset[i] = uniform(seed, 0.0, 0.05);
            }
            // moving into the contact (xd . F^ < 0) or at rest
            is_moving = uniform(seed, 0.0, 1.0) < 0.4;
            moving = rest;
            // at 0.2 m/s, above rest_speed: a detection brakes back first
            if (is_moving) moving.xd = -0.2 * F / (F.norm() + 1e-9);
          }
          const PlannerOutput& out = planner.step(0.001 * k, F, det, is_moving ? moving : rest);
          sink += out.x_d[0] + out.xdd_d[1] + out.K[0];
          ++cycles;
        }
        during += heap_allocations() - before;
        const Events& ev = planner.events();
        for (int h = 0; h < ev.n_history; ++h) {
          reactions += ev.history[h] != Executed::kZeroG && ev.history[h] != Executed::kHold &&
                       ev.history[h] != Executed::kBrakeBack;
          brake_backs += ev.history[h] == Executed::kBrakeBack;
          zero_gs += ev.history[h] == Executed::kZeroG;
        }
        releases += ev.releases;
        stops += ev.press_stops;
        corrections += !std::isnan(ev.corrected_s);
        probes += ev.rest_probes;
      }
    }
  const long checked = heap_allocations();
  ::operator delete(::operator new(sizeof(double)));  // the counter counts: this one must show (a call, never elided)
  const long shown = heap_allocations() - checked;
  std::printf(
      "%d cycles: %d reactions, %d brake backs, %d zero-g, %d releases, %d stops, %d corrections, %d probes at rest; "
      "%ld heap allocations (%g)\n",
      cycles, reactions, brake_backs, zero_gs, releases, stops, corrections, probes, during, sink);
  const bool all_paths =
      reactions > 0 && brake_backs > 0 && zero_gs > 0 && releases > 0 && stops > 0 && corrections > 0 && probes > 0;
  return during == 0 && shown == 1 && all_paths ? 0 : 1;
}
