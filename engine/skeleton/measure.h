#pragma once
// Size measurements of a skeleton's rest pose, used to derive scale-free thresholds and
// the root-translation scale between two bodies.

#include <array>
#include <optional>
#include <span>

#include "engine/skeleton/skeleton.h"

namespace motionmill {

// Rest-pose positions of every joint followed by every end site.
std::vector<Vec3> rest_points_with_end_sites(const Skeleton& skeleton);

// The pelvis: walking down from the root through single-child joints, the first joint
// with two or more children (the root itself for most rigs; Hips below a static root).
// When that joint has no two mirrored branches (as many joints each, at least 3, chains
// within 25%) but one branch holds at least 75% of the joints below it (the rest: helper
// joints beside the body, as Unreal's ik_* bones under `root`) and that branch's first
// branching joint has such a pair, the pelvis is that joint.
JointIndex pelvis_joint(const Skeleton& skeleton);

// Extent of the rest pose (joints and end sites) along the skeleton's up axis.
double skeleton_height(const Skeleton& skeleton);
// Largest extent of the rest pose along any axis: a size that does not need the up axis.
double skeleton_size(const Skeleton& skeleton);

// Longest sum of bone lengths from joint j down to a tip (end sites included).
double longest_chain_below(const Skeleton& skeleton, JointIndex j);

// [J]: the joints in each joint's subtree, itself included; O(joints).
std::vector<int> subtree_sizes(const Skeleton& skeleton);

// [J]: 1 for `root` and every joint below it, else 0; O(joints), where a loop asking
// is_ancestor_or_self of every joint costs joints x depth (seconds on a 40k-joint leg).
std::vector<char> subtree_mask(const Skeleton& skeleton, JointIndex root);

// longest_chain_below of every joint at once, in O(joints) ([J]).
std::vector<double> longest_chains(const Skeleton& skeleton);

// The child of j on its longest chain (its bone plus its own longest chain; ties keep the
// first child), or kNoParent when j has no child. `chains`: longest_chains(skeleton), so
// that walking a leg down is linear in its length.
JointIndex longest_child(const Skeleton& skeleton, std::span<const double> chains, JointIndex j);

// The two legs: of the pelvis's child branches whose longest chains (bone lengths down to
// a tip, end sites included) are within 25% of each other, the two most alike bone by bone
// (the sum of the differences of their non-zero bones in order, over the longer chain), as
// a body's left and right legs are and its spine (with arms and head) is not. nullopt when
// no two branches are such.
std::optional<std::array<JointIndex, 2>> leg_branches(const Skeleton& skeleton);

// Bone lengths from the pelvis down a leg's longest chain, the mean of the two legs; the
// longest chain below the pelvis when there is no pair of legs. Independent of the pose.
double leg_chain_length(const Skeleton& skeleton);

// How a posed skeleton stands: `height`, the pelvis above the lowest joint or end site
// along `up` (unit); `standing`, whether both legs reach down: the tip of each (its
// deepest joint or end site) at least half the leg's length below the pelvis along `up`.
// `positions` and `global_rotations` [J]: the pose (world); a skeleton without legs stands
// when the pelvis is above its lowest point.
struct Stance {
  double height = 0.0;
  bool standing = false;
};
Stance measure_stance(const Skeleton& skeleton, std::span<const Vec3> positions,
                      std::span<const Quat> global_rotations, const Vec3& up);

// Whether the rest pose stands along the skeleton's up axis (measure_stance) with the
// pelvis measurably above its lowest point.
bool rest_pose_stands(const Skeleton& skeleton);

// Leg length of the rest pose: the pelvis's height above the lowest rest point along the
// up axis when the rest pose stands (measure_stance), plus what the legs' downward bones
// (within 60 degrees of down: thigh and shin) lose to slant, so a rest pose with splayed
// legs measures as it would stand straight; else leg_chain_length: many BVH
// exporters keep a rest pose that lies along one axis (bones along +X) and put the
// posture in the rotations.
double leg_length(const Skeleton& skeleton);

// Up axis guessed from the rest pose: the legs are the two longest, nearly parallel
// chains below the pelvis; up is the axis most opposite to them. `sign` is +1 when up
// points along the positive axis.
struct UpAxisGuess {
  Axis axis = Axis::kY;
  int sign = 1;
  bool confident = false;  // false: no leg pair found, the largest extent was used
};
UpAxisGuess guess_up_axis(const Skeleton& skeleton);

}  // namespace motionmill
