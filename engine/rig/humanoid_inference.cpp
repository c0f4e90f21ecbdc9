#include "engine/rig/humanoid_inference.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <functional>
#include <initializer_list>
#include <string>
#include <utility>
#include <vector>

#include "engine/skeleton/measure.h"

namespace motionmill {

namespace {

bool is_separator(char c) { return std::isalnum(static_cast<unsigned char>(c)) == 0; }
bool is_upper(char c) { return std::isupper(static_cast<unsigned char>(c)) != 0; }
bool is_lower(char c) { return std::islower(static_cast<unsigned char>(c)) != 0; }
char to_lower(char c) { return static_cast<char>(std::tolower(static_cast<unsigned char>(c))); }

std::string_view without_namespace(std::string_view name) {
  const size_t cut = name.find_last_of(":|");
  return cut == std::string_view::npos ? name : name.substr(cut + 1);
}

struct SideMarker {
  BodySide side;
  size_t begin, end;  // [begin, end) in the name without namespace
};

// Body parts that a one-letter side may run into in lower case ("lfemur", "rhipjoint"),
// the ASF naming; a plain word starting with l or r ("lowerback", "radius") is not sided.
constexpr std::string_view kSidedParts[] = {
    "hip",      "femur",   "thigh", "upleg",   "knee",   "tibia",  "shin",
    "calf",     "foot",    "ankle", "toe",     "ball",   "clav",   "collar",
    "shoulder", "humerus", "arm",   "forearm", "elbow",  "radius", "wrist",
    "hand",     "finger",  "thumb", "index",   "middle", "ring",   "pinky"};

bool starts_with_sided_part(std::string_view lowered_rest) {
  return std::any_of(std::begin(kSidedParts), std::end(kSidedParts),
                     [&](std::string_view p) { return lowered_rest.starts_with(p); });
}

std::vector<SideMarker> side_markers(std::string_view n) {
  std::vector<SideMarker> out;
  std::string lowered(n);
  std::transform(lowered.begin(), lowered.end(), lowered.begin(), to_lower);
  for (const auto& [word, side] :
       {std::pair<std::string_view, BodySide>{"left", BodySide::kLeft},
        std::pair<std::string_view, BodySide>{"right", BodySide::kRight}}) {
    for (size_t at = lowered.find(word); at != std::string::npos; at = lowered.find(word, at + 1))
      out.push_back({side, at, at + word.size()});
  }
  // A capital L/R closing a word in camel case: "ThighL", "HandR".
  if (n.size() >= 3 && (n.back() == 'L' || n.back() == 'R') && is_lower(n[n.size() - 2]))
    out.push_back({n.back() == 'L' ? BodySide::kLeft : BodySide::kRight, n.size() - 1, n.size()});
  for (size_t i = 0; i < n.size(); ++i) {
    const char c = to_lower(n[i]);
    if ((c != 'l' && c != 'r') || (i > 0 && !is_separator(n[i - 1]))) continue;
    const BodySide side = c == 'l' ? BodySide::kLeft : BodySide::kRight;
    const bool token = i + 1 == n.size() || is_separator(n[i + 1]);  // "L_Knee", "thigh_l"
    const bool prefix =
        i + 2 < n.size() && is_upper(n[i + 1]) && is_lower(n[i + 2]);  // "lShin", "RHipJoint"
    const bool run_in =
        starts_with_sided_part(std::string_view(lowered).substr(i + 1));  // "lfemur"
    if (token || prefix || run_in) out.push_back({side, i, i + 1});
  }
  return out;
}

bool contains_any(const std::string& part, std::initializer_list<std::string_view> words) {
  return std::any_of(words.begin(), words.end(),
                     [&](std::string_view w) { return part.find(w) != std::string::npos; });
}

bool is_upper_leg(const std::string& part) {
  return contains_any(part, {"upleg", "upperleg", "thigh", "femur"});
}

using PartTest = std::function<bool(const std::string&)>;

// A limb or the head: joints from a branch's first joint down its longest chain, without
// the tip joints some exporters add (Mixamo's *_End, Biped's *Nub).
struct Chain {
  std::vector<JointIndex> joints;
  std::vector<std::string> parts;  // part_of_name of each

  // The first joint in [from, to) whose part passes, or -1.
  int find(int from, int to, const PartTest& test) const {
    for (int i = std::max(from, 0); i < std::min(to, size()); ++i)
      if (test(parts[static_cast<size_t>(i)])) return i;
    return -1;
  }
  // The last such joint, or -1.
  int find_last(int from, int to, const PartTest& test) const {
    for (int i = std::min(to, size()) - 1; i >= std::max(from, 0); --i)
      if (test(parts[static_cast<size_t>(i)])) return i;
    return -1;
  }
  int size() const { return static_cast<int>(joints.size()); }
};

class HumanoidNamer {
 public:
  explicit HumanoidNamer(const Skeleton& s)
      : s_(s), chains_(longest_chains(s)), sizes_(subtree_sizes(s)) {}

