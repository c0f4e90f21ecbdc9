#include "io/bvh/bvh_up_axis.h"

#include <array>

#include "engine/kinematics/fk.h"

namespace motionmill::io {

UpAxisGuess guess_clip_up_axis(const Skeleton& skeleton, const Motion& motion, int max_samples) {
  const UpAxisGuess rest = guess_up_axis(skeleton);
  const long long num_frames = motion.num_frames();
  const int num_joints = skeleton.num_joints();
  if (num_frames == 0 || num_joints == 0 || motion.num_joints != num_joints || max_samples <= 0) return rest;

  const auto nj = static_cast<size_t>(num_joints);
  std::vector<Quat> global(nj);
  std::vector<Vec3> positions(nj);
  SkeletonDesc posed = skeleton.to_desc();
  std::array<int, 3> votes{};
  std::array<int, 3> sign_votes{};
  const std::vector<long long> frames = spread_frames(num_frames, max_samples);
  for (const long long frame : frames) {
    forward_kinematics_frame(skeleton, motion.frame_rotations(frame),
                             motion.root_translations[static_cast<size_t>(frame)], motion.frame_translations(frame),
                             global, positions);
    for (size_t j = 0; j < nj; ++j) {
      const JointIndex parent = skeleton.parent(static_cast<JointIndex>(j));
      posed.joints[j].offset = parent == kNoParent ? positions[j] : positions[j] - positions[static_cast<size_t>(parent)];
      if (const auto& es = skeleton.end_site(static_cast<JointIndex>(j))) posed.joints[j].end_site = global[j] * *es;
    }
    Result<Skeleton> built = build_skeleton(posed);
    if (!built.ok()) continue;
    const UpAxisGuess g = guess_up_axis(*built);
    votes[static_cast<size_t>(axis_index(g.axis))] += g.confident ? 2 : 1;
    sign_votes[static_cast<size_t>(axis_index(g.axis))] += g.sign;
  }
  int best = axis_index(rest.axis);
  for (int a = 0; a < 3; ++a) {
    if (votes[static_cast<size_t>(a)] > votes[static_cast<size_t>(best)]) best = a;
  }
  if (best == axis_index(rest.axis) && votes[static_cast<size_t>(best)] == 0) return rest;
  UpAxisGuess out;
  out.axis = static_cast<Axis>(best);
  out.sign = sign_votes[static_cast<size_t>(best)] < 0 ? -1 : 1;
  out.confident = votes[static_cast<size_t>(best)] >= static_cast<int>(frames.size());  // a clear majority
  return out;
}

}  // namespace motionmill::io
