#include "engine/constraints/clip_constraints.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "engine/skeleton/measure.h"

namespace motionmill {

double ease_smoothstep(double t) {
  t = std::clamp(t, 0.0, 1.0);
  return t * t * (3.0 - 2.0 * t);
}

double span_ramp(long long frame, long long first, long long last, int blend_frames) {
  if (frame >= first && frame <= last) return 1.0;
  const long long d = frame < first ? first - frame : frame - last;
  if (d > blend_frames) return 0.0;
  return ease_smoothstep(1.0 - static_cast<double>(d) / static_cast<double>(blend_frames + 1));
}

std::vector<double> rest_clearances(const Skeleton& s, Axis up) {
  const int a = axis_index(up);
  const std::vector<Vec3> pts = rest_points_with_end_sites(s);
  double lowest = 0;
  for (size_t i = 0; i < pts.size(); ++i) lowest = i == 0 ? pts[i][a] : std::min(lowest, pts[i][a]);
  std::vector<double> out(static_cast<size_t>(s.num_joints()));
  for (size_t j = 0; j < out.size(); ++j) out[j] = pts[j][a] - lowest;
  return out;
}

std::span<const FrameTerm> ClipConstraints::terms(long long frame) const {
  if (frame < 0 || frame >= num_frames()) return {};
  const size_t b = frame_begin_[static_cast<size_t>(frame)];
  const size_t e = frame_begin_[static_cast<size_t>(frame) + 1];
  return std::span<const FrameTerm>(terms_).subspan(b, e - b);
}

long long ClipConstraints::num_active_frames() const {
  long long n = 0;
  for (long long f = 0; f < num_frames(); ++f) n += active(f) ? 1 : 0;
  return n;
}

namespace {

Status check_context(const ConstraintContext& ctx, long long* out_frames) {
  if (ctx.target == nullptr) return error(ErrorCode::kInvalidArgument, "constraint context: target is null");
  if (ctx.unconstrained_target == nullptr)
    return error(ErrorCode::kInvalidArgument, "constraint context: unconstrained_target is null");
  const auto jt = static_cast<size_t>(ctx.target->num_joints());
  if (jt == 0) return error(ErrorCode::kInvalidArgument, "constraint context: target skeleton has no joints");
  const Poses& u = *ctx.unconstrained_target;
  if (static_cast<size_t>(u.num_joints) != jt || u.positions.size() % jt != 0)
    return error(ErrorCode::kInvalidArgument,
                 "constraint context: unconstrained_target has " + std::to_string(u.num_joints) +
                     " joints and " + std::to_string(u.positions.size()) + " positions, need a multiple of " +
                     std::to_string(jt) + " (target joints)");
  const long long frames = static_cast<long long>(u.positions.size() / jt);
  if (ctx.reference != nullptr) {
    const Poses& r = *ctx.reference;
    if (r.num_joints <= 0 || r.positions.size() != static_cast<size_t>(frames) * static_cast<size_t>(r.num_joints))
      return error(ErrorCode::kInvalidArgument,
                   "constraint context: reference poses have " + std::to_string(r.positions.size()) +
                       " positions, need " + std::to_string(frames) + " frames x " +
                       std::to_string(r.num_joints) + " joints");
    if (!ctx.reference_mapped_positions.empty() &&
        ctx.reference_mapped_positions.size() != r.positions.size())
      return error(ErrorCode::kInvalidArgument,
                   "constraint context: reference_mapped_positions: size " +
                       std::to_string(ctx.reference_mapped_positions.size()) + ", need " +
                       std::to_string(r.positions.size()) + " (frames x reference joints)");
  }
  if (!ctx.reference_of_target.empty() && ctx.reference_of_target.size() != jt)
    return error(ErrorCode::kInvalidArgument, "constraint context: reference_of_target: size " +
                                                  std::to_string(ctx.reference_of_target.size()) +
                                                  ", need " + std::to_string(jt) + " (target joints)");
  if (ctx.blend_frames < 0)
    return error(ErrorCode::kInvalidArgument,
                 "blend_frames must be >= 0, got " + std::to_string(ctx.blend_frames));
  if (!(ctx.fps > 0) || !std::isfinite(ctx.fps))
    return error(ErrorCode::kInvalidArgument, "fps must be > 0, got " + std::to_string(ctx.fps));
  if (!std::isfinite(ctx.floor_height))
    return error(ErrorCode::kInvalidArgument, "floor_height must be finite");
  *out_frames = frames;
  return {};
}

// The reference joint of target joint j, or kNoParent.
JointIndex reference_joint(const ConstraintContext& ctx, JointIndex j) {
  if (ctx.reference == nullptr || ctx.reference_of_target.empty()) return kNoParent;
  const JointIndex r = ctx.reference_of_target[static_cast<size_t>(j)];
  return (r >= 0 && r < ctx.reference->num_joints) ? r : kNoParent;
}

// Per-frame data a touch needs; validated once per constraint.
struct TouchRefs {
  JointIndex r0 = kNoParent, r1 = kNoParent;
};

Result<TouchRefs> touch_refs(const Constraint& c, int index, const ConstraintContext& ctx) {
  TouchRefs t{reference_joint(ctx, c.joints[0]), reference_joint(ctx, c.joints[1])};
  const bool mapped = t.r0 != kNoParent && t.r1 != kNoParent;
  const std::string what =
      "constraint " + std::to_string(index) + " (" + describe_constraint(c, *ctx.target) + ")";
  if (!c.distance && !mapped)
    return error(ErrorCode::kInvalidArgument,
                 what + ": distance = reference needs both joints mapped to reference joints; give a number");
  if (c.meet_at_reference && (!mapped || ctx.reference_mapped_positions.empty()))
    return error(ErrorCode::kInvalidArgument,
                 what + ": target = reference needs both joints mapped and the reference positions mapped "
                        "into the target world");
  return t;
}

}  // namespace

Result<ClipConstraints> ClipConstraints::build(const std::vector<Constraint>& constraints,
                                               const ConstraintContext& ctx) {
  long long frames = 0;
  MOTIONMILL_RETURN_IF_ERROR(check_context(ctx, &frames));
  const Skeleton& target = *ctx.target;
  const Poses& unc = *ctx.unconstrained_target;
  const int up = axis_index(ctx.up_axis);
  const Vec3 up_dir = Vec3::Unit(up);
  const std::vector<double> clearance = rest_clearances(target, ctx.up_axis);
  const int blend = ctx.blend_frames;

  ClipConstraints out;
  out.constraints_ = constraints;
  out.up_axis_ = ctx.up_axis;
  out.floor_height_ = ctx.floor_height;

  // Terms per frame, gathered then packed (CSR) in constraint order, so the term order of a
  // frame is deterministic.
  std::vector<std::vector<FrameTerm>> per_frame(static_cast<size_t>(frames));
  for (size_t ci = 0; ci < constraints.size(); ++ci) {
    const Constraint& c = constraints[ci];
    const int index = static_cast<int>(ci);
    MOTIONMILL_RETURN_IF_ERROR(validate_constraint(c, index, target, frames));
    if (c.weight == 0) continue;
    TouchRefs refs;
    if (c.type == ConstraintType::kTouch) {
      MOTIONMILL_ASSIGN_OR_RETURN(refs, touch_refs(c, index, ctx));
    }
    const JointIndex j0 = c.joints[0];
    Vec3 plant_point = Vec3::Zero();
    if (c.type == ConstraintType::kPlant) {
      for (long long f = c.first; f <= c.last; ++f) plant_point += unc.position(f, j0);
      plant_point /= static_cast<double>(c.last - c.first + 1);
      // Vertically the mean unconstrained height, but never below floor + rest clearance:
      // forcing the rest clearance exactly is unreachable when the captured stance holds the
      // joint higher than the rest pose does (a straight leg cannot push the ankle lower).
      plant_point[up] = std::max(plant_point[up], ctx.floor_height + clearance[static_cast<size_t>(j0)]);
    }
    const long long lo = std::max<long long>(0, c.first - blend);
    const long long hi = std::min<long long>(frames - 1, c.last + blend);
    for (long long f = lo; f <= hi; ++f) {
      const double s = span_ramp(f, c.first, c.last, blend);
      if (s <= 0) continue;
      FrameTerm t;
      t.type = c.type;
      t.constraint = index;
      t.weight = c.weight * s;
      t.ramp = s;
      auto blended = [&](JointIndex j, const Vec3& goal) {
        const Vec3& x = unc.position(f, j);
        return Vec3(x + s * (goal - x));
      };
      std::vector<FrameTerm>& list = per_frame[static_cast<size_t>(f)];
      switch (c.type) {
        case ConstraintType::kPin:
          t.joint = j0;
          t.target = blended(j0, c.point);
          list.push_back(t);
          break;
        case ConstraintType::kPlant:
          t.joint = j0;
          t.target = blended(j0, plant_point);
          list.push_back(t);
          break;
        case ConstraintType::kFloor:
          t.kind = TermKind::kAbove;
          t.joint = j0;
          t.normal = up_dir;
          t.level = ctx.floor_height + clearance[static_cast<size_t>(j0)];
          list.push_back(t);
          break;
        case ConstraintType::kTouch: {
          const JointIndex j1 = c.joints[1];
          const Vec3& a = unc.position(f, j0);
          const Vec3& b = unc.position(f, j1);
          const size_t jr = ctx.reference != nullptr ? static_cast<size_t>(ctx.reference->num_joints) : 0;
          auto mapped_ref = [&](JointIndex r) -> const Vec3& {
            return ctx.reference_mapped_positions[static_cast<size_t>(f) * jr + static_cast<size_t>(r)];
          };
          const Vec3 mid = c.meet_at_reference ? Vec3(0.5 * (mapped_ref(refs.r0) + mapped_ref(refs.r1)))
                                               : Vec3(0.5 * (a + b));
          double d = 0;
          if (c.distance) {
            d = *c.distance;
          } else {
            d = (ctx.reference->position(f, refs.r1) - ctx.reference->position(f, refs.r0)).norm();
          }
          Vec3 dir = b - a;
          // Scale-free "coincide" test: relative to the skeleton's rest extent.
          const double eps = 1e-9 * std::max(1.0, skeleton_size(target));
          if (dir.norm() <= eps && refs.r0 != kNoParent && refs.r1 != kNoParent) {
            dir = ctx.reference_mapped_positions.empty()
                      ? Vec3(ctx.reference->position(f, refs.r1) - ctx.reference->position(f, refs.r0))
                      : Vec3(mapped_ref(refs.r1) - mapped_ref(refs.r0));
          }
          dir = dir.norm() > eps ? Vec3(dir.normalized()) : Vec3::Zero();
          t.joint = j0;
          t.target = blended(j0, mid - 0.5 * d * dir);
          list.push_back(t);
          t.joint = j1;
          t.target = blended(j1, mid + 0.5 * d * dir);
          list.push_back(t);
          break;
        }
      }
    }
  }
  out.frame_begin_.assign(static_cast<size_t>(frames) + 1, 0);
  for (size_t f = 0; f < per_frame.size(); ++f) {
    int rows = 0;
    for (const FrameTerm& t : per_frame[f]) {
      out.terms_.push_back(t);
      rows += term_rows(t);
    }
    out.max_rows_ = std::max(out.max_rows_, rows);
    out.frame_begin_[f + 1] = out.terms_.size();
  }
  return out;
}

}  // namespace motionmill
