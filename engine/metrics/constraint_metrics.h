#pragma once
// Constraint metrics of one clip: how well the refinement enforced the constraints and
// what it cost the motion (DESIGN §2 metrics). All lengths in the target's units.
//   max_residual            worst |e| over full-weight terms (ramp = 1) of every frame,
//                           at the refined pose; also per constraint type ("touch", ...)
//   mean/max_deviation_deg  angle between refined and transferred local rotations, over
//                           every joint of every constrained frame (frames with terms),
//                           from the reports (SolveReport::deviation_sum_deg; 0 without)
//   foot_skate_before/after mean horizontal displacement per frame (units / frame) of
//                           planted joints inside their plant spans, transfer vs refined
//   max_floor_penetration   worst depth below a floor constraint's level (floor + rest
//                           clearance) at the refined pose, over the floor spans
//   jitter_ratio            over the constrained joints: max over joints of
//                           (max acceleration refined) / (max acceleration transfer),
//                           acceleration = |x(f+1) - 2 x(f) + x(f-1)|; 1 = no added jitter
//   iterations              from the solve reports of constrained frames
// Poses are FK results of the same skeleton and clip ([F * J]). Reports: [F] or empty.

#include <span>
#include <string>
#include <utility>
#include <vector>

#include "engine/constraints/clip_constraints.h"
#include "engine/core/result.h"
#include "engine/kinematics/fk.h"
#include "engine/motion/motion.h"
#include "engine/solver/solver_options.h"

namespace motionmill {

struct ConstraintMetrics {
  double max_residual = 0;
  std::vector<std::pair<std::string, double>> max_residual_by_type;  // types present only
  double mean_deviation_deg = 0, max_deviation_deg = 0;
  double foot_skate_before = 0, foot_skate_after = 0;
  double max_floor_penetration = 0;
  double jitter_ratio = 1;
  double mean_iterations = 0;
  int max_iterations = 0;
  long long non_converged_frames = 0;
  long long constrained_frames = 0;
};

struct ConstraintMetricsInput {
  const Skeleton* target = nullptr;
  const ClipConstraints* constraints = nullptr;
  const Poses* transfer_poses = nullptr;
  const Poses* refined_poses = nullptr;
  std::span<const SolveReport> reports;  // [F] or empty
};

// Rejects null inputs and sizes that do not match (poses, constraints, reports).
Result<ConstraintMetrics> measure_constraints(const ConstraintMetricsInput& input);

// Horizontal drift measure used for foot_skate_*: mean horizontal displacement per frame
// of the plant constraints' joints inside their spans.
double foot_skate(const ClipConstraints& constraints, const Poses& poses);

}  // namespace motionmill
