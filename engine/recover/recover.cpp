#include "engine/recover/recover.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <optional>
#include <sstream>

#include "engine/math/so3.h"

namespace motionmill {

namespace {

Status fail(ErrorCode code, std::string msg, long long frame = -1, std::string joint = {}) {
  ErrorContext ctx;
  ctx.frame = frame;
  ctx.joint = std::move(joint);
  return Status(code, std::move(msg), std::move(ctx));
}

// Largest extent of a point set along any axis: the scale for "zero length".
double extent_of(std::span<const Vec3> pts) {
  if (pts.empty()) return 0.0;
  Vec3 lo = pts[0], hi = pts[0];
  for (const Vec3& p : pts) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  return (hi - lo).maxCoeff();
}

// The frames the clip-wide bone measures sample.
constexpr long long kSampledFrames = 1025;

double bone_length(std::span<const Vec3> positions, size_t num_joints, long long frame, size_t joint, size_t parent) {
  const size_t base = static_cast<size_t>(frame) * num_joints;
  return (positions[base + joint] - positions[base + parent]).norm();
}

// Median length over the sampled frames of every bone (0 for the root).
std::vector<double> median_bone_lengths(const Skeleton& topo, std::span<const Vec3> positions, long long num_frames) {
  const auto num_joints = static_cast<size_t>(topo.num_joints());
  const std::vector<long long> frames = spread_frames(num_frames, kSampledFrames);
  std::vector<double> medians(num_joints, 0.0), lengths(frames.size());
  for (JointIndex j = 1; j < topo.num_joints(); ++j) {
    for (size_t s = 0; s < frames.size(); ++s)
      lengths[s] = bone_length(positions, num_joints, frames[s], static_cast<size_t>(j),
                               static_cast<size_t>(topo.parent(j)));
    const auto mid = lengths.begin() + static_cast<std::ptrdiff_t>(lengths.size() / 2);
    std::nth_element(lengths.begin(), mid, lengths.end());
    medians[static_cast<size_t>(j)] = *mid;
  }
  return medians;
}

// The neutral frame of RecoverOptions::typical_neutral_frame: 0 unless its worst bone is
// more than 10% off its median length and three times as far off as a sampled frame's
// worst bone typically is (noisy keypoints are off in every frame), else the sampled frame
// whose worst bone is closest.
long long typical_frame(const Skeleton& topo, std::span<const Vec3> positions, long long num_frames,
                        std::span<const double> medians) {
  const auto num_joints = static_cast<size_t>(topo.num_joints());
  const auto worst_deviation = [&](long long f) {
    double worst = 0.0;
    for (JointIndex j = 1; j < topo.num_joints(); ++j) {
      const double m = medians[static_cast<size_t>(j)];
      if (m <= 0.0) continue;
      const double len =
          bone_length(positions, num_joints, f, static_cast<size_t>(j), static_cast<size_t>(topo.parent(j)));
      worst = std::max(worst, std::abs(len - m) / m);
    }
    return worst;
  };
  const double first = worst_deviation(0);
  if (first <= 0.1) return 0;
  const std::vector<long long> frames = spread_frames(num_frames, kSampledFrames);
  std::vector<double> deviations(frames.size());
  for (size_t s = 0; s < frames.size(); ++s) deviations[s] = worst_deviation(frames[s]);
  const auto best = std::min_element(deviations.begin(), deviations.end());
  const long long best_frame = frames[static_cast<size_t>(best - deviations.begin())];
  std::vector<double> sorted = deviations;
  const auto mid = sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2);
  std::nth_element(sorted.begin(), mid, sorted.end());
  return first > 3.0 * *mid && *best < first ? best_frame : 0;
}

// The topology's end sites (tips a keypoint set lacks: toes below an ankle, the top of a
// head) carried into the neutral pose. The body's turn comes first: the weighted fit of
// the pelvis's bones (the first joint with two or more children) from the topology onto
// the neutral, since a clip's first frame may face any way. Each tip is then turned by the
// minimal rotation from its bone so turned to the neutral bone, and scaled by their length
// ratio. A tip 5 cm below a Y-up T-pose ankle in metres stays below the ankle of a Z-up
// clip in millimetres; copied as they are, it would point up, or be 1000 times too small.
// `neutral`: the topology with the neutral pose's offsets.
std::vector<std::optional<Vec3>> neutral_end_sites(const Skeleton& topology, const Skeleton& neutral) {
  Quat body = Quat::Identity();
  for (JointIndex j = 0; j < topology.num_joints(); ++j) {
    if (topology.children(j).size() < 2) continue;
    std::vector<Vec3> from, to;
    std::vector<double> weights;
    for (JointIndex c : topology.children(j)) {
      from.push_back(topology.offset(c));
      to.push_back(neutral.offset(c));
      weights.push_back(to.back().norm());
    }
    body = kabsch(from, to, weights, Quat::Identity());
    break;
  }
  const double topology_extent = extent_of(topology.rest_positions());
  const double neutral_extent = extent_of(neutral.rest_positions());
  const double body_ratio = topology_extent > 0 && neutral_extent > 0 ? neutral_extent / topology_extent : 1.0;
  std::vector<std::optional<Vec3>> out(static_cast<size_t>(topology.num_joints()));
  for (JointIndex j = 0; j < topology.num_joints(); ++j) {
    const auto ju = static_cast<size_t>(j);
    const std::optional<Vec3>& tip = topology.end_site(j);
    if (!tip) continue;
    const Vec3& from = topology.offset(j);
    const Vec3& to = neutral.offset(j);
    if ((from - to).norm() <= 1e-12 * from.norm()) {
      out[ju] = tip;  // the neutral is the topology's rest pose (keeps rigid round trips exact)
    } else if (topology.parent(j) == kNoParent || from.norm() == 0.0 || to.norm() == 0.0) {
      out[ju] = body * (*tip * body_ratio);  // no bone to follow
    } else {
      out[ju] = rotation_between(body * from, to) * (body * (*tip * (to.norm() / from.norm())));
    }
  }
  return out;
}

}  // namespace

