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

// One multiplication per angle (a division by pi was a tenth of the stage).
constexpr double kDegreesPerRadian = 180.0 / std::numbers::pi;

// Frames measured together, one per SIMD lane: the chunk's coordinate rows and angles
// stay in L1 (two 31-joint bodies: 12 KB of rows at 16 frames).
constexpr long long kChunkFrames = 16;

// The largest s >= 0 with sqrt(s) <= limit (limit > 0, finite): sqrt is monotone, so
// sqrt(s) <= limit exactly for s in [0, that].
double largest_square_at_most(double limit) {
  double s = limit * limit;
  while (std::sqrt(s) > limit) s = std::nextafter(s, 0.0);
  while (std::sqrt(std::nextafter(s, INFINITY)) <= limit) s = std::nextafter(s, INFINITY);
  return s;
}

// One joint's coordinate rows in a chunk: x[i], y[i], z[i] of lane i.
struct JointRows {
  const double *x, *y, *z;
};
using Rows3 = double[3][3];

// Direction error of one bone in every lane of a chunk: target joints k, a; reference
// joints rk, ra; w the world-from-reference rotation. For t = k - a and r = w (rk - ra):
// sines = |t x r|, cosines = t . r, ok = 1; or 0, 1, 0 when |t| or |r| <= tiny
// (|.|^2 <= short_squared). The outputs are __restrict: with fifteen pointers that might
// alias, GCC 12 does not vectorise the loop. (The angles are taken afterwards in one loop
// over the whole chunk: here, a bone's two vectors of lanes would wait on the latency of
// the atan2 polynomial.)
void direction_lanes(JointRows k, JointRows a, JointRows rk, JointRows ra, const Rows3& w, double short_squared,
                     double* __restrict sines, double* __restrict cosines, double* __restrict ok) {
  for (long long f = 0; f < kChunkFrames; ++f) {
    const double t0 = k.x[f] - a.x[f], t1 = k.y[f] - a.y[f], t2 = k.z[f] - a.z[f];
    const double u0 = rk.x[f] - ra.x[f], u1 = rk.y[f] - ra.y[f], u2 = rk.z[f] - ra.z[f];
    const double r0 = (w[0][0] * u0 + w[0][1] * u1) + w[0][2] * u2;
    const double r1 = (w[1][0] * u0 + w[1][1] * u1) + w[1][2] * u2;
    const double r2 = (w[2][0] * u0 + w[2][1] * u1) + w[2][2] * u2;
    const double tt = (t0 * t0 + t1 * t1) + t2 * t2, rr = (r0 * r0 + r1 * r1) + r2 * r2;
    // skip = tt <= short || rr <= short, as one chain of quiet compares and selects
    // (an || or a & of two masks keeps GCC 12 from vectorising the loop).
    const double shorter = std::islessequal(tt, short_squared) ? 0.0 : rr;
    const bool skip = std::islessequal(shorter, short_squared);
    const double c0 = t1 * r2 - t2 * r1, c1 = t2 * r0 - t0 * r2, c2 = t0 * r1 - t1 * r0;
    const double sine = std::sqrt((c0 * c0 + c1 * c1) + c2 * c2);
    const double cosine = (t0 * r0 + t1 * r1) + t2 * r2;
    sines[f] = skip ? 0.0 : sine;
    cosines[f] = skip ? 1.0 : cosine;
    ok[f] = skip ? 0.0 : 1.0;
  }
}

