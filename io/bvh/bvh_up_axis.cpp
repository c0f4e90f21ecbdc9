#include "io/bvh/bvh_up_axis.h"

#include <array>

#include "engine/kinematics/fk.h"

namespace motionmill::io {

UpAxisGuess guess_clip_up_axis(const Skeleton& skeleton, const Motion& motion, int max_samples) {
  const UpAxisGuess rest = guess_up_axis(skeleton);
  const long long num_frames = motion.num_frames();
  const int num_joints = skeleton.num_joints();
  if (num_frames == 0 || num_joints == 0 || motion.num_joints != num_joints || max_samples <= 0) return rest;

  std::array<int, 3> votes{};
  std::array<int, 3> sign_votes{};
  const long long samples = std::min<long long>(max_samples, num_frames);
  for (long long s = 0; s < samples; ++s) {
    const long long frame = samples == 1 ? 0 : s * (num_frames - 1) / (samples - 1);
    Result<Skeleton> built = posed_skeleton(skeleton, motion, frame);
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
  out.confident = votes[static_cast<size_t>(best)] >= static_cast<int>(samples);  // a clear majority
  return out;
}

}  // namespace motionmill::io