Result<RecoveredMotion> recover_rotations(const SkeletonDesc& topology, std::span<const Vec3> positions,
                                          double fps, const RecoverOptions& options) {
  const size_t num_joints = topology.joints.size();
  if (num_joints == 0) return fail(ErrorCode::kBadStructure, "topology has no joints");
  if (!(fps > 0.0) || !std::isfinite(fps)) {
    std::ostringstream msg;
    msg << "frame rate must be positive and finite, got " << fps;
    return fail(ErrorCode::kInvalidArgument, msg.str());
  }
  if (positions.size() % num_joints != 0)
    return fail(ErrorCode::kInvalidArgument,
                "positions: " + std::to_string(positions.size()) + " entries is not a multiple of " +
                    std::to_string(num_joints) + " joints (frame-major [frames x joints])");
  const long long num_frames = static_cast<long long>(positions.size() / num_joints);
  if (!options.neutral_positions.empty() && options.neutral_positions.size() != num_joints)
    return fail(ErrorCode::kInvalidArgument, "neutral_positions: size " +
                                                 std::to_string(options.neutral_positions.size()) +
                                                 ", need " + std::to_string(num_joints) + " (joints)");
  for (size_t i = 0; i < positions.size(); ++i) {
    if (!positions[i].allFinite())
      return fail(ErrorCode::kNumeric, "position is not finite", static_cast<long long>(i / num_joints),
                  topology.joints[i % num_joints].name);
  }
  for (size_t j = 0; j < options.neutral_positions.size(); ++j) {
    if (!options.neutral_positions[j].allFinite())
      return fail(ErrorCode::kNumeric, "neutral position is not finite", -1, topology.joints[j].name);
  }

  // Validate the topology first (names, parent order); offsets are replaced below.
  MOTIONMILL_ASSIGN_OR_RETURN(Skeleton topo, build_skeleton(topology));
  RecoveredMotion out;
  std::vector<double> medians;
  if ((options.median_lengths || options.typical_neutral_frame) && num_frames > 0)
    medians = median_bone_lengths(topo, positions, num_frames);
  std::span<const Vec3> neutral = options.neutral_positions;
  if (!neutral.empty()) {
    out.neutral_frame = -1;
  } else if (num_frames > 0) {
    out.neutral_frame = options.typical_neutral_frame ? typical_frame(topo, positions, num_frames, medians) : 0;
    neutral = positions.subspan(static_cast<size_t>(out.neutral_frame) * num_joints, num_joints);
  }

  std::vector<Vec3> offsets(topo.offsets().begin(), topo.offsets().end());
  std::vector<double> rest_length(num_joints, 0.0);
  std::vector<std::uint8_t> coincident(num_joints, 0);
  if (!neutral.empty()) {
    const double tol = 1e-9 * extent_of(neutral);
    offsets[0] = neutral[0];
    for (JointIndex j = 1; j < topo.num_joints(); ++j) {
      const auto ju = static_cast<size_t>(j);
      const auto pu = static_cast<size_t>(topo.parent(j));
      offsets[ju] = neutral[ju] - neutral[pu];
      rest_length[ju] = offsets[ju].norm();
      if (options.median_lengths && num_frames > 0 && rest_length[ju] > tol) {
        const double median = medians[ju];
        if (median > tol && std::abs(median - rest_length[ju]) > 1e-12 * rest_length[ju]) {
          offsets[ju] *= median / rest_length[ju];
          rest_length[ju] = median;
        }
      }
      if (rest_length[ju] <= tol) {
        if (!options.allow_coincident_joints)
          return fail(ErrorCode::kBadStructure,
                      "zero-length neutral bone: joints \"" + topo.joint_name(topo.parent(j)) + "\" and \"" +
                          topo.joint_name(j) + "\" are at one point in the neutral pose",
                      out.neutral_frame, topo.joint_name(j));
        coincident[ju] = 1;
      }
    }
  }
  const Skeleton with_neutral_offsets = topo.with_offsets(offsets);
  out.skeleton = with_neutral_offsets.with_end_sites(neutral_end_sites(topo, with_neutral_offsets));
  const Skeleton& skel = out.skeleton;
  out.motion = make_rest_motion(skel, num_frames, fps);
  out.bone_length_variation.assign(num_joints, 0.0);

  // Scratch sized once; the frame loop does not allocate.
  size_t max_children = 0;
  for (JointIndex j = 0; j < skel.num_joints(); ++j) max_children = std::max(max_children, skel.children(j).size());
  std::vector<Vec3> from(max_children), to(max_children);
  std::vector<double> weights(max_children);
  std::vector<Quat> global(num_joints);

  for (long long f = 0; f < num_frames; ++f) {
    const std::span<const Vec3> x = positions.subspan(static_cast<size_t>(f) * num_joints, num_joints);
    std::span<Quat> local = out.motion.frame_rotations(f);
    out.motion.root_translations[static_cast<size_t>(f)] = x[0];
    for (JointIndex j = 0; j < skel.num_joints(); ++j) {
      const auto ju = static_cast<size_t>(j);
      const JointIndex p = skel.parent(j);
      const Quat parent_global = p == kNoParent ? Quat::Identity() : global[static_cast<size_t>(p)];
      size_t n = 0;
      for (JointIndex c : skel.children(j)) {
        const auto cu = static_cast<size_t>(c);
        if (coincident[cu]) continue;  // no direction to fit
        from[n] = skel.offset(c);
        to[n] = x[cu] - x[ju];
        weights[n] = rest_length[cu];
        ++n;
      }
      Quat g;
      if (n >= 2) {
        g = kabsch(std::span<const Vec3>(from).first(n), std::span<const Vec3>(to).first(n),
                   std::span<const double>(weights).first(n), parent_global);
      } else if (n == 1) {
        g = rotation_between(parent_global * from[0], to[0]) * parent_global;
      } else {
        g = parent_global;
      }
      g.normalize();
      global[ju] = g;
      local[ju] = canonical((parent_global.conjugate() * g).normalized());
      if (p != kNoParent && rest_length[ju] > 0.0) {
        const double len = (x[ju] - x[static_cast<size_t>(p)]).norm();
        double& var = out.bone_length_variation[ju];
        var = std::max(var, std::abs(len - rest_length[ju]) / rest_length[ju]);
      }
    }
  }
  return out;
}

}  // namespace motionmill
