#include "parasafe/reactions.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "parasafe/features.hpp"
#include "parasafe/line_of_action.hpp"

namespace parasafe {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
double sign(double v) { return v > 0.0 ? 1.0 : (v < 0.0 ? -1.0 : (v == 0.0 ? 0.0 : v)); }  // NumPy's np.sign

Vec3 mul(const Mat3& A, const Vec3& v) {  // row by row, left to right
  Vec3 out;
  for (int i = 0; i < 3; ++i) out[i] = A(i, 0) * v[0] + A(i, 1) * v[1] + A(i, 2) * v[2];
  return out;
}
Vec3 mul_transposed(const Mat3& A, const Vec3& v) {  // A^T v
  Vec3 out;
  for (int j = 0; j < 3; ++j) out[j] = A(0, j) * v[0] + A(1, j) * v[1] + A(2, j) * v[2];
  return out;
}

ReactionPlan target_plan(Executed name, const Vec3& target) {
  ReactionPlan p;
  p.name = name;
  p.zero_g = false;
  p.target = target;
  return p;
}

// (2,) the retraction target of eq. (15) from the measured position
Vec2 retracted(const ModelState& st, const ReactionContext& ctx) { return retraction_target(st.x, ctx.F_hat, ctx.distance); }

// the orientation of eq. (20) that opens chain ``chain``'s clamping angle pi - qp_i
double opened(const ModelState& st, const ReactionContext& ctx, int chain) {
  return opening_target(st.x[2], elbow_angle_rate(st.J_qx, chain), ctx.opening_angle);
}

ReactionPlan retraction(const ModelState& st, const ReactionContext& ctx) {
  const Vec2 xy = retracted(st, ctx);
  return target_plan(Executed::kRetraction, Vec3(xy[0], xy[1], ctx.task_pose[2]));
}

ReactionPlan elbow_opening(const Robot& r, const ModelState& st, const ReactionContext& ctx) {
  if (ctx.chain == 0) {
    ReactionPlan p = retraction(st, ctx);
    p.notes.add(Note{ctx.t, NoteCode::kNoChainRetraction, 0, 0.0, 0.0});
    return p;
  }
  return elbow_opening_plan(r, st, ctx, ctx.chain);
}
}  // namespace

const char* strategy_name(Strategy s) {
  switch (s) {
    case Strategy::kNone: return "none";
    case Strategy::kZeroG: return "zero_g";
    case Strategy::kRetraction: return "retraction";
    case Strategy::kStructureOpening: return "structure_opening";
    case Strategy::kRetractionStructureOpening: return "retraction+structure_opening";
    case Strategy::kElbowOpening: return "elbow_opening";
    case Strategy::kAuto: return "auto";
  }
  return "?";
}

const char* executed_name(Executed e) {
  switch (e) {
    case Executed::kNone: return "none";
    case Executed::kZeroG: return "zero_g";
    case Executed::kRetraction: return "retraction";
    case Executed::kStructureOpening: return "structure_opening";
    case Executed::kRetractionStructureOpening: return "retraction+structure_opening";
    case Executed::kElbowOpening: return "elbow_opening";
    case Executed::kHold: return "hold";
    case Executed::kBrakeBack: return "brake_back";
    case Executed::kRetrace: return "retrace";
  }
  return "?";
}

bool needs_chain(Strategy s) {
  return s == Strategy::kStructureOpening || s == Strategy::kRetractionStructureOpening ||
         s == Strategy::kElbowOpening || s == Strategy::kAuto;
}

bool reacts(Strategy s) { return s != Strategy::kNone; }

ReactionPlan elbow_opening_plan(const Robot& r, const ModelState& st, const ReactionContext& ctx, int chain) {
  const OpeningStep step = opening_step(r, st.q, st.x, chain, ctx.elbow_opening_angle, ctx.clearance, ctx.margins);
  ReactionPlan p;
  p.notes = step.notes;
  for (int k = 0; k < p.notes.size; ++k) p.notes.items[k].t = ctx.t;
  if (!step.found) {
    p.name = Executed::kZeroG;
    return p;
  }
  p.name = Executed::kElbowOpening;
  p.zero_g = false;
  p.target = step.target;
  return p;
}

