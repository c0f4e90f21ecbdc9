#include "engine/constraints/contact_detection.h"

#include <algorithm>
#include <cmath>

#include "engine/motion/motion.h"
#include "engine/skeleton/measure.h"

namespace motionmill {

std::vector<std::array<long long, 2>> hysteresis_spans(std::span<const std::uint8_t> enter,
                                                       std::span<const std::uint8_t> stay, int min_frames) {
  std::vector<std::array<long long, 2>> spans;
  const auto n = static_cast<long long>(std::min(enter.size(), stay.size()));
  long long start = -1;
  for (long long f = 0; f <= n; ++f) {
    const bool in = f < n && (start >= 0 ? (stay[static_cast<size_t>(f)] != 0 || enter[static_cast<size_t>(f)] != 0)
                                         : enter[static_cast<size_t>(f)] != 0);
    if (in && start < 0) start = f;
    if (!in && start >= 0) {
      if (f - start >= std::max(1, min_frames)) spans.push_back({start, f - 1});
      start = -1;
    }
  }
  return spans;
}

namespace {

// Height above the clip's 5th-percentile height: robust to an unknown floor offset and to
// the joint's own clearance (an ankle sits higher than a toe).
std::vector<double> relative_heights(const Poses& poses, long long frames, JointIndex r, int up) {
  std::vector<double> h(static_cast<size_t>(frames));
  for (long long f = 0; f < frames; ++f) h[static_cast<size_t>(f)] = poses.position(f, r)[up];
  std::vector<double> sorted = h;
  const auto k = static_cast<size_t>(0.05 * static_cast<double>(sorted.size() - 1));
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(k), sorted.end());
  const double base = sorted[k];
  for (double& v : h) v -= base;
  return h;
}

// The speed window's half width k: about 1/60 s, widened for noisy keypoints (pose
// estimates, Kinect) until the noise's share of a resting joint's measured speed is under
// a third of the threshold, up to 0.1 s. The noise: white noise of std s per axis gives
// second differences of std sqrt(6) s per axis, whose 3D norm has its first quartile at
// about 1.10 sqrt(6) s; the first quartile over the clip falls in the contacts, where a
// clean trajectory's second differences are ~0. The central difference over +-k frames
// then carries noise of mean norm ~1.6 sqrt(2) s fps / (2k).
long long speed_half_width(const Poses& poses, long long frames, JointIndex r, double fps, double foot_speed) {
  const long long k = std::max<long long>(1, std::llround(fps / 60.0));
  if (frames < 8 || !(foot_speed > 0)) return k;
  std::vector<Vec3> path(static_cast<size_t>(frames));
  for (long long f = 0; f < frames; ++f) path[static_cast<size_t>(f)] = poses.position(f, r);
  const double noise = second_difference_quantile(path, 0.25) / (1.10 * std::sqrt(6.0));
  const double needed = std::ceil(1.6 * std::sqrt(2.0) * noise * fps / (2.0 * foot_speed / 3.0));
  const long long cap = std::max(k, std::llround(0.1 * fps));
  return std::clamp(static_cast<long long>(needed), k, cap);
}

std::vector<double> speeds(const Poses& poses, long long frames, JointIndex r, double fps, double foot_speed) {
  const long long k = speed_half_width(poses, frames, r, fps, foot_speed);
  std::vector<double> v(static_cast<size_t>(frames), 0.0);
  for (long long f = 0; f < frames; ++f) {
    const long long a = std::max<long long>(0, f - k), b = std::min(frames - 1, f + k);
    if (b > a)
      v[static_cast<size_t>(f)] =
          (poses.position(b, r) - poses.position(a, r)).norm() * fps / static_cast<double>(b - a);
  }
  return v;
}

// The body height H the thresholds scale with: the rest pose's height when it stands;
// else (a rest pose that lies along +X, as LAFAN1's and Rokoko's exports keep it: its extent
// along up is a few centimetres) the median over up to 65 frames spread over the clip of
// the posed body's extent along up.
double body_height(const Skeleton& reference, const Poses& poses, long long frames, int up) {
  if (rest_pose_stands(reference)) return skeleton_height(reference);
  std::vector<double> extents;
  for (const long long f : spread_frames(frames, 65)) {
    double lo = INFINITY, hi = -INFINITY;
    for (JointIndex j = 0; j < poses.num_joints; ++j) {
      lo = std::min(lo, poses.position(f, j)[up]);
      hi = std::max(hi, poses.position(f, j)[up]);
    }
    if (hi >= lo) extents.push_back(hi - lo);
  }
  if (extents.empty()) return skeleton_height(reference);
  const auto mid = extents.begin() + static_cast<std::ptrdiff_t>(extents.size() / 2);
  std::nth_element(extents.begin(), mid, extents.end());
  return *mid;
}

}  // namespace