  std::optional<Rig> name() {
    const JointIndex pelvis = pelvis_joint(s_);
    const std::optional<std::array<JointIndex, 2>> legs = leg_branches(s_);
    if (!legs) return std::nullopt;
    add("Hips", pelvis);
    if (!name_sides(*legs,
                    [this](const Chain& c, const std::string& side) { return name_leg(c, side); }))
      return std::nullopt;
    JointIndex spine_root = kNoParent;
    for (const JointIndex c : s_.children(pelvis))
      if (c != (*legs)[0] && c != (*legs)[1] &&
          (spine_root == kNoParent || size(c) > size(spine_root)))
        spine_root = c;
    if (spine_root == kNoParent || !name_trunk(spine_root)) return std::nullopt;
    return std::move(rig_);
  }

 private:
  int size(JointIndex j) const { return sizes_[static_cast<size_t>(j)]; }
  void add(const char* key, JointIndex j) { rig_.map.emplace_back(key, s_.joint_name(j)); }
  void add(const std::string& key, const Chain& c, int i) {
    rig_.map.emplace_back(key, s_.joint_name(c.joints[static_cast<size_t>(i)]));
  }

  bool is_tip(JointIndex j) const {
    return s_.children(j).empty() &&
           contains_any(part_of_name(s_.joint_name(j)), {"end", "nub", "site"});
  }

  Chain chain_from(JointIndex start) const {
    Chain c;
    for (JointIndex j = start; j != kNoParent; j = longest_child(s_, chains_, j))
      c.joints.push_back(j);
    while (!c.joints.empty() && is_tip(c.joints.back())) c.joints.pop_back();
    for (const JointIndex j : c.joints) c.parts.push_back(part_of_name(s_.joint_name(j)));
    return c;
  }

  // The side of a branch: that of the first joint down its longest chain that marks one,
  // among its first 16 (a limb names its side at once; a long unnamed chain is no limb, and
  // walking it whole from every joint of a long spine would cost joints^2).
  BodySide branch_side(JointIndex start) const {
    int steps = 0;
    for (JointIndex j = start; j != kNoParent && steps < 16;
         j = longest_child(s_, chains_, j), ++steps)
      if (const BodySide side = side_of_name(s_.joint_name(j)); side != BodySide::kNone)
        return side;
    return BodySide::kNone;
  }

  // Names a left and a right branch with `name_limb`; false unless they are one of each.
  bool name_sides(const std::array<JointIndex, 2>& branches,
                  const std::function<bool(const Chain&, const std::string&)>& name_limb) {
    const BodySide a = branch_side(branches[0]), b = branch_side(branches[1]);
    if (a == BodySide::kNone || b == BodySide::kNone || a == b) return false;
    for (size_t i = 0; i < 2; ++i) {
      const bool left = (i == 0 ? a : b) == BodySide::kLeft;
      if (!name_limb(chain_from(branches[i]), left ? "Left" : "Right")) return false;
    }
    return true;
  }

  bool name_leg(const Chain& c, const std::string& side) {
    const int n = c.size();
    int lower = c.find(0, n, [](const std::string& p) {
      return contains_any(p, {"lowerleg", "loleg", "knee", "shin", "calf", "tibia"});
    });
    if (lower < 0)
      lower = c.find(0, n,
                     [](const std::string& p) { return p.ends_with("leg") && !is_upper_leg(p); });
    if (lower < 1) return false;
    int upper = c.find(0, lower, is_upper_leg);
    if (upper < 0)
      // The last "hip" above the knee: CMU's LHipJoint (the pelvis bone) comes before LeftHip.
      upper = c.find_last(0, lower, [](const std::string& p) { return contains_any(p, {"hip"}); });
    if (upper < 0) upper = lower - 1;
    const int foot = c.find(lower + 1, n, [](const std::string& p) {
      return contains_any(p, {"foot", "ankle"});
    });
    if (foot < 0) return false;
    int toes = c.find(foot + 1, n, [](const std::string& p) {
      return contains_any(p, {"toe", "ball"});
    });
    if (toes < 0 && foot + 1 < n) toes = foot + 1;
    add(side + "UpperLeg", c, upper);
    add(side + "LowerLeg", c, lower);
    add(side + "Foot", c, foot);
    if (toes >= 0) add(side + "Toes", c, toes);
    return true;
  }

