#include "engine/metrics/retarget_metrics.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "engine/math/fast_atan2.h"
#include "engine/retarget/transfer.h"
#include "engine/skeleton/measure.h"

namespace motionmill {

namespace {

// A target bone measured for direction: joint k against its nearest mapped ancestor a,
// and the reference joints they map to.
struct DirectionBone {
  JointIndex k, a, ref_k, ref_a;
};
// A target bone measured for length: joint k, its parent and its rest length (> tiny).
struct LengthBone {
  JointIndex k, parent;
  double rest;
};

// Frames whose angles are computed together: the buffers of one chunk stay in L1 and the
// atan2 loop over them is long enough to vectorise.
constexpr long long kChunkFrames = 32;

}  // namespace

RetargetMetrics measure_retarget(const RetargetPlan& plan, const Poses& reference_poses, const Motion& target,
                                 const Poses& target_poses) {
  if (plan.reference == nullptr || plan.target == nullptr) return {};
  // Reference motion stand-in for estimate_ground (it needs only the frame count).
  Motion frames_only;
  frames_only.num_joints = plan.reference->num_joints();
  frames_only.root_translations.resize(static_cast<size_t>(target.num_frames()));
  const auto reference_size = static_cast<size_t>(target.num_frames() * frames_only.num_joints);
  if (reference_poses.positions.size() != reference_size || reference_poses.global_rotations.size() != reference_size)
    return {};  // the overload below rejects it too; estimate_ground would read out of bounds
  const ClipGround ground = estimate_ground(plan, frames_only, reference_poses);
  return measure_retarget(plan, reference_poses, target, target_poses, ground);
}

RetargetMetrics measure_retarget(const RetargetPlan& plan, const Poses& reference_poses, const Motion& target,
                                 const Poses& target_poses, const ClipGround& ground) {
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
      plan.mapping.reference_of_target.size() != static_cast<size_t>(num_tgt))
    return out;

  std::vector<std::uint8_t> translated(static_cast<size_t>(num_tgt), 0);
  translated[0] = 1;
  if (target.translation_animated.size() == static_cast<size_t>(num_tgt))
    for (size_t k = 1; k < translated.size(); ++k) translated[k] = target.translation_animated[k];

  const double tiny = 1e-9 * std::max({skeleton_size(tgt), skeleton_size(ref), 1e-300});
  // |v| > tiny is decided on |v|^2 when it is clearly above tiny^2 (the common case), and
  // by the exact test |v| = sqrt(|v|^2) <= tiny otherwise, so no sqrt is spent on it.
  const double clearly_above = (tiny * (1.0 + 1e-6)) * (tiny * (1.0 + 1e-6));
  const auto too_short = [&](const Vec3& v) {
    const double n2 = v.squaredNorm();
    return !(n2 > clearly_above) && std::sqrt(n2) <= tiny;
  };
  const Quat& w = plan.world_from_reference;
  const Mat3 w_matrix = w.toRotationMatrix();  // a matrix-vector product per bone, not a quaternion sandwich
  const std::vector<JointIndex>& ref_of = plan.mapping.reference_of_target;

  std::vector<LengthBone> length_bones;
  std::vector<DirectionBone> direction_bones;
  for (JointIndex k = 1; k < num_tgt; ++k) {
    const auto ku = static_cast<size_t>(k);
    if (translated[ku]) continue;
    const double rest = tgt.offset(k).norm();
    if (rest > tiny) length_bones.push_back({k, tgt.parent(k), rest});
    const JointIndex a = plan.mapping.mapped_ancestor(tgt, k);
    if (ref_of[ku] == kNoParent || a == kNoParent) continue;
    direction_bones.push_back({k, a, ref_of[ku], ref_of[static_cast<size_t>(a)]});
  }
  const auto num_dir_bones = static_cast<long long>(direction_bones.size());

