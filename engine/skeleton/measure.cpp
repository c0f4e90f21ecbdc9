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

namespace {
JointIndex first_branching(const Skeleton& s, JointIndex j) {
  while (s.children(j).size() == 1) j = s.children(j)[0];
  return j;
}

// Whether two children of j look like a left and a right leg by topology alone: as many
// joints below each (at least a knee and an ankle), and chains of about one length.
// `chains`: longest_chains(s).
bool mirrored_pair_below(const Skeleton& s, const std::vector<int>& size, const std::vector<double>& chains,
                         JointIndex j) {
  const std::span<const JointIndex> c = s.children(j);
  for (size_t a = 0; a < c.size(); ++a)
    for (size_t b = a + 1; b < c.size(); ++b) {
      const int na = size[static_cast<size_t>(c[a])];
      if (na < 3 || na != size[static_cast<size_t>(c[b])]) continue;
      const double la = s.offset(c[a]).norm() + chains[static_cast<size_t>(c[a])];
      const double lb = s.offset(c[b]).norm() + chains[static_cast<size_t>(c[b])];
      if (la > 0.0 && lb > 0.0 && std::abs(la - lb) <= 0.25 * std::max(la, lb)) return true;
    }
  return false;
}
}  // namespace

JointIndex pelvis_joint(const Skeleton& s) {
  if (s.num_joints() == 0) return 0;
  const JointIndex j = first_branching(s, 0);
  const std::vector<int> size = subtree_sizes(s);
  const std::vector<double> chains = longest_chains(s);
  if (mirrored_pair_below(s, size, chains, j)) return j;
  // Helper joints beside the body at its top (Unreal's ik_foot_root and ik_hand_root
  // under `root`, props): when one branch holds three quarters of the joints and the legs
  // hang from it, its first branching joint is the pelvis. (A body's spine, arms and head
  // hold less than that beside two legs, unless it has fingers.)
  const int below = size[static_cast<size_t>(j)] - 1;
  for (const JointIndex c : s.children(j)) {
    if (4 * size[static_cast<size_t>(c)] < 3 * below) continue;
    const JointIndex k = first_branching(s, c);
    if (mirrored_pair_below(s, size, chains, k)) return k;
  }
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

}  // namespace

double longest_chain_below(const Skeleton& s, JointIndex j) {
  // One linear pass, no recursion: a recursive walk went as deep as the chain (a 100k-joint
  // leg on a worker thread's stack).
  return longest_chains(s)[static_cast<size_t>(j)];
}

std::vector<int> subtree_sizes(const Skeleton& s) {
  std::vector<int> n(static_cast<size_t>(s.num_joints()), 1);
  for (JointIndex j = s.num_joints() - 1; j > 0; --j) n[static_cast<size_t>(s.parent(j))] += n[static_cast<size_t>(j)];
  return n;
}

std::vector<char> subtree_mask(const Skeleton& s, JointIndex root) {
  std::vector<char> in(static_cast<size_t>(s.num_joints()), 0);
  in[static_cast<size_t>(root)] = 1;
  for (JointIndex j = root + 1; j < s.num_joints(); ++j) in[static_cast<size_t>(j)] = in[static_cast<size_t>(s.parent(j))];
  return in;
}

std::vector<double> longest_chains(const Skeleton& s) {
  std::vector<double> chain(static_cast<size_t>(s.num_joints()), 0.0);
  for (JointIndex j = s.num_joints() - 1; j >= 0; --j) {  // children come after their parents
    const auto ju = static_cast<size_t>(j);
    if (s.end_site(j)) chain[ju] = std::max(chain[ju], s.end_site(j)->norm());
    if (const JointIndex p = s.parent(j); p != kNoParent)
      chain[static_cast<size_t>(p)] = std::max(chain[static_cast<size_t>(p)], s.offset(j).norm() + chain[ju]);
  }
  return chain;
}

