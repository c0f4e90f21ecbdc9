#include "engine/skeleton/measure.h"

#include <algorithm>
#include <cmath>

namespace motionmill {

std::vector<Vec3> rest_points_with_end_sites(const Skeleton& s) {
  std::vector<Vec3> pts = s.rest_positions();
  const size_t n = pts.size();
  for (size_t j = 0; j < n; ++j) {
    if (s.end_site(static_cast<JointIndex>(j))) pts.push_back(pts[j] + *s.end_site(static_cast<JointIndex>(j)));
  }
  return pts;
}

JointIndex pelvis_joint(const Skeleton& s) {
  JointIndex j = 0;
  while (s.num_joints() > 0 && s.children(j).size() == 1) j = s.children(j)[0];
  return j;
}

namespace {
double extent_along(const std::vector<Vec3>& pts, int axis) {
  if (pts.empty()) return 0.0;
  double lo = pts[0][axis], hi = pts[0][axis];
  for (const Vec3& p : pts) {
    lo = std::min(lo, p[axis]);
    hi = std::max(hi, p[axis]);
  }
  return hi - lo;
}

// Longest sum of bone lengths from j down to any tip (end sites included).
double longest_chain(const Skeleton& s, JointIndex j) {
  double best = s.end_site(j) ? s.end_site(j)->norm() : 0.0;
  for (JointIndex c : s.children(j)) best = std::max(best, s.offset(c).norm() + longest_chain(s, c));
  return best;
}
}  // namespace

double skeleton_height(const Skeleton& s) {
  return extent_along(rest_points_with_end_sites(s), axis_index(s.up_axis()));
}

double skeleton_size(const Skeleton& s) {
  const std::vector<Vec3> pts = rest_points_with_end_sites(s);
  return std::max({extent_along(pts, 0), extent_along(pts, 1), extent_along(pts, 2)});
}

double leg_length(const Skeleton& s) {
  if (s.num_joints() == 0) return 0.0;
  const int up = axis_index(s.up_axis());
  const std::vector<Vec3> rest = s.rest_positions();
  const std::vector<Vec3> pts = rest_points_with_end_sites(s);
  const JointIndex pelvis = pelvis_joint(s);
  double lowest = rest[static_cast<size_t>(pelvis)][up];
  for (const Vec3& p : pts) lowest = std::min(lowest, p[up]);
  const double h = rest[static_cast<size_t>(pelvis)][up] - lowest;
  if (h > 1e-6 * std::max(1e-12, skeleton_size(s))) return h;
  return longest_chain(s, pelvis);
}

UpAxisGuess guess_up_axis(const Skeleton& s) {
  UpAxisGuess guess;
  if (s.num_joints() == 0) return guess;
  const std::vector<Vec3> rest = s.rest_positions();
  const JointIndex pelvis = pelvis_joint(s);
  const Vec3 origin = rest[static_cast<size_t>(pelvis)];
  // Tip of every leaf below the pelvis, tagged with the pelvis child it hangs from.
  struct Tip { Vec3 dir; double length; JointIndex branch; };
  std::vector<Tip> tips;
  for (JointIndex c : s.children(pelvis)) {
    for (JointIndex j = c; j < s.num_joints(); ++j) {
      if (!s.is_ancestor_or_self(c, j) || !s.children(j).empty()) continue;
      Vec3 tip = rest[static_cast<size_t>(j)] + s.end_site(j).value_or(Vec3::Zero());
      const Vec3 d = tip - origin;
      if (d.norm() > 0) tips.push_back({d, d.norm(), c});
    }
  }
  double best = 0.0;
  Vec3 down = Vec3::Zero();
  for (size_t a = 0; a < tips.size(); ++a) {
    for (size_t b = a + 1; b < tips.size(); ++b) {
      if (tips[a].branch == tips[b].branch) continue;
      // Legs are long and nearly parallel; CMU's splayed legs still have cos ~0.67. Weighting
      // by the cosine keeps a long arm-and-leg pair from beating the two legs.
      const double cosine = tips[a].dir.dot(tips[b].dir) / (tips[a].length * tips[b].length);
      const double score = (tips[a].length + tips[b].length) * cosine;
      if (cosine > 0.5 && score > best) {
        best = score;
        down = tips[a].dir / tips[a].length + tips[b].dir / tips[b].length;
      }
    }
  }
  if (best > 0.0) {
    int axis = 0;
    down.cwiseAbs().maxCoeff(&axis);
    guess.axis = static_cast<Axis>(axis);
    guess.sign = down[axis] < 0 ? 1 : -1;
    guess.confident = true;
    return guess;
  }
  const std::vector<Vec3> pts = rest_points_with_end_sites(s);
  int axis = 1;
  Vec3(extent_along(pts, 0), extent_along(pts, 1), extent_along(pts, 2)).maxCoeff(&axis);
  guess.axis = static_cast<Axis>(axis);
  return guess;
}

}  // namespace motionmill
