#include "engine/skeleton/parent_first_order.h"

#include <functional>
#include <queue>
#include <unordered_map>

namespace motionmill {

namespace {

Status bad(std::string msg, const std::string& joint) {
  ErrorContext ctx;
  ctx.joint = joint;
  return Status(ErrorCode::kBadStructure, std::move(msg), std::move(ctx));
}

}  // namespace

Result<std::vector<size_t>> parent_first_order(const SkeletonDesc& desc) {
  const size_t n = desc.joints.size();
  if (n == 0) return bad("skeleton has no joints", "");
  std::unordered_map<std::string, size_t> index_of;
  index_of.reserve(n);
  for (size_t j = 0; j < n; ++j) index_of.emplace(desc.joints[j].name, j);  // first of a duplicate

  std::vector<std::vector<size_t>> children(n);
  size_t root = n;
  for (size_t j = 0; j < n; ++j) {
    const JointDesc& jd = desc.joints[j];
    if (jd.parent.empty()) {
      if (root != n)
        return bad("a second root (joints \"" + desc.joints[root].name + "\" and \"" + jd.name + "\" have no parent)",
                   jd.name);
      root = j;
      continue;
    }
    const auto it = index_of.find(jd.parent);
    if (it == index_of.end()) return bad("parent \"" + jd.parent + "\" does not exist", jd.name);
    children[it->second].push_back(j);
  }
  if (root == n) return bad("no root (every joint names a parent)", desc.joints[0].name);

  std::vector<size_t> order;
  order.reserve(n);
  std::priority_queue<size_t, std::vector<size_t>, std::greater<>> ready;
  ready.push(root);
  while (!ready.empty()) {
    const size_t j = ready.top();
    ready.pop();
    order.push_back(j);
    for (size_t c : children[j]) ready.push(c);
  }
  if (order.size() != n) {
    std::vector<char> placed(n, 0);
    for (size_t j : order) placed[j] = 1;
    for (size_t j = 0; j < n; ++j)
      if (!placed[j]) return bad("joint is on a parent cycle (not below the root)", desc.joints[j].name);
  }
  return order;
}

SkeletonDesc reordered(const SkeletonDesc& desc, const std::vector<size_t>& order) {
  SkeletonDesc out;
  out.name = desc.name;
  out.up_axis = desc.up_axis;
  out.joints.reserve(order.size());
  for (size_t j : order) out.joints.push_back(desc.joints[j]);
  return out;
}

}  // namespace motionmill