// Frames [first, first + used) of a frame-major [frames x joints] position array into
// coordinate rows x[j * lanes + i] (frame first + i), the lanes past `used` repeating the
// last frame so that no garbage reaches the math.
void transpose_positions(const Vec3* positions, int joints, long long first, long long used, long long lanes,
                         double* x, double* y, double* z) {
  for (long long i = 0; i < lanes; ++i) {
    const Vec3* row = positions + (first + std::min(i, used - 1)) * joints;
    for (int j = 0; j < joints; ++j) {
      x[j * lanes + i] = row[j].x();
      y[j * lanes + i] = row[j].y();
      z[j * lanes + i] = row[j].z();
    }
  }
}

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
  // chunks of kChunkFrames, their positions transposed into coordinate rows (row j holds
  // joint j's x of every frame of the chunk), so that every per-bone loop below runs over
  // the chunk's frames in SIMD lanes; each frame's numbers are computed the same way
  // whichever lane holds it. The sums then run in frame-then-bone order.
  struct BlockSums {
    double sum_dir = 0.0, max_bone = 0.0, max_dir = 0.0;
    long long num_dir = 0;
  };
  constexpr long long kBlock = 4096;
  constexpr long long C = kChunkFrames;
  const long long num_blocks = (num_frames + kBlock - 1) / kBlock;
  std::vector<BlockSums> blocks(static_cast<size_t>(num_blocks));
  out.max_direction_error_deg_per_frame.assign(static_cast<size_t>(num_frames), 0.0);
  // |v| <= tiny exactly as sqrt(|v|^2) <= tiny decides it, without the sqrt: sqrt is
  // monotone, so that holds for |v|^2 in [0, short_squared] and nowhere else.
  const double short_squared = largest_square_at_most(tiny);
  const Rows3 w_rows = {{w_matrix(0, 0), w_matrix(0, 1), w_matrix(0, 2)},
                        {w_matrix(1, 0), w_matrix(1, 1), w_matrix(1, 2)},
                        {w_matrix(2, 0), w_matrix(2, 1), w_matrix(2, 2)}};
  const size_t num_lengths = length_bones.size();
  const auto num_dirs = static_cast<size_t>(num_dir_bones);
  tbb::parallel_for(tbb::blocked_range<long long>(0, num_blocks, 1), [&](const tbb::blocked_range<long long>& br) {
    // Coordinate rows of the chunk: target joint j's x at tx[j * C + frame], and so on.
    std::vector<double> tx(static_cast<size_t>(num_tgt * C)), ty(tx.size()), tz(tx.size());
    std::vector<double> rx(static_cast<size_t>(num_ref * C)), ry(rx.size()), rz(rx.size());
    std::vector<double> sines(num_dirs * C), cosines(sines.size()), degrees(sines.size());
    std::vector<double> measured(num_dirs * C);  // 1 or 0 (a double: the loops stay one width)
    // Per length bone and lane, the least and greatest squared length over the block's
    // frames. max_f | sqrt(l2_f) - rest | / rest is attained at one of the two extremes
    // (sqrt, the subtraction and the division by a positive constant are monotone, also
    // rounded), so two sqrt and divisions per bone and block give the bits of one per frame.
    std::vector<double> least(num_lengths * C), greatest(num_lengths * C);
    for (long long b = br.begin(); b != br.end(); ++b) {
      // Local accumulators (registers; a BlockSums in the shared vector would be stored
      // back on every update), moved into blocks[b] at the end: the same additions.
      BlockSums acc;
      std::fill(least.begin(), least.end(), INFINITY);
      std::fill(greatest.begin(), greatest.end(), -INFINITY);
      const long long block_end = std::min(num_frames, (b + 1) * kBlock);
      for (long long f0 = b * kBlock; f0 < block_end; f0 += C) {
        // A short last chunk repeats its last frame in the spare lanes (measured, not summed).
        const long long used = std::min(C, block_end - f0);
        transpose_positions(target_poses.positions.data(), num_tgt, f0, used, C, tx.data(), ty.data(), tz.data());
        transpose_positions(reference_poses.positions.data(), num_ref, f0, used, C, rx.data(), ry.data(), rz.data());
        // Raw row pointers: through the vectors, each row's base is reloaded after every
        // store and the loops do not vectorise.
        const double *const tx0 = tx.data(), *const ty0 = ty.data(), *const tz0 = tz.data();
        const double *const rx0 = rx.data(), *const ry0 = ry.data(), *const rz0 = rz.data();
        for (size_t l = 0; l < num_lengths; ++l) {
          const auto k = static_cast<size_t>(length_bones[l].k * C), p = static_cast<size_t>(length_bones[l].parent * C);
          const double *const xk = tx0 + k, *const yk = ty0 + k, *const zk = tz0 + k;
          const double *const xp = tx0 + p, *const yp = ty0 + p, *const zp = tz0 + p;
          double* const lo = least.data() + l * C;
          double* const hi = greatest.data() + l * C;
          for (long long f = 0; f < C; ++f) {
            const double dx = xk[f] - xp[f], dy = yk[f] - yp[f], dz = zk[f] - zp[f];
            const double l2 = (dx * dx + dy * dy) + dz * dz;
            lo[f] = l2 < lo[f] ? l2 : lo[f];  // a NaN is skipped
            hi[f] = l2 > hi[f] ? l2 : hi[f];
          }
        }
        for (size_t d = 0; d < num_dirs; ++d) {
          const DirectionBone& bone = direction_bones[d];
          const auto k = static_cast<size_t>(bone.k * C), a = static_cast<size_t>(bone.a * C);
          const auto rk = static_cast<size_t>(bone.ref_k * C), ra = static_cast<size_t>(bone.ref_a * C);
          direction_lanes({tx0 + k, ty0 + k, tz0 + k}, {tx0 + a, ty0 + a, tz0 + a}, {rx0 + rk, ry0 + rk, rz0 + rk},
                          {rx0 + ra, ry0 + ra, rz0 + ra}, w_rows, short_squared, sines.data() + d * C,
                          cosines.data() + d * C, measured.data() + d * C);
        }
        for (size_t m = 0; m < degrees.size(); ++m) degrees[m] = fast_atan2(sines[m], cosines[m]) * kDegreesPerRadian;
        for (long long f = 0; f < used; ++f) {
          double frame_max = 0.0;
          for (size_t d = 0; d < num_dirs; ++d) {
            if (measured[d * C + static_cast<size_t>(f)] == 0.0) continue;
            const double angle = degrees[d * C + static_cast<size_t>(f)];
            acc.sum_dir += angle;
            ++acc.num_dir;
            frame_max = std::max(frame_max, angle);
          }
          out.max_direction_error_deg_per_frame[static_cast<size_t>(f0 + f)] = frame_max;
          acc.max_dir = std::max(acc.max_dir, frame_max);
        }
      }
      for (size_t l = 0; l < num_lengths; ++l) {
        double lo = INFINITY, hi = -INFINITY;
        for (long long f = 0; f < C; ++f) {
          lo = std::min(lo, least[l * C + static_cast<size_t>(f)]);
          hi = std::max(hi, greatest[l * C + static_cast<size_t>(f)]);
        }
        if (!(lo <= hi)) continue;  // no (non-NaN) frame
        const double rest = length_bones[l].rest;
        for (const double l2 : {lo, hi}) acc.max_bone = std::max(acc.max_bone, std::abs(std::sqrt(l2) - rest) / rest);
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
  const double target_floor = make_root_map(plan, ground).target_floor;
  for (long long f = 0; f < num_frames; ++f) {
    ref_height += (w * reference_poses.position(f, ref_pelvis))[up] - ground.reference_floor;
    tgt_height += target_poses.position(f, tgt_pelvis)[up] - target_floor;
  }
  if (std::abs(ref_height) > tiny * static_cast<double>(num_frames)) out.root_height_ratio = tgt_height / ref_height;
  return out;
}

}  // namespace motionmill