std::vector<Constraint> detect_contacts(const Skeleton& reference, const Poses& poses, double fps,
                                        std::span<const JointIndex> reference_of_target, const Skeleton& target,
                                        std::span<const JointIndex> foot_joints,
                                        const ContactDetectionOptions& opt) {
  std::vector<Constraint> out;
  const int jr = reference.num_joints();
  if (jr == 0 || poses.num_joints != jr || !(fps > 0)) return out;
  const long long frames = static_cast<long long>(poses.positions.size()) / jr;
  if (frames == 0) return out;
  const int up = axis_index(reference.up_axis());
  const double height = std::max(body_height(reference, poses, frames, up), 1e-12);
  const double foot_height = opt.foot_height > 0 ? opt.foot_height : 0.04 * height;
  const double foot_speed = opt.foot_speed > 0 ? opt.foot_speed : 0.25 * height;
  const double pair_distance = opt.pair_distance > 0 ? opt.pair_distance : 0.07 * height;
  const int min_frames = opt.min_frames > 0 ? opt.min_frames : std::max(2, static_cast<int>(std::lround(0.1 * fps)));
  const int pair_min_frames =
      opt.pair_min_frames > 0 ? opt.pair_min_frames : std::max(2, static_cast<int>(std::lround(0.04 * fps)));
  auto ref_of = [&](JointIndex t) -> JointIndex {
    if (t < 0 || t >= target.num_joints() || static_cast<size_t>(t) >= reference_of_target.size()) return kNoParent;
    const JointIndex r = reference_of_target[static_cast<size_t>(t)];
    return (r >= 0 && r < jr) ? r : kNoParent;
  };
  std::vector<std::uint8_t> enter(static_cast<size_t>(frames)), stay(static_cast<size_t>(frames));
  if (opt.feet) {
    for (JointIndex t : foot_joints) {
      const JointIndex r = ref_of(t);
      if (r == kNoParent) continue;
      const std::vector<double> h = relative_heights(poses, frames, r, up);
      const std::vector<double> v = speeds(poses, frames, r, fps, foot_speed);
      for (size_t f = 0; f < h.size(); ++f) {
        enter[f] = h[f] < foot_height && v[f] < foot_speed;
        stay[f] = h[f] < 1.5 * foot_height && v[f] < 1.5 * foot_speed;
      }
      for (const auto& s : hysteresis_spans(enter, stay, min_frames)) {
        Constraint c;
        c.type = ConstraintType::kPlant;
        c.joints = {t};
        c.first = s[0];
        c.last = s[1];
        c.weight = opt.weight;
        c.detected = true;
        out.push_back(c);
      }
      Constraint floor;
      floor.type = ConstraintType::kFloor;
      floor.joints = {t};
      floor.first = 0;
      floor.last = frames - 1;
      floor.weight = opt.weight;
      floor.detected = true;
      out.push_back(floor);
    }
  }
  for (const auto& pair : opt.pairs) {
    const JointIndex r0 = ref_of(pair[0]), r1 = ref_of(pair[1]);
    if (r0 == kNoParent || r1 == kNoParent || pair[0] == pair[1]) continue;
    for (long long f = 0; f < frames; ++f) {
      const double d = (poses.position(f, r0) - poses.position(f, r1)).norm();
      enter[static_cast<size_t>(f)] = d < pair_distance;
      stay[static_cast<size_t>(f)] = d < 1.25 * pair_distance;
    }
    for (const auto& s : hysteresis_spans(enter, stay, pair_min_frames)) {
      Constraint c;
      c.type = ConstraintType::kTouch;
      c.joints = {pair[0], pair[1]};
      c.first = s[0];
      c.last = s[1];
      c.weight = opt.weight;
      c.detected = true;
      out.push_back(c);
    }
  }
  return out;
}

std::vector<JointIndex> guess_foot_joints(const Skeleton& s) {
  std::vector<JointIndex> out;
  if (s.num_joints() == 0) return out;
  const JointIndex pelvis = pelvis_joint(s);
  if (!rest_pose_stands(s)) {
    const std::optional<std::array<JointIndex, 2>> legs = leg_branches(s);
    if (!legs) return out;
    const std::vector<double> chains = longest_chains(s);
    for (const JointIndex leg : *legs) {
      // Down the leg along its longest chain of bones, end sites included.
      JointIndex j = leg;
      while (!s.children(j).empty()) j = longest_child(s, chains, j);
      out.push_back(j);
      if (s.parent(j) != kNoParent && s.parent(j) != pelvis) out.push_back(s.parent(j));
    }
    std::sort(out.begin(), out.end());
    return out;
  }
  const int up = axis_index(s.up_axis());
  const std::vector<Vec3> rest = s.rest_positions();
  const std::vector<Vec3> pts = rest_points_with_end_sites(s);
  double lowest = pts[0][up];
  for (const Vec3& p : pts) lowest = std::min(lowest, p[up]);
  const double leg = leg_length(s);
  for (JointIndex branch : s.children(pelvis)) {
    JointIndex best = kNoParent;
    const std::vector<char> in_branch = subtree_mask(s, branch);
    for (JointIndex j = branch; j < s.num_joints(); ++j) {
      if (!in_branch[static_cast<size_t>(j)] || !s.children(j).empty()) continue;
      if (best == kNoParent || rest[static_cast<size_t>(j)][up] < rest[static_cast<size_t>(best)][up]) best = j;
    }
    if (best == kNoParent) continue;
    // A leaf well above the ground (e.g. a tail or a spine tip) is not a foot.
    if (rest[static_cast<size_t>(best)][up] - lowest > 0.25 * leg) continue;
    out.push_back(best);
    const JointIndex parent = s.parent(best);
    if (parent != kNoParent && parent != pelvis && rest[static_cast<size_t>(parent)][up] - lowest <= 0.25 * leg)
      out.push_back(parent);
  }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace motionmill
