#pragma once
// The per-clip retarget pipeline (DESIGN §6, process stage):
//   reference FK -> contact detection -> transfer -> unconstrained target FK ->
//   constraint targets -> refine constrained frames -> final FK -> metrics
// Every per-frame stage runs as a parallel_for over blocked frame ranges, so one long clip
// uses every core; every frame's result depends only on its own inputs, so the output is
// the same bits at any thread count and any grain.

#include <map>
#include <memory>
#include <mutex>
#include <optional>

#include "engine/constraints/contact_detection.h"
#include "engine/retarget/plan.h"
#include "engine/retarget/target_scale.h"
#include "engine/rig/rig.h"
#include "engine/scheduler/library_runner.h"
#include "engine/solver/solver_options.h"

namespace motionmill {

// An explicit constraint as the user wrote it: joint names (target names or canonical
// keys), a clip filter, frames. Resolved against each clip's target in the pipeline.
struct ConstraintRequest {
  std::string clip = "*";
  ConstraintType type = ConstraintType::kPin;
  std::vector<std::string> joints;
  long long first = 0, last = -1;  // last < 0: to the end of the clip
  double weight = 1000;
  bool meet_at_reference = false;
  std::optional<double> distance;
  Vec3 point = Vec3::Zero();
};

struct ContactRequest {
  bool feet = false;
  double foot_height = 0, foot_speed = 0;
  std::vector<std::array<std::string, 2>> pairs;  // names or canonical keys
  double pair_distance = 0;
};

// Where the target body comes from.
struct TargetSpecification {
  std::optional<Skeleton> skeleton;  // a fixed target (BVH hierarchy or skeleton file)
  std::optional<ScaleSpec> scale;    // or: the reference skeleton with scaled bones
  std::optional<Rig> rig;            // the target's name map (scale targets use the source rig)
  std::string name = "target";       // archive key of the target skeleton
};

struct PipelineOptions {
  RetargetOptions retarget;
  std::optional<Rig> source_rig;
  TargetSpecification target;
  // Presets a side without a rig is matched against (rig_inference.h); empty: none.
  std::vector<Rig> known_rigs;
  ContactRequest contacts;
  std::vector<ConstraintRequest> constraints;
  SolverOptions solver;
  int blend_frames = 5;
  bool positions = true;      // keep target joint positions in the output
  long long frame_grain = 512;  // frames per parallel task
};

class RetargetPipeline final : public ClipProcessor {
 public:
  explicit RetargetPipeline(PipelineOptions options);
  Result<ProcessedClip> process(LoadedClip&& clip) const override;

  // Target skeletons by archive key, for the sink (valid while the pipeline lives).
  const PipelineOptions& options() const { return options_; }

 private:
  struct PlanEntry {
    Skeleton reference;
    std::unique_ptr<Skeleton> target;
    std::string target_name;
    std::optional<Rig> target_rig;  // the target's name map: given, or inferred
    RetargetPlan plan;
  };
  // The plan for this reference skeleton; a new plan's notes (rigs inferred) go to `notes`.
  // `rest_is_a_frame`: RetargetOptions::reference_rest_is_a_frame for this clip (its plan
  // is then its own: the leg ratio is measured over its motion).
  Result<const PlanEntry*> plan_for(const Skeleton& reference, const Motion& motion, bool rest_is_a_frame,
                                    std::vector<std::string>& notes) const;

  PipelineOptions options_;
  mutable std::mutex mutex_;
  mutable std::vector<std::unique_ptr<PlanEntry>> plans_;
};

}  // namespace motionmill