ReactionPlan plan_reaction(Strategy strategy, const Robot& r, const ModelState& st, const ReactionContext& ctx) {
  const Vec3& x = st.x;
  switch (strategy) {
    case Strategy::kZeroG: {
      ReactionPlan p;
      p.name = Executed::kZeroG;
      return p;
    }
    case Strategy::kRetraction:
      return retraction(st, ctx);
    case Strategy::kStructureOpening: {
      if (ctx.chain == 0) {
        ReactionPlan p = target_plan(Executed::kHold, Vec3(x[0], x[1], ctx.task_pose[2]));
        p.notes.add(Note{ctx.t, NoteCode::kNoChainOrientationKept, 0, 0.0, 0.0});
        return p;
      }
      return target_plan(Executed::kStructureOpening, Vec3(x[0], x[1], opened(st, ctx, ctx.chain)));
    }
    case Strategy::kRetractionStructureOpening: {
      const Vec2 xy = retracted(st, ctx);
      if (ctx.chain == 0) {
        ReactionPlan p = target_plan(Executed::kRetraction, Vec3(xy[0], xy[1], ctx.task_pose[2]));
        p.notes.add(Note{ctx.t, NoteCode::kNoChainOrientationKept, 0, 0.0, 0.0});
        return p;
      }
      return target_plan(Executed::kRetractionStructureOpening, Vec3(xy[0], xy[1], opened(st, ctx, ctx.chain)));
    }
    case Strategy::kElbowOpening:
      return elbow_opening(r, st, ctx);
    case Strategy::kAuto: {
      const bool clamping = ctx.squeeze || (ctx.has_classification && ctx.classification.clamping);
      return clamping ? elbow_opening(r, st, ctx) : retraction(st, ctx);
    }
    case Strategy::kNone:
      break;
  }
  return ReactionPlan{};  // strategy none does not react (the planner never asks)
}

double acceleration_capacity(const ModelState& st, const Vec3& u, double cap) {
  const Vec3 load = mul(st.C, st.xd) + st.g + st.F_fr;
  const Vec3 bias = mul_transposed(st.J_xqa, load);
  double best = kInf;
  for (double s : {-1.0, 1.0}) {
    const Vec3 per = mul_transposed(st.J_xqa, mul(st.M, s * u));  // Nm per unit of k
    for (int j = 0; j < 3; ++j)
      if (std::abs(per[j]) > 1e-12) best = std::min(best, (cap - sign(per[j]) * bias[j]) / std::abs(per[j]));
  }
  return std::max(best, 0.0);
}

MotionLimits motor_limited(const MotionLimits& limits, const ModelState& st, double torque_limit, double margin,
                           const Vec3& direction) {
  const double cap = margin * torque_limit;
  const Vec3& a = limits.acceleration;
  double k = kInf;
  for (double sx : {-1.0, 1.0})
    for (double sy : {-1.0, 1.0})
      for (double sp : {-1.0, 1.0}) k = std::min(k, acceleration_capacity(st, Vec3(a[0] * sx, a[1] * sy, a[2] * sp), cap));
  Vec3 a_new = std::min(1.0, k) * a;
  const double norm = std::sqrt(direction[0] * direction[0] + direction[1] * direction[1] + direction[2] * direction[2]);
  if (norm > 1e-9) {
    const Vec3 unit = direction / norm;
    const double along = acceleration_capacity(st, unit, cap);
    for (int j = 0; j < 3; ++j) a_new[j] = std::max(a_new[j], std::min(a[j], along * (std::abs(direction[j]) / norm)));
  }
  MotionLimits out;
  out.velocity = limits.velocity;
  for (int j = 0; j < 3; ++j) {
    a_new[j] = std::max(a_new[j], 1e-3 * a[j]);  // never a zero limit: Ruckig needs > 0
    out.acceleration[j] = a_new[j];
    out.jerk[j] = limits.jerk[j] * (a_new[j] / a[j]);
  }
  return out;
}

}  // namespace parasafe
