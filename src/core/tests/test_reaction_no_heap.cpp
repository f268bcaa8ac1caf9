// The per-detection functions allocate nothing: a replaced global operator new counts every heap
// allocation while the features, both classifiers, every strategy's plan, the elbow-opening step and
// motor_limited run at 500 poses of the test bench (its robot file's geometry). Fails on one.
//
//   test_reaction_no_heap src/parasafe/data/classifier/weights.bin
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <new>

#include "parasafe/classifier.hpp"
#include "parasafe/features.hpp"
#include "parasafe/reactions.hpp"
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

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s WEIGHTS_FILE\n", argv[0]);
    return 2;
  }
  FnnClassifier fnn;
  const FnnLoad loaded = fnn.load(argv[1]);  // construction: allocating is allowed
  if (!loaded.ok()) {
    std::fprintf(stderr, "%s: %s\n", argv[1], loaded.detail.c_str());
    return 2;
  }
  const Robot r = bench();
  const ControllerConfig d = momentum_defaults();  // the controller's margins and reaction settings
  const ReactionConfig& rc = d.reaction;
  unsigned seed = 1;
  int states = 0, found = 0;
  double sink = 0.0;
  const long before = heap_allocations();
  for (int k = 0; k < 500; ++k) {
    const Vec3 x(uniform(seed, -0.1, 0.1), uniform(seed, -0.1, 0.1), uniform(seed, -0.3, 0.3));
    Vec9 q;
    int failed = -1;
    if (inverse_kinematics(r, x, q, failed) != Status::kOk) continue;
    ModelState st;
    model_update(r, Vec3(q[0], q[3], q[6]), Vec3(uniform(seed, -1, 1), uniform(seed, -1, 1), uniform(seed, -1, 1)), x,
                 st);
    if (st.status != Status::kOk) continue;
    ++states;
    const Vec3 F(uniform(seed, -30, 30), uniform(seed, -30, 30), uniform(seed, -3, 3));
    const Features z = contact_features(st, F);
    ReactionContext ctx;
    ctx.t = 0.001 * k;
    ctx.F_hat = F;
    ctx.task_pose = x;
    ctx.distance = rc.distance;
    ctx.opening_angle = rc.opening_angle;
    ctx.has_classification = true;
    ctx.classification = fnn.classify(z);
    ctx.chain = ctx.classification.chain != 0 ? ctx.classification.chain : 1 + k % 3;
    ctx.elbow_opening_angle = rc.elbow_opening_angle;
    ctx.clearance = rc.clearance;
    ctx.margins = d.margins;
    sink += OracleClassifier{true, 2}.classify().p_clamping;
    for (int s = 0; s < kStrategies; ++s) {
      const ReactionPlan plan = plan_reaction(Strategy(s), r, st, ctx);
      sink += plan.target[0] + plan.notes.size;
      found += plan.name == Executed::kElbowOpening;
    }
    sink += motor_limited(rc.limits, st, r.p.torque_limit, rc.torque_margin, F).acceleration[0];
  }
  const long during = heap_allocations() - before;
  ::operator delete(::operator new(sizeof(double)));  // the counter counts: this one must show (a call, never elided)
  const long shown = heap_allocations() - before - during;
  std::printf("%d states, %d elbow openings, %ld heap allocations, the check one %ld (%g)\n", states, found, during,
              shown, sink);
  return during == 0 && shown == 1 && states > 400 && found > 100 ? 0 : 1;
}
