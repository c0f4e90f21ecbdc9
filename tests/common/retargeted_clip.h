#pragma once
// Fixture shared by the real-clip tests and the benchmarks: one shipped clip retargeted onto
// a scaled copy of its own skeleton, up to the unconstrained target FK. No GoogleTest here:
// load() returns false and sets `error`, so a test asserts on it and a benchmark can
// SkipWithError. Needs MOTIONMILL_SOURCE_DIR (the repository root), which the tests' and
// the benches' CMake define.

#include <string>
#include <vector>

#include "engine/constraints/clip_constraints.h"
#include "engine/kinematics/fk.h"
#include "engine/retarget/plan.h"
#include "engine/retarget/target_scale.h"
#include "engine/retarget/transfer.h"
#include "engine/skeleton/measure.h"
#include "io/bvh/bvh_reader.h"
#include "io/config/rig_file.h"

namespace motionmill::fixture {

inline std::string fixture_path(const std::string& relative) {
  return std::string(MOTIONMILL_SOURCE_DIR) + "/" + relative;
}

struct RetargetedClip {
  io::BvhData data;
  Rig rig;
  Skeleton target;
  RetargetPlan plan;
  Poses reference_poses;
  ClipGround ground;
  Motion transfer;
  Poses unconstrained;
  std::vector<Vec3> mapped;  // reference positions in the target world (RootMap::apply_shape)
  Vec3 placement = Vec3::Ones();  // ConstraintContext::reference_placement
  double target_floor = 0;   // the reference floor, mapped (RootMap::target_floor)
  double height = 1;         // skeleton_height(target)
  std::string error;         // why load() failed

  // bvh relative to tests/data/bvh, rig relative to configs/rigs.
  bool load(const std::string& bvh, const std::string& rig_file, const ScaleSpec& scale,
            const RetargetOptions& options = {}) {
    Result<io::BvhData> d = io::read_bvh(fixture_path("tests/data/bvh/" + bvh));
    if (!d.ok()) return fail(d.status());
    data = std::move(d).value();
    Result<Rig> r = io::load_rig(fixture_path("configs/rigs/" + rig_file));
    if (!r.ok()) return fail(r.status());
    rig = std::move(r).value();
    Result<Skeleton> t = scale_skeleton(data.skeleton, &rig, scale);
    if (!t.ok()) return fail(t.status());
    target = std::move(t).value();
    Result<JointMapping> m = map_joints(data.skeleton, &rig, target, &rig);
    if (!m.ok()) return fail(m.status());
    Result<RetargetPlan> p = build_plan(data.skeleton, target, std::move(m).value(), options, &data.motion);
    if (!p.ok()) return fail(p.status());
    plan = std::move(p).value();
    plan.reference = &data.skeleton;  // the plan points at the members, not the locals
    plan.target = &target;
    reference_poses = compute_poses(data.skeleton, data.motion);
    ground = estimate_ground(plan, data.motion, reference_poses);
    transfer = make_target_motion(plan, data.motion);
    const Status st = motionmill::transfer(plan, data.motion, reference_poses, ground,
                                           {0, data.motion.num_frames()}, transfer);
    if (!st.ok()) return fail(st);
    unconstrained = compute_poses(target, transfer);
    const RootMap root_map = make_root_map(plan, ground);
    target_floor = root_map.target_floor;
    mapped.resize(reference_poses.positions.size());
    for (size_t i = 0; i < mapped.size(); ++i) mapped[i] = root_map.apply_shape(reference_poses.positions[i]);
    placement = root_map.placement();
    height = skeleton_height(target);
    return true;
  }

  // Target joint of a canonical rig key; kNoParent when the rig does not map it.
  JointIndex joint(const std::string& canonical) const {
    for (const auto& [key, name] : rig.map)
      if (key == canonical) return target.find(name).value_or(kNoParent);
    return kNoParent;
  }

  ConstraintContext context() const {
    ConstraintContext ctx;
    ctx.target = &target;
    ctx.unconstrained_target = &unconstrained;
    ctx.reference = &reference_poses;
    ctx.reference_of_target = plan.mapping.reference_of_target;
    ctx.reference_mapped_positions = mapped;
    ctx.reference_placement = placement;
    ctx.standing_rotations = target_standing_rotations(plan);
    ctx.floor_height = target_floor;
    ctx.up_axis = target.up_axis();
    ctx.fps = data.motion.fps;
    return ctx;
  }

 private:
  bool fail(const Status& st) {
    error = st.to_string();
    return false;
  }
};

}  // namespace motionmill::fixture
