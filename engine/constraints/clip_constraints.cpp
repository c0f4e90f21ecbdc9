#include "engine/constraints/clip_constraints.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>

#include "engine/motion/motion.h"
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

int effective_blend_frames(int blend_frames, double blend_seconds, double fps) {
  if (!(blend_seconds > 0) || !(fps > 0) || !std::isfinite(blend_seconds * fps)) return blend_frames;
  const double by_time = std::min(std::round(blend_seconds * fps), 1e6);  // bounded: a ramp, not a clip
  return std::max(blend_frames, static_cast<int>(by_time));
}

std::vector<double> rest_clearances(const Skeleton& s, Axis up) {
  return pose_clearances(s, std::vector<Quat>(static_cast<size_t>(s.num_joints()), Quat::Identity()), up);
}

std::vector<double> pose_clearances(const Skeleton& s, std::span<const Quat> global_rotations, Axis up) {
  const int a = axis_index(up);
  const auto n = static_cast<size_t>(s.num_joints());
  const std::vector<Vec3> x = positions_of_global_pose(s, global_rotations);
  double lowest = INFINITY;
  for (JointIndex j = 0; j < s.num_joints(); ++j) {
    const auto ju = static_cast<size_t>(j);
    lowest = std::min(lowest, x[ju][a]);
    if (const auto& es = s.end_site(j)) lowest = std::min(lowest, (x[ju] + global_rotations[ju] * *es)[a]);
  }
  std::vector<double> out(n);
  for (size_t j = 0; j < n; ++j) out[j] = x[j][a] - lowest;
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
  if (!ctx.standing_rotations.empty() && ctx.standing_rotations.size() != jt)
    return error(ErrorCode::kInvalidArgument, "constraint context: standing_rotations: size " +
                                                  std::to_string(ctx.standing_rotations.size()) +
                                                  ", need " + std::to_string(jt) + " (target joints)");
  if (ctx.blend_frames < 0)
    return error(ErrorCode::kInvalidArgument,
                 "blend_frames must be >= 0, got " + std::to_string(ctx.blend_frames));
  if (!(ctx.blend_seconds >= 0) || !std::isfinite(ctx.blend_seconds))
    return error(ErrorCode::kInvalidArgument,
                 "blend_seconds must be finite and >= 0, got " + std::to_string(ctx.blend_seconds));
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

// The hip joint of a foot joint's leg: two bones above the ankle, where the ankle is the
// joint itself or, for a toe (its parent is a foot joint too), its parent. kNoParent when
// the chain is shorter (then every ancestor may move).
JointIndex leg_chain_root(const Skeleton& s, JointIndex j, const std::vector<std::uint8_t>& foot_joint) {
  JointIndex a = j;
  if (s.parent(j) != kNoParent && foot_joint[static_cast<size_t>(s.parent(j))]) a = s.parent(j);
  for (int bone = 0; bone < 2; ++bone) {
    if (a == kNoParent) return kNoParent;
    a = s.parent(a);
  }
  return a;
}

// The lowest joint above every marked joint (kNoParent when none is marked).
JointIndex common_ancestor(const Skeleton& s, const std::vector<std::uint8_t>& marked) {
  std::vector<int> below_count(static_cast<size_t>(s.num_joints()), 0);
  int num_marked = 0;
  for (JointIndex j = 0; j < s.num_joints(); ++j) {
    if (!marked[static_cast<size_t>(j)]) continue;
    ++num_marked;
    for (JointIndex k = j; k != kNoParent; k = s.parent(k)) ++below_count[static_cast<size_t>(k)];
  }
  if (num_marked == 0) return kNoParent;
  // Parents come first, so the last joint above all of them is the lowest.
  JointIndex lowest = kNoParent;
  for (JointIndex j = 0; j < s.num_joints(); ++j)
    if (below_count[static_cast<size_t>(j)] == num_marked) lowest = j;
  return lowest;
}

// A touch's chain root when the clip's feet are held: the child of the pelvis (the lowest
// joint above every foot joint) on the path up from joint j, so that a touch turns the
// arms and spine (or a leg below its hip) but never the pelvis. Turning the pelvis swings a
// free foot, which its plant's ramp then pulls back to the transfer at once: a 0.6-unit
// pop of meta27_walk_clap's left foot at a clap (demo job, jitter_ratio 13). kNoParent
// (every ancestor) when no foot is held or j is not below the pelvis.
JointIndex touch_chain_root(const Skeleton& s, JointIndex pelvis, JointIndex j) {
  if (pelvis == kNoParent) return kNoParent;
  for (JointIndex k = j; k != kNoParent; k = s.parent(k))
    if (s.parent(k) == pelvis) return k;
  return kNoParent;
}

// Short of a dead-straight leg: there no pose is strictly inside the reach, and the hard
// solve cannot converge.
constexpr double kStraight = 1.0 - 1e-6;

// The two bones above `ankle` (thigh and shin): the hip at their top (kNoParent when the
// ankle has no such bones) and their summed length, the leg's full reach.
struct LegAbove {
  JointIndex hip = kNoParent;
  double length = 0;
};
LegAbove leg_above(const Skeleton& s, JointIndex ankle) {
  LegAbove leg;
  JointIndex a = ankle;
  for (int bone = 0; bone < 2 && a != kNoParent && s.parent(a) != kNoParent; ++bone) {
    leg.length += s.offset(a).norm();
    a = s.parent(a);
  }
  if (a != ankle) leg.hip = a;
  return leg;
}

// How far from its hip a planted joint may be held on a frame where the transfer puts it
// `extension` away, for a leg (from planted_leg) of full reach `length`: kReach of the
// length, or the transfer's own extension when that is longer, short of dead straight
// (kStraight), where no pose is strictly inside the reach and the hard solve cannot converge.
double reach_radius(double length, double extension) {
  constexpr double kReach = 0.995;
  return std::max(kReach * length, std::min(kStraight * length, extension));
}

// The leg that holds planted joint j: the two bones above the ankle, where the ankle is j
// itself or, for a toe whose parent is planted too, its parent (then the foot bone counts).
LegAbove planted_leg(const Skeleton& s, JointIndex j, const std::vector<std::uint8_t>& planted_joint) {
  JointIndex ankle = j;
  double foot = 0;
  if (s.parent(j) != kNoParent && planted_joint[static_cast<size_t>(s.parent(j))]) {
    ankle = s.parent(j);
    foot = s.offset(j).norm();
  }
  LegAbove leg = leg_above(s, ankle);
  leg.length += foot;
  return leg;
}

std::vector<std::uint8_t> planted_joints(const std::vector<Constraint>& cs, int num_joints) {
  std::vector<std::uint8_t> planted(static_cast<size_t>(num_joints), 0);
  for (const Constraint& c : cs)
    if (c.type == ConstraintType::kPlant && c.weight > 0) planted[static_cast<size_t>(c.joints[0])] = 1;
  return planted;
}

// Detected plants lose the frames at their ends where the reference's foot is leaving or
// arriving. Found by height and speed, a walk's ankle plant runs from heel strike through
// heel off, and there the reference's leg is straight while its hip travels on, so the
// ankle rises with it (CMU 12_01: 0.6 units, 4 cm, over a span's last 20 frames). One
// anchor for the whole span then had to sit where the straight leg reaches at both ends,
// above and ahead of where the foot stands, and the knee bent through every stance: on the
// walk retargeted onto its own body the median frame's largest joint change was 22
// degrees (2.4 with the trim). An end frame leaves the span while the reference's joint
// there stands higher than its span's median height by more than kPlantRise of the leg's
// reach (or twice the capture's noise, when larger), or while the span's mean position is
// out of the leg's reach (reach_radius) by more than that, at that frame or on the ramp
// beyond it: a ramp that cannot get there pops the foot when it lets go, while a
// straight-legged stance that sways a little is left to the anchor's small shift in
// plant_anchors. The toe's plant holds the foot through heel off; a foot that slides flat
// in the reference keeps its span, since that sliding is what the plant removes. Judged on
// the reference mapped into the target world (the shape scale, uniform, keeps these
// ratios), not on the target's transfer, whose feet slide by what the proportions change.
// A span keeps at least half its frames (the anchor's shift handles what is left).
// Explicit plants, legs the mapping does not carry whole, and contexts without mapped
// reference positions keep their frames.
constexpr double kPlantRise = 0.01;

void trim_detected_plants(std::vector<Constraint>& cs, const ConstraintContext& ctx, int blend) {
  if (ctx.reference == nullptr || ctx.reference_of_target.empty()) return;
  const auto nr = static_cast<size_t>(ctx.reference->num_joints);
  if (nr == 0 || ctx.reference_mapped_positions.size() % nr != 0) return;
  const auto frames = static_cast<long long>(ctx.reference_mapped_positions.size() / nr);
  auto ref = [&](long long f, JointIndex r) -> const Vec3& {
    return ctx.reference_mapped_positions[static_cast<size_t>(f) * nr + static_cast<size_t>(r)];
  };
  const int up = axis_index(ctx.up_axis);
  const Skeleton& s = *ctx.target;
  const std::vector<std::uint8_t> planted = planted_joints(cs, s.num_joints());
  for (Constraint& c : cs) {
    if (c.type != ConstraintType::kPlant || !c.detected || c.weight <= 0 || c.last >= frames) continue;
    const JointIndex j = c.joints[0];
    const LegAbove leg = planted_leg(s, j, planted);
    if (leg.hip == kNoParent) continue;
    // The leg's joints from j up to the hip, as the reference's joints.
    std::vector<JointIndex> chain;
    for (JointIndex a = j; a != kNoParent; a = s.parent(a)) {
      chain.push_back(reference_joint(ctx, a));
      if (a == leg.hip) break;
    }
    if (std::find(chain.begin(), chain.end(), kNoParent) != chain.end()) continue;
    double length = 0;  // the reference leg's reach (its bones are rigid: any frame)
    for (size_t b = 0; b + 1 < chain.size(); ++b)
      length += (ref(c.first, chain[b]) - ref(c.first, chain[b + 1])).norm();
    if (!(length > 0)) continue;
    const JointIndex rj = chain.front(), rhip = chain.back();
    std::vector<Vec3> xs;
    std::vector<double> heights;
    for (long long f = c.first; f <= c.last; ++f) {
      xs.push_back(ref(f, rj));
      heights.push_back(xs.back()[up]);
    }
    std::nth_element(heights.begin(), heights.begin() + static_cast<long>(heights.size() / 2), heights.end());
    const double stance = heights[heights.size() / 2];
    // Twice the capture's noise (the median second difference: about 2.4 sigma for white
    // noise of sigma per axis; clean mocap's are a hundredth of kPlantRise).
    const double rise = std::max(kPlantRise * length, 2.0 * second_difference_quantile(xs, 0.5));
    Vec3 sum = Vec3::Zero();
    for (const Vec3& x : xs) sum += x;
    auto leaves = [&](long long end, long long ramp_from, long long ramp_to) {
      if (ref(end, rj)[up] - stance > rise) return true;
      const Vec3 mean = sum / static_cast<double>(c.last - c.first + 1);
      for (long long f = std::max<long long>(0, ramp_from); f <= std::min(frames - 1, ramp_to); ++f) {
        const Vec3& hip = ref(f, rhip);
        if ((mean - hip).norm() > reach_radius(length, (ref(f, rj) - hip).norm()) + rise) return true;
      }
      return false;
    };
    const long long keep = (c.last - c.first + 2) / 2;
    while (c.last - c.first + 1 > keep) {
      if (leaves(c.last, c.last, c.last + blend)) {
        sum -= ref(c.last--, rj);
      } else if (leaves(c.first, c.first - blend, c.first)) {
        sum -= ref(c.first++, rj);
      } else {
        break;
      }
    }
  }
}

// The clearance a floor term keeps for each joint: its standing clearance, times how far
// the reference's own joint dips below its planted height over the clip (the 1st
// percentile of its height above the floor over the median of its heights on its plants'
// frames, at most 1). An ankle sits lower at heel strike, the toes up, than standing flat,
// and a rig without a heel joint has no point of the foot that shows it: held at its
// standing clearance on every frame, the ankle of the CMU walk on the Unreal and Xsens
// layouts was pushed 0.5 up at each heel strike against its plant, and a walk on its own
// Xsens body (a BVH motionmill wrote) jittered 38x. (Scaling each frame's level by that
// frame's dip instead held planted ankles above a reference planted lower than its rest
// clearance: residuals 0.24-0.37 against 0.02-0.07.) Joints without a plant or a mapped
// reference joint keep their standing clearance.
std::vector<double> floor_clearances(const std::vector<double>& clearance, const std::vector<Constraint>& cs,
                                     const ConstraintContext& ctx) {
  std::vector<double> out = clearance;
  if (ctx.reference == nullptr || ctx.reference_of_target.empty()) return out;
  const auto nr = static_cast<size_t>(ctx.reference->num_joints);
  if (nr == 0 || ctx.reference_mapped_positions.size() % nr != 0) return out;
  const auto frames = static_cast<long long>(ctx.reference_mapped_positions.size() / nr);
  const int up = axis_index(ctx.up_axis);
  for (size_t j = 0; j < out.size(); ++j) {
    const JointIndex r = ctx.reference_of_target[j];
    if (r == kNoParent || !(clearance[j] > 0)) continue;
    const auto height = [&](long long f) {
      return ctx.reference_mapped_positions[static_cast<size_t>(f) * nr + static_cast<size_t>(r)][up] - ctx.floor_height;
    };
    std::vector<double> planted;
    for (const Constraint& c : cs) {
      if (c.type != ConstraintType::kPlant || c.weight <= 0 || c.joints[0] != static_cast<JointIndex>(j)) continue;
      for (long long f = c.first; f <= std::min(c.last, frames - 1); ++f) planted.push_back(height(f));
    }
    if (planted.empty()) continue;
    std::nth_element(planted.begin(), planted.begin() + static_cast<long>(planted.size() / 2), planted.end());
    const double stance = planted[planted.size() / 2];
    if (!(stance > 0)) continue;
    std::vector<double> heights(static_cast<size_t>(frames));
    for (long long f = 0; f < frames; ++f) heights[static_cast<size_t>(f)] = height(f);
    const auto low = heights.begin() + static_cast<long>((heights.size() - 1) / 100);
    std::nth_element(heights.begin(), low, heights.end());
    out[j] = clearance[j] * std::clamp(*low / stance, 0.0, 1.0);
  }
  return out;
}

// Anchors of every plant (zero for other types): means lifted to the floor level, then
// overlapping parent/child plants (ankle + toe) made one rigid foot pose (header).
std::vector<Vec3> plant_anchors(const std::vector<Constraint>& cs, const ConstraintContext& ctx,
                                const std::vector<double>& clearance, std::vector<size_t>& out_partner) {
  const Poses& unc = *ctx.unconstrained_target;
  const Skeleton& s = *ctx.target;
  const int up = axis_index(ctx.up_axis);
  std::vector<Vec3> anchor(cs.size(), Vec3::Zero());
  std::vector<double> level(cs.size(), 0.0);
  std::vector<std::uint8_t> paired(cs.size(), 0);
  auto is_plant = [&](size_t i) { return cs[i].type == ConstraintType::kPlant && cs[i].weight > 0; };
  for (size_t i = 0; i < cs.size(); ++i) {
    if (!is_plant(i)) continue;
    const JointIndex j = cs[i].joints[0];
    for (long long f = cs[i].first; f <= cs[i].last; ++f) anchor[i] += unc.position(f, j);
    anchor[i] /= static_cast<double>(cs[i].last - cs[i].first + 1);
    level[i] = ctx.floor_height + clearance[static_cast<size_t>(j)];
  }
  const double eps = 1e-9 * std::max(1.0, skeleton_size(s));
  for (size_t c = 0; c < cs.size(); ++c) {  // c: the child (toe) plant
    if (!is_plant(c) || paired[c]) continue;
    const JointIndex child = cs[c].joints[0];
    for (size_t p = 0; p < cs.size(); ++p) {  // p: the parent (ankle) plant
      if (p == c || !is_plant(p) || paired[p] || cs[p].joints[0] != s.parent(child)) continue;
      const long long lo = std::max(cs[c].first, cs[p].first), hi = std::min(cs[c].last, cs[p].last);
      if (lo > hi) continue;
      // The bone's length as the transfer poses it (rigid: the same on every frame).
      const long long mid = (lo + hi) / 2;
      const double length = (unc.position(mid, child) - unc.position(mid, cs[p].joints[0])).norm();
      Vec3 dir = anchor[p] - anchor[c];
      if (dir.norm() <= eps) dir = unc.position(mid, cs[p].joints[0]) - unc.position(mid, child);
      dir = dir.norm() > eps ? Vec3(dir.normalized()) : Vec3::Zero();
      const Vec3 centre = 0.5 * (anchor[p] + anchor[c]);
      anchor[p] = centre + 0.5 * length * dir;
      anchor[c] = centre - 0.5 * length * dir;
      paired[p] = paired[c] = 1;
      break;
    }
  }
  // Partner of each paired plant (cs.size() = none).
  std::vector<size_t>& partner = out_partner;
  partner.assign(cs.size(), cs.size());
  for (size_t i = 0; i < cs.size(); ++i) {
    if (!paired[i]) continue;
    for (size_t k = 0; k < cs.size() && partner[i] == cs.size(); ++k) {
      if (k == i || !paired[k]) continue;
      const JointIndex a = cs[i].joints[0], b = cs[k].joints[0];
      if (s.parent(a) != b && s.parent(b) != a) continue;
      if (std::max(cs[i].first, cs[k].first) > std::min(cs[i].last, cs[k].last)) continue;
      if (partner[k] != cs.size() && partner[k] != i) continue;
      partner[i] = k;
      partner[k] = i;
    }
  }
  const std::vector<std::uint8_t> planted_joint = planted_joints(cs, s.num_joints());
  std::vector<std::uint8_t> done(cs.size(), 0);
  for (size_t i = 0; i < cs.size(); ++i) {
    if (!is_plant(i) || done[i]) continue;
    const size_t k = partner[i];
    const bool pair = k < cs.size();
    // Lift to the floor level; a pair moves together so that it stays rigid.
    double lift = std::max(0.0, level[i] - anchor[i][up]);
    if (pair) lift = std::max(lift, level[k] - anchor[k][up]);
    Vec3 shift = lift * Vec3::Unit(up);
    // Reach: the leg (two bones above the ankle, plus the foot bone for a toe) must reach
    // the anchor from the unconstrained hip on every frame of the span, or the hard solve
    // cannot hold it and the leg snaps straight. Allowed extension per frame: the larger of
    // kReach of the full length and the transfer's own extension at that frame, short of
    // dead straight (kStraight), where no pose is strictly inside the reach and the hard
    // solve cannot converge. (Ramp frames are not checked: keeping the anchor in reach of
    // their hips too moved whole standing spans, e.g. 20 degrees of knee over the last 200
    // frames of meta27_walk_clap. A rigid foot whose ankle follows its toe beyond reach is
    // fitted per frame instead: fit_foot_into_reach.)
    struct Limb {
      size_t plant;
      JointIndex hip = kNoParent;
      double length = 0;
    };
    Limb limbs[2] = {{i}, {k}};
    const int num_limbs = pair ? 2 : 1;
    for (int l = 0; l < num_limbs; ++l) {
      const LegAbove leg = planted_leg(s, cs[limbs[l].plant].joints[0], planted_joint);
      limbs[l].length = leg.length;
      limbs[l].hip = leg.hip;
    }
    // Alternating projections onto the balls |anchor + shift - hip(f)| <= radius(f): starts
    // from the desired point, so it ends at a nearby feasible one when there is one.
    for (int sweep = 0; sweep < 200; ++sweep) {
      double worst = 0;
      for (int l = 0; l < num_limbs; ++l) {
        const Constraint& c = cs[limbs[l].plant];
        if (limbs[l].hip == kNoParent) continue;
        const JointIndex j = c.joints[0];
        // A toe whose ankle is planted somewhere in the clip: on the frames its ankle's own
        // plant does not cover (heel off, toe off), the foot keeps the transfer's
        // orientation about the held toe, so the ankle must be in the leg's reach there.
        const JointIndex ankle = s.parent(j);
        const bool toe = ankle != kNoParent && planted_joint[static_cast<size_t>(ankle)] != 0;
        const Constraint* ankle_plant = (toe && pair) ? &cs[limbs[1 - l].plant] : nullptr;
        const double leg_only = toe ? leg_above(s, ankle).length : limbs[l].length;
        for (long long f = c.first; f <= c.last; ++f) {
          const Vec3& hip = unc.position(f, limbs[l].hip);
          const bool ankle_free = toe && (ankle_plant == nullptr || f < ankle_plant->first || f > ankle_plant->last);
          const Vec3 bone = ankle_free ? Vec3(unc.position(f, ankle) - unc.position(f, j)) : Vec3::Zero();
          const double radius = ankle_free ? reach_radius(leg_only, (unc.position(f, ankle) - hip).norm())
                                           : reach_radius(limbs[l].length, (unc.position(f, j) - hip).norm());
          const Vec3 v = anchor[limbs[l].plant] + shift + bone - hip;
          // A free ankle's small overshoot is left to fit_foot_into_reach: shifting for it
          // bends the knee of the whole stance (the CMU walk onto its own body: 2.4 -> 5.6
          // degrees at the median frame); a large one (sst20's circle walk onto Mixamo: 10
          // cm, the toe held behind a hip that walks on) pops the foot when the toe lets go.
          const double over = v.norm() - radius - (ankle_free ? kPlantRise * leg_only : 0.0);
          if (over > 0) {
            shift -= over * v.normalized();
            worst = std::max(worst, over);
          }
        }
      }
      if (worst <= eps) break;
    }
    anchor[i] += shift;
    done[i] = 1;
    if (pair) {
      anchor[k] += shift;
      done[k] = 1;
    }
  }
  return anchor;
}

// The distance from the hip a leg of length `leg` holds an ankle target at distance d
// to: d itself up to (1 - soft) of the length, then eased towards the length. The ease is
// C1 (a hard clamp would start moving the foot with a kink in its velocity, i.e. an
// acceleration spike at the frame it starts).
double eased_reach(double d, double leg, double soft) {
  const double width = soft * leg, knee = kStraight * leg - width;
  return d <= knee ? d : knee + width * (1.0 - std::exp(-(d - knee) / width));
}

// The ease's width (a fraction of the leg) on a frame of ramp factor s (span_ramp): 0.2%
// on the span, where the contact is held and its leg may need all of its reach; on a ramp
// up to 1.2% half-way, back to 0.2% at both ends (continuous in time). A ramp's target lies
// part-way to an anchor that the hip has not reached yet (landing) or has left (take-off),
// often beyond the leg; eased over 0.2% only, the knee snapped nearly straight and bent
// again at the span (meta27's walk onto Mixamo: 162 -> 179 -> 149 degrees over a 12-frame
// ramp, the transfer 162 -> 148), since near full reach the knee angle moves as
// 1 / sqrt(reach - d). Over the contacts survey (8 clips onto 4 bodies and legs x0.8 /
// x1.2) the largest knee jerk fell 1.3-1.9x on that walk, 1.1-1.4x on the jumping jacks,
// and rose on one case (6%); no planted joint moved. (A ramp peak of 1% measured better
// than 0.5%, 2% or 4%.)
double reach_softness(double s) {
  constexpr double kSpanSoftness = 0.002, kRampSoftness = 0.01;
  return kSpanSoftness + kRampSoftness * 4.0 * s * (1.0 - s);
}

// The rigid foot (ankle target `ankle`, toe target `toe`) moved the least until the ankle
// is eased_reach(|ankle - hip|, leg, soft) from the hip of a leg of length `leg`: a turn
// about the toe by theta towards the hip, then a shift of both joints by s straight at the
// hip, over theta minimising toe_weight * s^2 + |ankle move|^2 (toe_weight 0: the shift
// alone, the least move of the ankle). Turning alone jumps where the foot is nearly in line
// with the leg (a toe-first landing: only a large turn shortens the reach there); shifting
// alone lets a planted toe slide; the weighted least move turns where turning is cheap.
// Deterministic: a fixed grid, then golden-section refinement.
void fit_foot_into_reach(const Vec3& hip, double leg, double soft, double toe_weight, Vec3& ankle, Vec3& toe) {
  const Vec3 foot = ankle - toe, to_hip = hip - toe;
  const double d = (ankle - hip).norm(), radius = eased_reach(d, leg, soft);
  if (!(d > radius) || !(radius > 0)) return;
  const double length = foot.norm();
  Vec3 axis = foot.cross(to_hip);
  const double axis_norm = axis.norm();
  const double alpha = std::atan2(axis_norm, foot.dot(to_hip));  // the foot's angle off the hip
  const bool can_turn = length > 0 && axis_norm > 1e-12 * length * to_hip.norm();
  if (can_turn) axis /= axis_norm;
  const Vec3 side = axis.cross(foot);  // the foot turned by 90 degrees (axis is normal to it)
  auto turned = [&](double theta) {
    return can_turn ? Vec3(toe + std::cos(theta) * foot + std::sin(theta) * side) : ankle;
  };
  // The shift of both joints that brings an ankle at `a` onto the sphere (zero inside it;
  // then a may even sit on the hip, where no direction exists).
  auto shift_of = [&](const Vec3& a) {
    const Vec3 v = hip - a;
    const double over = v.norm() - radius;
    return over > 0 ? Vec3(over * v / v.norm()) : Vec3(Vec3::Zero());
  };
  // Cost of a turn by theta followed by that shift.
  auto cost = [&](double theta) {
    const Vec3 a = turned(theta);
    const Vec3 shift = shift_of(a);
    return toe_weight * shift.squaredNorm() + (a + shift - ankle).squaredNorm();
  };
  double theta = 0;
  if (can_turn) {
    constexpr int kGrid = 16;
    int best = 0;
    double best_cost = cost(0);
    for (int i = 1; i <= kGrid; ++i) {
      const double c = cost(alpha * i / kGrid);
      if (c < best_cost) best_cost = c, best = i;
    }
    double lo = alpha * std::max(0, best - 1) / kGrid, hi = alpha * std::min(kGrid, best + 1) / kGrid;
    const double g = 0.5 * (std::sqrt(5.0) - 1.0);
    double x1 = hi - g * (hi - lo), x2 = lo + g * (hi - lo), c1 = cost(x1), c2 = cost(x2);
    for (int it = 0; it < 32; ++it) {  // the bracket shrinks to 1e-7 of alpha / 8
      if (c1 <= c2) {
        hi = x2, x2 = x1, c2 = c1, x1 = hi - g * (hi - lo), c1 = cost(x1);
      } else {
        lo = x1, x1 = x2, c1 = c2, x2 = lo + g * (hi - lo), c2 = cost(x2);
      }
    }
    theta = best_cost <= std::min(c1, c2) ? alpha * best / kGrid : (c1 <= c2 ? x1 : x2);
  }
  const Vec3 a = turned(theta);
  const Vec3 move = shift_of(a);
  toe += move;
  ankle = a + move;
}

// Terms as generated (constraint by constraint), with their frames; packed per frame by
// a stable counting sort (one allocation each instead of a small vector per frame).
struct TermList {
  long long frames = 0;
  std::vector<FrameTerm> terms;
  std::vector<long long> frame_of;
  void add(long long f, const FrameTerm& t) {
    terms.push_back(t);
    frame_of.push_back(f);
  }
};

// Terms of an ankle + toe plant pair over the union of their spans and its ramps. The
// joint with the larger ramp factor leads (ties: the parent); the other joint's target is
// the leader's target plus the bone, at exactly the bone's length, its direction blended
// from the transfer's (u_follower - u_leader) to the anchors' by the follower's own ramp.
// So the two targets are a rigid foot on every frame (no conflict in hard mode), each joint
// holds its anchor over its own span, the foot keeps the transfer's orientation while only
// one of its joints is down (heel strike, heel off), and everything is continuous in time.
void add_foot_pair(const Skeleton& s, const std::vector<Constraint>& cs, size_t a, size_t b,
                   const std::vector<Vec3>& anchors, const Poses& unc, int blend,
                   const std::vector<JointIndex>& chain_root, TermList& out) {
  const long long frames = out.frames;
  // The leg above the foot's ankle (the parent of the two).
  const JointIndex ankle = s.parent(cs[a].joints[0]) == cs[b].joints[0] ? cs[b].joints[0] : cs[a].joints[0];
  const LegAbove leg = leg_above(s, ankle);
  const long long lo = std::max<long long>(0, std::min(cs[a].first, cs[b].first) - blend);
  const long long hi = std::min<long long>(frames - 1, std::max(cs[a].last, cs[b].last) + blend);
  for (long long f = lo; f <= hi; ++f) {
    const double sa = span_ramp(f, cs[a].first, cs[a].last, blend);
    const double sb = span_ramp(f, cs[b].first, cs[b].last, blend);
    if (sa <= 0 && sb <= 0) continue;
    const bool a_leads = sa >= sb;
    const size_t lead = a_leads ? a : b, follow = a_leads ? b : a;
    const double s_lead = a_leads ? sa : sb, s_follow = a_leads ? sb : sa;
    const JointIndex jl = cs[lead].joints[0], jf = cs[follow].joints[0];
    const Vec3& ul = unc.position(f, jl);
    const Vec3& uf = unc.position(f, jf);
    const Vec3 lead_target = ul + s_lead * (anchors[lead] - ul);
    const Vec3 bone_u = uf - ul, bone_a = anchors[follow] - anchors[lead];
    const double length = bone_u.norm();
    Vec3 dir = (1.0 - s_follow) * bone_u + s_follow * bone_a;
    Vec3 follow_target =
        dir.norm() > 1e-12 * std::max(1.0, length) ? Vec3(lead_target + length * dir.normalized()) : Vec3(lead_target + bone_u);
    Vec3 lead_fitted = lead_target;
    if (leg.hip != kNoParent) {
      // The foot in reach of its hip. On the leader's span the toe's move weighs 100x the
      // ankle's (a planted toe should not slide); on the ramps the contact is not held yet
      // and the weight eases in with the ramp (s^8: 43 at s = 0.9, 0.4 at 0.5), so the foot
      // is mostly shifted there: weighing the toe fully on the ramps turned the foot of a
      // toe-first landing far ahead of the contact (jumping_fair1's jitter_ratio 5.6 -> 10).
      const double toe_weight = 100.0 * std::pow(s_lead, 8);
      const Vec3& h = unc.position(f, leg.hip);
      const double soft = reach_softness(s_lead);
      if (jl == ankle)
        fit_foot_into_reach(h, leg.length, soft, toe_weight, lead_fitted, follow_target);
      else
        fit_foot_into_reach(h, leg.length, soft, toe_weight, follow_target, lead_fitted);
    }
    // Constraint order within the frame, as for every other constraint.
    for (size_t which : {std::min(a, b), std::max(a, b)}) {
      FrameTerm t;
      t.type = ConstraintType::kPlant;
      t.constraint = static_cast<int>(which);
      t.joint = cs[which].joints[0];
      t.chain_root = chain_root[static_cast<size_t>(t.joint)];
      t.target = which == lead ? lead_fitted : follow_target;
      // The follower is held as long as the leader is (rigid foot), at the leader's factor.
      t.ramp = which == lead ? s_lead : std::max(s_follow, s_lead);
      t.weight = cs[which].weight * t.ramp;
      out.add(f, t);
    }
  }
}

}  // namespace

