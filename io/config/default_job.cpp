#include "io/config/job_config.h"

namespace motionmill::io {

// The same bytes as configs/default.toml (a test compares them): the demo job and the
// reference every key is documented in. Edit both together.
std::string default_job_toml() {
  return R"mmtoml(# motionmill default job: every key, with what it does, its allowed values and its default.
# Paths are relative to this file's folder. Unknown keys are errors (with a "did you mean").
# Run:  motionmill run JOB.toml      (motionmill demo runs the embedded copy of this file)

[source]
# Input clips: files or globs (*, ?, [abc], ** = any depth), expanded in sorted order.
# .bvh files carry rotations; .npy ([F, J, 3] or [F, J*3], float32/float64) and .csv
# (one row per frame, J*3 numbers, optional header "Hips_x,Hips_y,Hips_z,...") carry joint
# positions and need `skeleton` below. A pattern that matches nothing is an error.
files = ["clips/*.bvh"]
# Topology of positions input: a skeleton file (names, parents, offsets), e.g.
# "rigs/h36m.toml". "" = none (BVH input carries its own).
skeleton = ""
# Optional rig preset: this source's joint names -> canonical humanoid names, so that any
# two rigs can be paired (configs/rigs/*.toml). "" = names are used as they are.
rig = "rigs/cmu.toml"
# Neutral pose of the reference: "rest" (all rotations identity, default) or
# "first_frame" (frame 0 of each clip: the seed's F_0).
neutral = "rest"

[target]
# Exactly one of `bvh`, `skeleton` or a [target.scale] table gives the target model T_0.
# bvh = "target.bvh"            # its HIERARCHY is the target's neutral model
# skeleton = "rigs/robot.toml"  # a skeleton file: names, parents, offsets
# Optional rig preset for the target's names. "" = none.
rig = ""
# Neutral pose of the target: "rest" (default) or "first_frame" (of target.bvh).
neutral = "rest"

[target.scale]
# The seed's case: the source's own structure with other bone lengths.
# Factor for every bone not named below (> 0). Default 1.0.
default = 1.0
# Groups (canonical names: needs a rig, or names that are canonical): arms = UpperArm +
# LowerArm bones; legs = UpperLeg + LowerLeg; spine = bones from Hips up to Neck;
# neck = Neck (+ UpperNeck) bones; head = bones from Head; hands = bones from Hand and
# fingers; feet = bones from Foot and Toes.
arms = 1.4
# A joint name scales the bone(s) that joint rotates (from it to its children). A joint
# name wins over its group.
LeftForeArm = 1.2

[retarget]
# "bone_direction" (default): pose the target's neutral so each mapped bone points like
# the reference neutral's, then transfer global rotation deltas. "none": copy local
# rotations as they are (the seed; needs identical neutral shapes).
rest_alignment = "bone_direction"
# Root translation: "leg_ratio" (default: height and horizontal displacement scaled by
# target/reference leg length), "copy" (the seed: as it is), or [sx, sy, sz] per-axis scale.
root_translation = "leg_ratio"

[contacts]
# Automatic contact detection on the reference (this table present = enabled).
# Plant the feet while they are on the ground. Default true.
feet = true
# Height (>= 0, skeleton units) under which a foot counts as on the ground; 0 = derived
# from the skeleton's size. Default 0.0.
foot_height = 0.0
# Speed (>= 0, units per second) under which a grounded foot is planted; 0 = derived.
# Default 0.0.
foot_speed = 0.0
# Effector pairs that may touch (target names or canonical keys). Default none.
pairs = [["LeftHand", "RightHand"]]
# Reference distance (>= 0) under which a pair counts as touching; 0 = derived from the
# skeleton's size. Default 0.0.
pair_distance = 0.0

# Explicit constraints: any number of [[constraint]] tables (default none).
[[constraint]]
# Clip name (the file stem) or "*" for every clip. Default "*".
clip = "14_01"
# "touch" (2 joints keep their reference contact), "pin" (1 joint at `point`),
# "plant" (1 foot holds one world point over the span), "floor" (1 joint stays above the
# ground). Required.
type = "touch"
# Target joint names or canonical keys: 2 for touch, 1 for the others. Required.
joints = ["LeftHand", "RightHand"]
# Inclusive frame span [first, last]; absent = the whole clip.
frames = [120, 135]
# touch only: where the joints meet: "midpoint" (of the unconstrained target joints,
# default) or "reference" (the reference contact point scaled by the root mode).
target = "midpoint"
# touch only: "reference" (keep the source's distance, default) or a number >= 0
# (0 = both joints at one point, the seed's formulation).
distance = "reference"
# Weight (> 0) of this constraint against the rotation prior. Default 1000.0.
weight = 1000.0

[[constraint]]
clip = "14_01"
type = "pin"
joints = ["LeftFoot"]
frames = [0, 30]
# pin only (required for pin): the world point [x, y, z], in the target's units.
point = [0.0, 0.0, 0.0]
weight = 1000.0

[solver]
# "lm" (Levenberg-Marquardt, default) or "gradient_descent" (the seed's method).
method = "lm"
# "soft" (penalty `lambda`, the seed, default) or "hard" (augmented Lagrangian: drives
# the constraint residual to zero wherever the target can reach).
mode = "soft"
# Constraint penalty weight (> 0). Default 1000.0.
lambda = 1000.0
# Iteration cap per frame (>= 1). Default 100.
max_iterations = 100
# Convergence threshold on the cost decrease (> 0). Default 1e-6.
tolerance = 1e-6
# Frames over which a constraint's weight ramps in and out (>= 0). Default 5.
blend_frames = 5

[output]
# The HDF5 archive (written through ARCHIVE.partial + rename). Default "out/result.h5".
archive = "out/result.h5"
# Also store world joint positions per frame. Default true.
positions = true
# gzip level 0..9 (0 = none). Default 4.
compression = 4
# Non-empty: also write each clip as BVH into this folder. Default "" (none).
bvh_dir = ""

[job]
# Worker threads; 0 = all cores (default). Results never depend on it.
threads = 0
)mmtoml";
}

}  // namespace motionmill::io
