#pragma once
// One call that runs plan -> ground -> transfer over a whole clip, for tests.

#include <gtest/gtest.h>

#include "engine/kinematics/fk.h"
#include "engine/metrics/retarget_metrics.h"
#include "engine/retarget/plan.h"
#include "engine/retarget/transfer.h"

namespace motionmill::test {

struct RetargetRun {
  RetargetPlan plan;
  ClipGround ground;
  Motion motion;
  Poses reference_poses, poses;
  RetargetMetrics metrics;
};

// `ground` overrides the estimated one when given.
inline RetargetRun run_retarget(const Skeleton& reference, const Motion& clip, const Skeleton& target,
                                const RetargetOptions& options = {}, const Rig* reference_rig = nullptr,
                                const Rig* target_rig = nullptr, const ClipGround* ground = nullptr) {
  RetargetRun run;
  Result<JointMapping> mapping = map_joints(reference, reference_rig, target, target_rig);
  EXPECT_TRUE(mapping.ok()) << mapping.status().to_string();
  if (!mapping.ok()) return run;
  Result<RetargetPlan> plan = build_plan(reference, target, std::move(mapping).value(), options, &clip);
  EXPECT_TRUE(plan.ok()) << plan.status().to_string();
  if (!plan.ok()) return run;
  run.plan = std::move(plan).value();
  run.reference_poses = compute_poses(reference, clip);
  run.ground = ground ? *ground : estimate_ground(run.plan, clip, run.reference_poses);
  run.motion = make_target_motion(run.plan, clip);
  const Status s = transfer(run.plan, clip, run.reference_poses, run.ground, {0, clip.num_frames()}, run.motion);
  EXPECT_TRUE(s.ok()) << s.to_string();
  const Status v = validate_motion(target, run.motion);
  EXPECT_TRUE(v.ok()) << v.to_string();
  run.poses = compute_poses(target, run.motion);
  run.metrics = measure_retarget(run.plan, run.reference_poses, run.motion, run.poses);
  return run;
}

}  // namespace motionmill::test
