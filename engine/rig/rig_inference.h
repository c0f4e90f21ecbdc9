#pragma once
// Which known rig preset a skeleton's joint names follow, for a skeleton given without a
// rig: a file from a known exporter then pairs with any other known rig through canonical
// keys, and canonical names (scale groups, contact joints) work on it (DESIGN §3: "any two
// known rigs can be paired").
//
// A preset fits a skeleton when every one of its body keys (Hips, the legs down to the
// feet, the arms down to the hands, Head; those of them it lists, at least 8) names a joint
// of the skeleton (exactly, or up to a namespace prefix: `rig_entry_joints`). Of the fitting
// presets the one naming the most joints wins; ties go to the one found first. The result
// keeps only the entries that name a joint (a file without fingers still fits a preset
// with fingers), under the skeleton's own joint names. Only the name map is taken: the
// preset's up axis and unit stay the file's. When no preset fits, the joints are named from
// the hierarchy and keywords (humanoid_inference.h), and the rig is called "humanoid".

#include <optional>
#include <span>
#include <string>

#include "engine/rig/rig.h"
#include "engine/skeleton/skeleton.h"

namespace motionmill {

struct InferredRig {
  Rig rig;          // named after the preset; entries that name a joint of the skeleton
  int listed = 0;   // entries the preset lists
  int matched = 0;  // of them, entries that name a joint (rig.map.size())
  bool from_hierarchy = false;  // no preset fitted: infer_humanoid_rig named the joints

  // "cmu_adcmu (31 of 31 entries)", for notes.
  std::string describe() const;
};

// The best fitting preset, else the hierarchy's naming (from_hierarchy), else nullopt.
std::optional<InferredRig> infer_rig(const Skeleton& skeleton, std::span<const Rig> known);
// The presets only.
std::optional<InferredRig> infer_preset(const Skeleton& skeleton, std::span<const Rig> known);

}  // namespace motionmill