  // Frames in fixed blocks measured in parallel; the per-block sums are added in block
  // order, so the mean is the same bits at any thread count. Within a block, frames go in
  // chunks: (1) per bone |t x r| and t . r (or "skipped"), (2) the angles of the whole
  // chunk in one vectorised loop, (3) sums and maxima in the original frame-then-bone
  // order, so the sum is the same sequence of additions as one angle at a time.
  struct BlockSums {
    double sum_dir = 0.0, max_bone = 0.0, max_dir = 0.0;
    long long num_dir = 0;
  };
  constexpr long long kBlock = 4096;
  const long long num_blocks = (num_frames + kBlock - 1) / kBlock;
  std::vector<BlockSums> blocks(static_cast<size_t>(num_blocks));
  out.max_direction_error_deg_per_frame.assign(static_cast<size_t>(num_frames), 0.0);
  tbb::parallel_for(tbb::blocked_range<long long>(0, num_blocks, 1), [&](const tbb::blocked_range<long long>& br) {
    const auto chunk_size = static_cast<size_t>(kChunkFrames * num_dir_bones);
    std::vector<double> sines(chunk_size), cosines(chunk_size), degrees(chunk_size);
    std::vector<std::uint8_t> measured(chunk_size);
    // Per length bone, the least and greatest squared length over the block's frames.
    // max_f | sqrt(l2_f) - rest | / rest is attained at one of those two (sqrt, the
    // subtraction and the division by a positive constant are monotone, also rounded),
    // so two sqrt and divisions per bone and block give the bits of one per frame.
    std::vector<double> least(length_bones.size()), greatest(length_bones.size());
    for (long long b = br.begin(); b != br.end(); ++b) {
      // Local accumulators (registers; a BlockSums in the shared vector would be stored
      // back on every update), moved into blocks[b] at the end: the same additions.
      BlockSums acc;
      std::fill(least.begin(), least.end(), INFINITY);
      std::fill(greatest.begin(), greatest.end(), -INFINITY);
      const long long block_end = std::min(num_frames, (b + 1) * kBlock);
      for (long long f0 = b * kBlock; f0 < block_end; f0 += kChunkFrames) {
        const long long f1 = std::min(block_end, f0 + kChunkFrames);
        size_t i = 0;
        for (long long f = f0; f < f1; ++f) {
          for (size_t l = 0; l < length_bones.size(); ++l) {
            const LengthBone& bone = length_bones[l];
            const double l2 = (target_poses.position(f, bone.k) - target_poses.position(f, bone.parent)).squaredNorm();
            least[l] = std::min(least[l], l2);  // a NaN is skipped, as std::max skipped it
            greatest[l] = std::max(greatest[l], l2);
          }
          for (const DirectionBone& bone : direction_bones) {
            const Vec3 t_bone = target_poses.position(f, bone.k) - target_poses.position(f, bone.a);
            const Vec3 r_bone =
                w_matrix * (reference_poses.position(f, bone.ref_k) - reference_poses.position(f, bone.ref_a));
            const bool skip = too_short(t_bone) || too_short(r_bone);
            measured[i] = skip ? 0 : 1;
            sines[i] = skip ? 0.0 : t_bone.cross(r_bone).norm();
            cosines[i] = skip ? 1.0 : t_bone.dot(r_bone);
            ++i;
          }
        }
        const size_t n = i;
        // (The sqrt of |t x r| stays scalar above: std::sqrt does not vectorise with
        // errno semantics, and Eigen's packet sqrt is not the IEEE one under AVX-512.)
        for (size_t m = 0; m < n; ++m) degrees[m] = fast_atan2(sines[m], cosines[m]) * 180.0 / std::numbers::pi;
        i = 0;
        for (long long f = f0; f < f1; ++f) {
          double frame_max = 0.0;
          for (long long d = 0; d < num_dir_bones; ++d, ++i) {
            if (!measured[i]) continue;
            acc.sum_dir += degrees[i];
            ++acc.num_dir;
            frame_max = std::max(frame_max, degrees[i]);
          }
          out.max_direction_error_deg_per_frame[static_cast<size_t>(f)] = frame_max;
          acc.max_dir = std::max(acc.max_dir, frame_max);
        }
      }
      for (size_t l = 0; l < length_bones.size(); ++l) {
        if (!(least[l] <= greatest[l])) continue;  // no (non-NaN) frame
        const double rest = length_bones[l].rest;
        for (const double l2 : {least[l], greatest[l]})
          acc.max_bone = std::max(acc.max_bone, std::abs(std::sqrt(l2) - rest) / rest);
      }
      blocks[static_cast<size_t>(b)] = acc;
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
