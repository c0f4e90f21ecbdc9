#pragma once
// Skeleton: the validated, immutable joint tree every engine job reads.
// Invariants (established by build_skeleton, relied on everywhere):
//   - exactly one root, joint 0, parent kNoParent;
//   - parent(j) < j for every other joint (one top-down pass visits parents first);
//   - names unique and non-empty; offsets and end sites finite.
// Thread-safety: const after construction; share freely.

#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "engine/core/result.h"
#include "engine/skeleton/skeleton_desc.h"

namespace motionmill {

class Skeleton {
 public:
  Skeleton() = default;  // empty (0 joints): valid, but most jobs reject it

  int num_joints() const { return static_cast<int>(names_.size()); }
  const std::string& name() const { return name_; }
  Axis up_axis() const { return up_axis_; }

  std::span<const std::string> names() const { return names_; }
  const std::string& joint_name(JointIndex j) const { return names_[static_cast<size_t>(j)]; }
  std::span<const JointIndex> parents() const { return parents_; }
  JointIndex parent(JointIndex j) const { return parents_[static_cast<size_t>(j)]; }
  std::span<const Vec3> offsets() const { return offsets_; }
  const Vec3& offset(JointIndex j) const { return offsets_[static_cast<size_t>(j)]; }
  std::span<const JointIndex> children(JointIndex j) const {
    const size_t b = child_begin_[static_cast<size_t>(j)], e = child_begin_[static_cast<size_t>(j) + 1];
    return std::span<const JointIndex>(child_list_).subspan(b, e - b);
  }
  const std::optional<Vec3>& end_site(JointIndex j) const { return end_sites_[static_cast<size_t>(j)]; }

  // Index of the joint with this exact name.
  std::optional<JointIndex> find(std::string_view joint_name) const;

  // Joints with no child joint (end effectors), in index order.
  std::vector<JointIndex> leaves() const;
  // The chain from the root down to j, root first.
  std::vector<JointIndex> chain_to(JointIndex j) const;
  // True when a is j or an ancestor of j.
  bool is_ancestor_or_self(JointIndex a, JointIndex j) const;

  // Rest pose positions (all rotations identity; root at its offset), end sites excluded.
  std::vector<Vec3> rest_positions() const;

  // The editable description this skeleton was built from (for writers and editors).
  SkeletonDesc to_desc() const;

  // Returns a copy with other offsets (same topology); sizes must match.
  Skeleton with_offsets(std::span<const Vec3> offsets) const;
  // Returns a copy with other end sites (entries must be finite); sizes must match.
  Skeleton with_end_sites(std::span<const std::optional<Vec3>> end_sites) const;

 private:
  friend Result<Skeleton> build_skeleton(const SkeletonDesc& desc);
  std::string name_;
  Axis up_axis_ = Axis::kY;
  std::vector<std::string> names_;
  std::vector<JointIndex> parents_;
  std::vector<Vec3> offsets_;
  std::vector<std::optional<Vec3>> end_sites_;
  std::vector<size_t> child_begin_{0};  // CSR: children of j are child_list_[b_j, b_{j+1})
  std::vector<JointIndex> child_list_;
};

// Validates `desc` and builds the runtime skeleton. Rejects, naming the joint:
// no joints, an empty or duplicate name, a parent name that does not exist, a parent
// listed after its child, a cycle, more than one root, a non-finite offset or end site.
Result<Skeleton> build_skeleton(const SkeletonDesc& desc);

}  // namespace motionmill