JointIndex longest_child(const Skeleton& s, std::span<const double> chains, JointIndex j) {
  JointIndex next = kNoParent;
  double best = -1.0;
  for (const JointIndex c : s.children(j)) {
    const double reach = s.offset(c).norm() + chains[static_cast<size_t>(c)];
    if (reach > best) {
      best = reach;
      next = c;
    }
  }
  return next;
}

double skeleton_height(const Skeleton& s) {
  return extent_along(rest_points_with_end_sites(s), axis_index(s.up_axis()));
}

double skeleton_size(const Skeleton& s) {
  const std::vector<Vec3> pts = rest_points_with_end_sites(s);
  return std::max({extent_along(pts, 0), extent_along(pts, 1), extent_along(pts, 2)});
}

// Two branches whose chains differ by more than this fraction are not a pair of legs (a
// one-legged test rig pairs its leg with its spine otherwise).
constexpr double kLegMismatch = 0.25;

namespace {
// The bone lengths down a branch's longest chain, its end site last; zero-length bones
// (CMU's LHipJoint sits on the pelvis) are left out, so that they do not shift the rest.
std::vector<double> chain_bones(const Skeleton& s, std::span<const double> chains, JointIndex branch) {
  std::vector<double> bones;
  const double eps = 1e-9 * std::max(1e-12, skeleton_size(s));
  JointIndex j = branch;
  for (JointIndex next = branch; next != kNoParent; next = longest_child(s, chains, j)) {
    j = next;
    if (s.offset(j).norm() > eps) bones.push_back(s.offset(j).norm());
  }
  if (const auto& es = s.end_site(j); es && es->norm() > eps) bones.push_back(es->norm());
  return bones;
}
}  // namespace

std::optional<std::array<JointIndex, 2>> leg_branches(const Skeleton& s) {
  if (s.num_joints() == 0) return std::nullopt;
  const std::span<const JointIndex> branches = s.children(pelvis_joint(s));
  const std::vector<double> chains = longest_chains(s);
  std::vector<std::vector<double>> bones;
  for (const JointIndex b : branches) bones.push_back(chain_bones(s, chains, b));
  std::optional<std::array<JointIndex, 2>> best;
  double best_mismatch = INFINITY;
  for (size_t a = 0; a < branches.size(); ++a) {
    for (size_t b = a + 1; b < branches.size(); ++b) {
      const double la = s.offset(branches[a]).norm() + chains[static_cast<size_t>(branches[a])];
      const double lb = s.offset(branches[b]).norm() + chains[static_cast<size_t>(branches[b])];
      if (!(la > 0.0 && lb > 0.0) || std::abs(la - lb) / std::max(la, lb) > kLegMismatch) continue;
      // Bone by bone: a body's legs mirror each other, so a leg scaled on its own still
      // pairs with its twin, not with a spine-and-arm chain of about its total length
      // (CMU with legs x0.8 paired its right leg with its spine by totals).
      const std::vector<double>&x = bones[a], &y = bones[b];
      double differ = 0;
      for (size_t i = 0; i < std::max(x.size(), y.size()); ++i)
        differ += std::abs((i < x.size() ? x[i] : 0.0) - (i < y.size() ? y[i] : 0.0));
      const double mismatch = differ / std::max(la, lb);
      if (mismatch < best_mismatch) {  // ties keep the first pair
        best_mismatch = mismatch;
        best = std::array<JointIndex, 2>{branches[a], branches[b]};
      }
    }
  }
  return best;
}

double leg_chain_length(const Skeleton& s) {
  if (s.num_joints() == 0) return 0.0;
  const std::optional<std::array<JointIndex, 2>> legs = leg_branches(s);
  const std::vector<double> chains = longest_chains(s);
  if (!legs) return chains[static_cast<size_t>(pelvis_joint(s))];
  double sum = 0.0;
  for (const JointIndex leg : *legs) sum += s.offset(leg).norm() + chains[static_cast<size_t>(leg)];
  return 0.5 * sum;
}