Result<ClipConstraints> ClipConstraints::build(const std::vector<Constraint>& requested,
                                               const ConstraintContext& ctx) {
  long long frames = 0;
  MOTIONMILL_RETURN_IF_ERROR(check_context(ctx, &frames));
  const Skeleton& target = *ctx.target;
  const Poses& unc = *ctx.unconstrained_target;
  const int up = axis_index(ctx.up_axis);
  const Vec3 up_dir = Vec3::Unit(up);
  const std::vector<double> clearance = ctx.standing_rotations.empty()
                                            ? rest_clearances(target, ctx.up_axis)
                                            : pose_clearances(target, ctx.standing_rotations, ctx.up_axis);
  const int blend = effective_blend_frames(ctx.blend_frames, ctx.blend_seconds, ctx.fps);

  for (size_t ci = 0; ci < requested.size(); ++ci)
    MOTIONMILL_RETURN_IF_ERROR(validate_constraint(requested[ci], static_cast<int>(ci), target, frames));
  std::vector<Constraint> constraints = requested;
  trim_detected_plants(constraints, ctx, blend);

  ClipConstraints out;
  out.constraints_ = constraints;
  out.up_axis_ = ctx.up_axis;
  out.floor_height_ = ctx.floor_height;
  out.blend_frames_ = blend;
  std::vector<size_t> partner;
  out.anchors_ = plant_anchors(constraints, ctx, clearance, partner);
  const std::vector<double> floor_clearance = floor_clearances(clearance, constraints, ctx);
  // Foot joints: those with a plant or a floor; their terms move the leg only.
  std::vector<std::uint8_t> foot_joint(static_cast<size_t>(target.num_joints()), 0);
  for (const Constraint& c : constraints)
    if ((c.type == ConstraintType::kPlant || c.type == ConstraintType::kFloor) && c.weight > 0)
      foot_joint[static_cast<size_t>(c.joints[0])] = 1;
  std::vector<JointIndex> chain_root(static_cast<size_t>(target.num_joints()), kNoParent);
  for (JointIndex j = 0; j < target.num_joints(); ++j)
    if (foot_joint[static_cast<size_t>(j)]) chain_root[static_cast<size_t>(j)] = leg_chain_root(target, j, foot_joint);
  const JointIndex pelvis = common_ancestor(target, foot_joint);

  // Terms gathered in constraint order, then packed per frame (CSR) keeping that order, so
  // the term order of a frame is deterministic.
  // Per thread and reused: a fresh 2 MB list per clip cost more in page faults than the
  // terms took to compute.
  thread_local TermList list;
  list.terms.clear();
  list.frame_of.clear();
  list.frames = frames;
  size_t expected = 0;
  for (const Constraint& c : constraints) {
    const auto span = static_cast<size_t>(std::max<long long>(0, c.last - c.first + 1 + 2 * blend));
    expected += c.type == ConstraintType::kTouch ? 2 * span : span;
  }
  list.terms.reserve(expected);
  list.frame_of.reserve(expected);
  for (size_t ci = 0; ci < constraints.size(); ++ci) {
    const Constraint& c = constraints[ci];
    const int index = static_cast<int>(ci);
    if (c.weight == 0) continue;
    TouchRefs refs;
    if (c.type == ConstraintType::kTouch) {
      MOTIONMILL_ASSIGN_OR_RETURN(refs, touch_refs(c, index, ctx));
    }
    const JointIndex j0 = c.joints[0];
    const Vec3 plant_point = out.anchors_[ci];
    if (c.type == ConstraintType::kPlant && partner[ci] < constraints.size()) {
      if (partner[ci] > ci)
        add_foot_pair(target, constraints, ci, partner[ci], out.anchors_, unc, blend, chain_root, list);
      continue;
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
      switch (c.type) {
        case ConstraintType::kPin:
          t.joint = j0;
          t.target = blended(j0, c.point);
          list.add(f, t);
          break;
        case ConstraintType::kPlant:
          t.joint = j0;
          t.chain_root = chain_root[static_cast<size_t>(j0)];
          t.target = blended(j0, plant_point);
          list.add(f, t);
          break;
        case ConstraintType::kFloor:
          t.kind = TermKind::kAbove;
          t.joint = j0;
          t.chain_root = chain_root[static_cast<size_t>(j0)];
          t.normal = up_dir;
          t.level = ctx.floor_height + floor_clearance[static_cast<size_t>(j0)];
          list.add(f, t);
          break;
        case ConstraintType::kTouch: {
          const JointIndex j1 = c.joints[1];
          const Vec3& a = unc.position(f, j0);
          const Vec3& b = unc.position(f, j1);
          const size_t jr = ctx.reference != nullptr ? static_cast<size_t>(ctx.reference->num_joints) : 0;
          auto mapped_ref = [&](JointIndex r) -> const Vec3& {
            return ctx.reference_mapped_positions[static_cast<size_t>(f) * jr + static_cast<size_t>(r)];
          };
          const Vec3 mid = c.meet_at_reference ? Vec3(ctx.reference_placement.cwiseProduct(
                                                     0.5 * (mapped_ref(refs.r0) + mapped_ref(refs.r1))))
                                               : Vec3(0.5 * (a + b));
          double d = 0;
          if (c.distance) {
            d = *c.distance;
          } else if (!ctx.reference_mapped_positions.empty()) {
            // The reference's distance as the root mode maps the reference (x leg ratio): a
            // clap in centimetres is not held metres apart on a body in metres.
            d = (mapped_ref(refs.r1) - mapped_ref(refs.r0)).norm();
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
          t.chain_root = touch_chain_root(target, pelvis, j0);
          t.target = blended(j0, mid - 0.5 * d * dir);
          list.add(f, t);
          t.joint = j1;
          t.chain_root = touch_chain_root(target, pelvis, j1);
          t.target = blended(j1, mid + 0.5 * d * dir);
          list.add(f, t);
          break;
        }
      }
    }
  }
  // Stable counting sort by frame.
  out.frame_begin_.assign(static_cast<size_t>(frames) + 1, 0);
  std::vector<int> rows(static_cast<size_t>(frames), 0);
  for (size_t i = 0; i < list.terms.size(); ++i) {
    const auto f = static_cast<size_t>(list.frame_of[i]);
    ++out.frame_begin_[f + 1];
    rows[f] += term_rows(list.terms[i]);
  }
  for (size_t f = 0; f < rows.size(); ++f) {
    out.frame_begin_[f + 1] += out.frame_begin_[f];
    out.max_rows_ = std::max(out.max_rows_, rows[f]);
  }
  out.terms_.resize(list.terms.size());
  std::vector<size_t> cursor(out.frame_begin_.begin(), out.frame_begin_.end() - 1);
  for (size_t i = 0; i < list.terms.size(); ++i)
    out.terms_[cursor[static_cast<size_t>(list.frame_of[i])]++] = list.terms[i];
  return out;
}

}  // namespace motionmill