  bool name_arm(const Chain& c, const std::string& side) {
    const int n = c.size();
    const int hand = c.find(0, n, [](const std::string& p) {
      return contains_any(p, {"hand", "wrist"});
    });
    if (hand < 2) return false;
    int lower = c.find(0, hand, [](const std::string& p) {
      return contains_any(p, {"forearm", "lowerarm", "loarm", "elbow", "radius", "ulna"});
    });
    if (lower < 0) lower = hand - 1;
    int upper = c.find(0, lower, [](const std::string& p) {
      return contains_any(p, {"upperarm", "uparm", "humerus", "shldr"}) ||
             (p.ends_with("arm") && !contains_any(p, {"forearm", "lowerarm", "loarm"}));
    });
    if (upper < 0) upper = lower - 1;
    if (upper < 0) return false;
    int shoulder = c.find(0, upper, [](const std::string& p) {
      return contains_any(p, {"clavicle", "collar", "clav", "shoulder"});
    });
    if (shoulder < 0) shoulder = upper - 1;
    if (shoulder >= 0) add(side + "Shoulder", c, shoulder);
    add(side + "UpperArm", c, upper);
    add(side + "LowerArm", c, lower);
    add(side + "Hand", c, hand);
    return true;
  }

  // Up the spine to the joint with a left and a right branch (the arms), then the head.
  bool name_trunk(JointIndex spine_root) {
    std::vector<JointIndex> spine;
    std::array<JointIndex, 2> arms{kNoParent, kNoParent};
    for (JointIndex j = spine_root; j != kNoParent;) {
      spine.push_back(j);
      JointIndex left = kNoParent, right = kNoParent, next = kNoParent;
      const bool branches = s_.children(j).size() >= 2;  // arms need a joint with two children
      for (const JointIndex c : s_.children(j)) {
        // A side branch of three joints or more: an arm, not a helper beside the chest.
        const BodySide side = branches && size(c) >= 3 ? branch_side(c) : BodySide::kNone;
        JointIndex& slot = side == BodySide::kLeft ? left : right;
        if (side != BodySide::kNone && (slot == kNoParent || size(c) > size(slot))) slot = c;
        if (next == kNoParent || size(c) > size(next)) next = c;
      }
      if (left != kNoParent && right != kNoParent) {
        arms = {left, right};
        break;
      }
      j = next;
    }
    if (arms[0] == kNoParent) return false;
    const JointIndex arms_joint = spine.back();
    JointIndex head_branch = kNoParent;
    for (const JointIndex c : s_.children(arms_joint))
      if (c != arms[0] && c != arms[1] && (head_branch == kNoParent || size(c) > size(head_branch)))
        head_branch = c;
    if (head_branch == kNoParent) return false;
    const Chain head_chain = chain_from(head_branch);
    if (head_chain.size() == 0) return false;

    // The arms' joint tops the spine keys even when named a neck (Biped hangs the clavicles
    // on "Bip01 Neck"): as a Neck it crossed the mapping with any rig whose clavicles hang
    // on the chest (their Neck is not above their clavicles).
    const int k = static_cast<int>(spine.size()) - 1;
    if (k >= 0) add("Spine", spine[0]);
    if (k >= 1) add("Chest", spine[1]);
    if (k >= 2) add("UpperChest", spine[static_cast<size_t>(k)]);
    int head = head_chain.find(0, head_chain.size(),
                               [](const std::string& p) { return contains_any(p, {"head"}); });
    if (head < 0) head = head_chain.size() - 1;
    if (head >= 1) add("Neck", head_chain.joints[0]);
    add("Head", head_chain, head);
    return name_sides(
        arms, [this](const Chain& c, const std::string& side) { return name_arm(c, side); });
  }

  const Skeleton& s_;
  const std::vector<double> chains_;
  const std::vector<int> sizes_;
  Rig rig_{"humanoid", s_.up_axis(), "", {}};
};

}  // namespace

BodySide side_of_name(std::string_view name) {
  BodySide out = BodySide::kNone;
  for (const SideMarker& m : side_markers(without_namespace(name))) {
    if (out != BodySide::kNone && out != m.side) return BodySide::kNone;
    out = m.side;
  }
  return out;
}

std::string part_of_name(std::string_view name) {
  const std::string_view n = without_namespace(name);
  std::vector<char> keep(n.size(), 1);
  for (const SideMarker& m : side_markers(n))
    for (size_t i = m.begin; i < m.end; ++i) keep[i] = 0;
  std::string out;
  for (size_t i = 0; i < n.size(); ++i)
    if (keep[i] && !is_separator(n[i])) out.push_back(to_lower(n[i]));
  return out;
}

std::optional<Rig> infer_humanoid_rig(const Skeleton& skeleton) {
  if (skeleton.num_joints() < 8) return std::nullopt;
  return HumanoidNamer(skeleton).name();
}

}  // namespace motionmill