Stance measure_stance(const Skeleton& s, std::span<const Vec3> positions, std::span<const Quat> global_rotations,
                      const Vec3& up) {
  Stance out;
  if (s.num_joints() == 0) return out;
  const auto n = static_cast<size_t>(s.num_joints());
  // Per joint, the lowest height along `up` of the joint or its end site.
  std::vector<double> low(n);
  for (size_t j = 0; j < n; ++j) {
    low[j] = positions[j].dot(up);
    if (const auto& es = s.end_site(static_cast<JointIndex>(j)))
      low[j] = std::min(low[j], (positions[j] + global_rotations[j] * *es).dot(up));
  }
  const JointIndex pelvis = pelvis_joint(s);
  const double top = positions[static_cast<size_t>(pelvis)].dot(up);
  out.height = top - *std::min_element(low.begin(), low.end());
  const std::optional<std::array<JointIndex, 2>> legs = leg_branches(s);
  if (!legs) {
    out.standing = out.height > 0.0;
    return out;
  }
  out.standing = true;
  const std::vector<double> chains = longest_chains(s);
  for (const JointIndex leg : *legs) {
    double lowest = INFINITY;
    const std::vector<char> in_leg = subtree_mask(s, leg);
    for (JointIndex j = leg; j < s.num_joints(); ++j)
      if (in_leg[static_cast<size_t>(j)]) lowest = std::min(lowest, low[static_cast<size_t>(j)]);
    const double length = s.offset(leg).norm() + chains[static_cast<size_t>(leg)];
    if (!(top - lowest >= 0.5 * length)) out.standing = false;
  }
  return out;
}

namespace {
Stance rest_stance(const Skeleton& s) {
  const std::vector<Vec3> rest = s.rest_positions();
  const std::vector<Quat> identity(rest.size(), Quat::Identity());
  return measure_stance(s, rest, identity, Vec3::Unit(axis_index(s.up_axis())));
}

// Whether a rest stance stands, with the pelvis measurably above its lowest point.
bool stands(const Skeleton& s, const Stance& stance) {
  return stance.standing && stance.height > 1e-6 * std::max(1e-12, skeleton_size(s));
}
}  // namespace

bool rest_pose_stands(const Skeleton& s) { return s.num_joints() > 0 && stands(s, rest_stance(s)); }

namespace {
// What a standing rest pose's legs lose to slant: along each leg's longest chain, the bones
// that point down (within 60 degrees of it: thigh and shin, not a sideways hip offset or a
// forward foot) count their length minus their drop; the mean of the two legs. CMU's rest
// legs splay out by ~20 degrees, so its pelvis height said 6% less leg than the bones have
// and every body retargeted from it floated (11-13 cm on a 1.7 m one).
double slant_loss(const Skeleton& s, const std::vector<Vec3>& rest) {
  const std::optional<std::array<JointIndex, 2>> legs = leg_branches(s);
  if (!legs) return 0.0;
  const Vec3 up = Vec3::Unit(axis_index(s.up_axis()));
  const std::vector<double> chains = longest_chains(s);
  double loss = 0.0;
  for (const JointIndex leg : *legs) {
    for (JointIndex j = leg;;) {
      const Vec3 bone = rest[static_cast<size_t>(j)] - rest[static_cast<size_t>(s.parent(j))];
      const double length = bone.norm(), drop = -bone.dot(up);
      if (length > 0.0 && drop >= 0.5 * length) loss += length - drop;
      const JointIndex next = longest_child(s, chains, j);
      if (next == kNoParent) break;
      j = next;
    }
  }
  return 0.5 * loss;
}
}  // namespace

double leg_length(const Skeleton& s) {
  if (s.num_joints() == 0) return 0.0;
  const Stance stance = rest_stance(s);
  if (!stands(s, stance)) return leg_chain_length(s);
  return stance.height + slant_loss(s, s.rest_positions());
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
    const std::vector<char> in_branch = subtree_mask(s, c);
    for (JointIndex j = c; j < s.num_joints(); ++j) {
      if (!in_branch[static_cast<size_t>(j)] || !s.children(j).empty()) continue;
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
