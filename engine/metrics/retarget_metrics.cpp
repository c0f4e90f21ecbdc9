#include "engine/metrics/retarget_metrics.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "engine/retarget/transfer.h"
#include "engine/skeleton/measure.h"

namespace motionmill {

RetargetMetrics measure_retarget(const RetargetPlan& plan, const Poses& reference_poses, const Motion& target,
                                 const Poses& target_poses) {
  RetargetMetrics out;
  if (plan.reference == nullptr || plan.target == nullptr) return out;
  const Skeleton& ref = *plan.reference;
  const Skeleton& tgt = *plan.target;
  const int num_ref = ref.num_joints(), num_tgt = tgt.num_joints();
  const long long num_frames = target.num_frames();
  if (num_frames == 0 || target.num_joints != num_tgt || target_poses.num_joints != num_tgt ||
      reference_poses.num_joints != num_ref ||
      target_poses.positions.size() != static_cast<size_t>(num_frames * num_tgt) ||
      reference_poses.positions.size() != static_cast<size_t>(num_frames * num_ref) ||
      reference_poses.global_rotations.size() != static_cast<size_t>(num_frames * num_ref) ||
      plan.mapping.reference_of_target.size() != static_cast<size_t>(num_tgt))
    return out;

  std::vector<std::uint8_t> translated(static_cast<size_t>(num_tgt), 0);
  translated[0] = 1;
  if (target.translation_animated.size() == static_cast<size_t>(num_tgt))
    for (size_t k = 1; k < translated.size(); ++k) translated[k] = target.translation_animated[k];

  const double tiny = 1e-9 * std::max({skeleton_size(tgt), skeleton_size(ref), 1e-300});
  const Quat& w = plan.world_from_reference;
  const Mat3 w_matrix = w.toRotationMatrix();  // a matrix-vector product per bone, not a quaternion sandwich
  const std::vector<JointIndex>& ref_of = plan.mapping.reference_of_target;
  std::vector<JointIndex> ancestor(static_cast<size_t>(num_tgt));
  for (JointIndex k = 0; k < num_tgt; ++k) ancestor[static_cast<size_t>(k)] = plan.mapping.mapped_ancestor(tgt, k);

  // Frames in fixed blocks measured in parallel; the per-block sums are added in block
  // order, so the mean is the same bits at any thread count.
  struct BlockSums {
    double sum_dir = 0.0, max_bone = 0.0, max_dir = 0.0;
    long long num_dir = 0;
  };
  constexpr long long kBlock = 4096;
  const long long num_blocks = (num_frames + kBlock - 1) / kBlock;
  std::vector<BlockSums> blocks(static_cast<size_t>(num_blocks));
  out.max_direction_error_deg_per_frame.assign(static_cast<size_t>(num_frames), 0.0);
  tbb::parallel_for(tbb::blocked_range<long long>(0, num_blocks, 1), [&](const tbb::blocked_range<long long>& br) {
    for (long long b = br.begin(); b != br.end(); ++b) {
      BlockSums& acc = blocks[static_cast<size_t>(b)];
      for (long long f = b * kBlock; f < std::min(num_frames, (b + 1) * kBlock); ++f) {
        double frame_max = 0.0;
        for (JointIndex k = 1; k < num_tgt; ++k) {
          const auto ku = static_cast<size_t>(k);
          if (!translated[ku]) {
            const double rest = tgt.offset(k).norm();
            if (rest > tiny) {
              const double len = (target_poses.position(f, k) - target_poses.position(f, tgt.parent(k))).norm();
              acc.max_bone = std::max(acc.max_bone, std::abs(len - rest) / rest);
            }
          }
          const JointIndex a = ancestor[ku];
          if (ref_of[ku] == kNoParent || a == kNoParent || translated[ku]) continue;
          const Vec3 t_bone = target_poses.position(f, k) - target_poses.position(f, a);
          const Vec3 r_bone = w_matrix * (reference_poses.position(f, ref_of[ku]) -
                                          reference_poses.position(f, ref_of[static_cast<size_t>(a)]));
          if (t_bone.norm() <= tiny || r_bone.norm() <= tiny) continue;
          const double deg = std::atan2(t_bone.cross(r_bone).norm(), t_bone.dot(r_bone)) * 180.0 / std::numbers::pi;
          acc.sum_dir += deg;
          ++acc.num_dir;
          frame_max = std::max(frame_max, deg);
        }
        out.max_direction_error_deg_per_frame[static_cast<size_t>(f)] = frame_max;
        acc.max_dir = std::max(acc.max_dir, frame_max);
      }
    }
  });
  double sum_dir = 0.0;
  long long num_dir = 0;
  for (const BlockSums& b : blocks) {
    sum_dir += b.sum_dir;
    num_dir += b.num_dir;
    out.max_bone_length_error = std::max(out.max_bone_length_error, b.max_bone);
    out.max_direction_error_deg = std::max(out.max_direction_error_deg, b.max_dir);
  }
  if (num_dir > 0) out.mean_direction_error_deg = sum_dir / static_cast<double>(num_dir);

  // Reference motion stand-in for estimate_ground (it needs only the frame count).
  Motion frames_only;
  frames_only.num_joints = num_ref;
  frames_only.root_translations.resize(static_cast<size_t>(num_frames));
  const ClipGround ground = estimate_ground(plan, frames_only, reference_poses);
  const int up = axis_index(tgt.up_axis());
  const JointIndex ref_pelvis = pelvis_joint(ref), tgt_pelvis = pelvis_joint(tgt);
  double ref_height = 0.0, tgt_height = 0.0;
  for (long long f = 0; f < num_frames; ++f) {
    ref_height += (w * reference_poses.position(f, ref_pelvis))[up] - ground.reference_floor;
    tgt_height += target_poses.position(f, tgt_pelvis)[up] - ground.reference_floor;
  }
  if (std::abs(ref_height) > tiny * static_cast<double>(num_frames)) out.root_height_ratio = tgt_height / ref_height;
  return out;
}

}  // namespace motionmill
