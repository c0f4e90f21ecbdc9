#include "engine/skeleton/skeleton.h"

#include <unordered_map>

namespace motionmill {

std::optional<JointIndex> Skeleton::find(std::string_view joint_name) const {
  for (size_t j = 0; j < names_.size(); ++j) {
    if (names_[j] == joint_name) return static_cast<JointIndex>(j);
  }
  return std::nullopt;
}

std::vector<JointIndex> Skeleton::leaves() const {
  std::vector<JointIndex> out;
  for (JointIndex j = 0; j < num_joints(); ++j) {
    if (children(j).empty()) out.push_back(j);
  }
  return out;
}

std::vector<JointIndex> Skeleton::chain_to(JointIndex j) const {
  std::vector<JointIndex> chain;
  for (JointIndex k = j; k != kNoParent; k = parent(k)) chain.push_back(k);
  return {chain.rbegin(), chain.rend()};
}

bool Skeleton::is_ancestor_or_self(JointIndex a, JointIndex j) const {
  for (JointIndex k = j; k != kNoParent; k = parent(k)) {
    if (k == a) return true;
    if (k < a) return false;  // parents have smaller indices
  }
  return false;
}

std::vector<Vec3> Skeleton::rest_positions() const {
  std::vector<Vec3> pos(offsets_.size());
  for (JointIndex j = 0; j < num_joints(); ++j) {
    const JointIndex p = parent(j);
    pos[static_cast<size_t>(j)] = p == kNoParent ? offset(j) : pos[static_cast<size_t>(p)] + offset(j);
  }
  return pos;
}

SkeletonDesc Skeleton::to_desc() const {
  SkeletonDesc desc;
  desc.name = name_;
  desc.up_axis = up_axis_;
  desc.joints.resize(names_.size());
  for (size_t j = 0; j < names_.size(); ++j) {
    JointDesc& jd = desc.joints[j];
    jd.name = names_[j];
    jd.parent = parents_[j] == kNoParent ? std::string() : names_[static_cast<size_t>(parents_[j])];
    jd.offset = offsets_[j];
    jd.end_site = end_sites_[j];
  }
  return desc;
}

Skeleton Skeleton::with_offsets(std::span<const Vec3> offsets) const {
  Skeleton copy = *this;
  copy.offsets_.assign(offsets.begin(), offsets.end());
  return copy;
}

Skeleton Skeleton::with_end_sites(std::span<const std::optional<Vec3>> end_sites) const {
  Skeleton copy = *this;
  copy.end_sites_.assign(end_sites.begin(), end_sites.end());
  return copy;
}

Result<Skeleton> build_skeleton(const SkeletonDesc& desc) {
  const auto fail = [](std::string msg, const std::string& joint) {
    ErrorContext ctx;
    ctx.joint = joint;
    return Status(ErrorCode::kBadStructure, std::move(msg), std::move(ctx));
  };
  if (desc.joints.empty()) return fail("skeleton has no joints", "");

  std::unordered_map<std::string, JointIndex> index_of;
  index_of.reserve(desc.joints.size());
  for (size_t j = 0; j < desc.joints.size(); ++j) {
    const JointDesc& jd = desc.joints[j];
    if (jd.name.empty()) return fail("joint " + std::to_string(j) + " has an empty name", "");
    if (!index_of.emplace(jd.name, static_cast<JointIndex>(j)).second)
      return fail("duplicate joint name", jd.name);
  }

  Skeleton s;
  s.name_ = desc.name;
  s.up_axis_ = desc.up_axis;
  const size_t n = desc.joints.size();
  s.names_.reserve(n);
  s.parents_.reserve(n);
  for (size_t j = 0; j < n; ++j) {
    const JointDesc& jd = desc.joints[j];
    JointIndex parent = kNoParent;
    if (jd.parent.empty()) {
      if (j != 0) return fail("a second root (only joint 0 may have no parent)", jd.name);
    } else {
      auto it = index_of.find(jd.parent);
      if (it == index_of.end()) return fail("parent \"" + jd.parent + "\" does not exist", jd.name);
      parent = it->second;
      if (parent == static_cast<JointIndex>(j)) return fail("joint is its own parent (cycle)", jd.name);
      if (parent > static_cast<JointIndex>(j)) {
        // Walk up from the parent: reaching j again means a cycle, otherwise it is order.
        JointIndex k = parent;
        for (size_t steps = 0; k != kNoParent && steps <= n; ++steps) {
          if (k == static_cast<JointIndex>(j))
            return fail("cycle in the parent chain through \"" + jd.parent + "\"", jd.name);
          const std::string& pk = desc.joints[static_cast<size_t>(k)].parent;
          if (pk.empty()) break;
          auto pit = index_of.find(pk);
          if (pit == index_of.end()) break;
          k = pit->second;
        }
        return fail("parent \"" + jd.parent + "\" is listed after its child (parents must come first)",
                    jd.name);
      }
    }
    if (j == 0 && parent != kNoParent) return fail("joint 0 must be the root (no parent)", jd.name);
    if (!jd.offset.allFinite()) return fail("offset is not finite", jd.name);
    if (jd.end_site && !jd.end_site->allFinite()) return fail("end site offset is not finite", jd.name);
    s.names_.push_back(jd.name);
    s.parents_.push_back(parent);
    s.offsets_.push_back(jd.offset);
    s.end_sites_.push_back(jd.end_site);
  }

  // Children in CSR form, in index order.
  std::vector<size_t> counts(n, 0);
  for (size_t j = 1; j < n; ++j) ++counts[static_cast<size_t>(s.parents_[j])];
  s.child_begin_.assign(n + 1, 0);
  for (size_t j = 0; j < n; ++j) s.child_begin_[j + 1] = s.child_begin_[j] + counts[j];
  s.child_list_.resize(n > 0 ? n - 1 : 0);
  std::vector<size_t> fill(s.child_begin_.begin(), s.child_begin_.end() - 1);
  for (size_t j = 1; j < n; ++j) s.child_list_[fill[static_cast<size_t>(s.parents_[j])]++] = static_cast<JointIndex>(j);
  return s;
}

}  // namespace motionmill
