#pragma once
// Automatic contact detection on the REFERENCE motion (DESIGN §4), returning constraints on
// the TARGET (joint indices of the target, frames of the clip).
//
// Feet: for each foot joint (target index, mapped to its reference joint), a frame is in
// contact when the reference joint is low and slow:
//   height  = up . x - (its 5th-percentile height over the clip)   < foot_height
//   speed   = |x(f + k) - x(f - k)| / (2k / fps), k ~ fps / 60      < foot_speed
// (k widens, up to 0.1 s, when the joint's track is noisy, as keypoints from pose
// estimation or a Kinect are: the noise measured from its second differences must add
// under a third of foot_speed to a resting joint; clean mocap keeps k ~ fps / 60)
// with hysteresis (a contact ends only when height > 1.5 foot_height or speed >
// 1.5 foot_speed) and a minimum duration (min_frames). Each contact span gives a plant;
// every foot joint also gets a floor constraint over the whole clip.
// Pairs: target joint pairs whose reference joints come closer than pair_distance (exit
// at 1.25 pair_distance) for at least pair_min_frames give a touch (distance = the reference's,
// meeting around the unconstrained midpoint).
// Defaults (0 = derived) scale with the reference skeleton's height H (its rest pose's when
// that stands, else the median extent along up of its posed frames):
//   foot_height = 0.04 H, foot_speed = 0.25 H per second, pair_distance = 0.07 H,
//   min_frames = max(2, round(0.1 s * fps)), pair_min_frames = max(2, round(0.04 s * fps)).
// Unmapped joints (reference_of_target = kNoParent) are skipped. Output order: per foot
// joint (plants by time, then its floor), then per pair (touches by time).

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "engine/constraints/constraint.h"
#include "engine/kinematics/fk.h"
#include "engine/skeleton/skeleton.h"

namespace motionmill {

struct ContactDetectionOptions {
  bool feet = true;
  double foot_height = 0;  // length units of the reference; 0 = derived from skeleton size
  double foot_speed = 0;   // length units per second; 0 = derived
  std::vector<std::array<JointIndex, 2>> pairs;  // target joint pairs that may touch
  double pair_distance = 0;                       // 0 = derived from size
  int min_frames = 0;                             // feet; 0 = derived from fps (~0.1 s)
  int pair_min_frames = 0;                        // pairs; 0 = derived from fps (~0.04 s: claps are brief)
  double weight = 1000.0;                         // weight of the constraints produced
};

// Boolean per-frame contact signal -> inclusive spans of at least `min_frames` frames.
// `enter[f]` starts a contact, `stay[f]` keeps one going (hysteresis: enter implies stay).
std::vector<std::array<long long, 2>> hysteresis_spans(std::span<const std::uint8_t> enter,
                                                       std::span<const std::uint8_t> stay, int min_frames);

std::vector<Constraint> detect_contacts(const Skeleton& reference, const Poses& reference_poses, double fps,
                                        std::span<const JointIndex> reference_of_target, const Skeleton& target,
                                        std::span<const JointIndex> foot_joints,
                                        const ContactDetectionOptions& options);

// Fallback when no canonical foot names are known: for each child branch of the pelvis,
// the lowest leaf (rest pose, along the skeleton's up axis) and its parent when that is
// also within a quarter leg length of the ground. A rest pose that does not stand
// (rest_pose_stands) has no ground: there, of each leg (leg_branches), the leaf that ends
// its longest chain and that leaf's parent. Index order.
std::vector<JointIndex> guess_foot_joints(const Skeleton& skeleton);

}  // namespace motionmill
