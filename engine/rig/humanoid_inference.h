#pragma once
// Canonical keys for a humanoid whose joint names follow no shipped preset (3ds Max Biped's
// "Bip01 L Thigh", SMPL's "L_Knee", Rigify's "DEF-shin.L", Daz's "lShin", "UpperLeg_L"):
// the body's parts are found in the hierarchy, and the joints along each part are named by
// keywords. A file from an exporter we have never seen then still pairs with any known rig.
//
// Hierarchy: the pelvis (pelvis_joint) and its two leg branches (leg_branches); the spine is
// the pelvis's other branch with the most joints. Walking up the spine (into the child with
// the most joints), the first joint with a left and a right child branch carries the arms;
// its other branch with the most joints leads to the head. Each limb is walked down its
// longest chain (longest_child), so twist bones beside it are passed by.
//
// Sides: "Left"/"Right" anywhere (any case), a token "L"/"R" between separators (_ . - space),
// a leading l/r before a capital that starts a word ("lShin", "RHipJoint"), a closing capital
// L/R after a lower-case letter ("ThighL"), or a leading l/r
// run into a body part in lower case (ASF's "lfemur", "rhumerus"). A branch takes the side
// of its first joint that has one.
//
// Keywords, matched in the name lower-cased with the side marker, separators and any
// namespace ("mixamorig:") removed ("Character1_LeftLeg" -> "character1leg"), in chain order (each
// part after the one above it); leaf joints named *end*, *nub*, *site* are tips, never parts:
//   legs: UpperLeg  upleg | upperleg | thigh | femur, else the last hip above LowerLeg (CMU's
//                   LHipJoint -> LeftHip), else the joint above LowerLeg;
//         LowerLeg  lowerleg | loleg | knee | shin | calf | tibia, else a name ending in "leg";
//         Foot      foot | ankle;   Toes  toe | ball, else the joint below Foot.
//   arms: Hand      hand | wrist;   LowerArm  forearm | lowerarm | loarm | elbow;
//         UpperArm  upperarm | uparm | humerus | shldr, or a name ending in "arm" (not a
//                   forearm: "Character1_LeftArm"), else the joint above
//         LowerArm; Shoulder (clavicle): the joint above UpperArm, when it is not the chest.
//   trunk: Hips = the pelvis; the spine joints s0..sk below the arms' joint: Spine = s0,
//         Chest = s1 (when k >= 1), UpperChest = sk (when k >= 2), whatever sk's name (Biped
//         hangs the clavicles on "Bip01 Neck": a Neck above the clavicles would cross the
//         mapping with rigs whose clavicles hang on the chest); Neck = the head chain's first
//         joint when the chain has two or more, Head = its joint named *head*, else its last.
// nullopt unless every body key of rig_inference.h (Hips, Head, both legs to the feet, both
// arms to the hands) is found, each side on its own branch.

#include <optional>
#include <string_view>

#include "engine/rig/rig.h"
#include "engine/skeleton/skeleton.h"

namespace motionmill {

enum class BodySide { kNone, kLeft, kRight };

// The side a joint name marks (see above); kNone for none or both.
BodySide side_of_name(std::string_view name);

// The name lower-cased, without namespace, side marker or separators: "Bip01 L Thigh" ->
// "bip01thigh", "mixamorig:LeftUpLeg" -> "upleg", "lShin" -> "shin".
std::string part_of_name(std::string_view name);

// The rig (named "humanoid", the skeleton's up axis) or nullopt.
std::optional<Rig> infer_humanoid_rig(const Skeleton& skeleton);

}  // namespace motionmill
