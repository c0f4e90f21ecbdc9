#pragma once
// Synthetic humanoids for retargeting tests: a 21-joint T-pose body with canonical (Unity
// humanoid) names, Y-up, facing +Z, left = +X, metres, feet on y = 0; random motions on it;
// and access to the real BVH fixtures (tests/data/bvh, or $MOTIONMILL_BVH_DIR).

#include <cstdlib>
#include <filesystem>
#include <random>
#include <span>
#include <string>
#include <vector>

#include "engine/kinematics/fk.h"
#include "engine/math/so3.h"
#include "engine/motion/motion.h"
#include "engine/skeleton/measure.h"
#include "engine/skeleton/skeleton.h"
#include "tests/common/test_util.h"

namespace motionmill::test {

// Hips at 0.93 m; the lowest rest point (toe end sites) at 0. With `static_root` a joint
// "Root" at the origin sits above Hips (whose offset is then its rest position), as in
// datasets that carry the body's translation on the Hips.
inline SkeletonDesc humanoid_desc(bool static_root = false) {
  SkeletonDesc d;
  d.name = static_root ? "humanoid_static_root" : "humanoid";
  d.up_axis = Axis::kY;
  const auto add = [&d](const std::string& name, const std::string& parent, Vec3 offset,
                        std::optional<Vec3> end_site = std::nullopt) {
    d.joints.push_back(JointDesc{name, parent, offset, end_site});
  };
  if (static_root) add("Root", "", Vec3::Zero());
  add("Hips", static_root ? "Root" : "", Vec3(0, 0.93, 0));
  add("Spine", "Hips", Vec3(0, 0.10, -0.01));
  add("Chest", "Spine", Vec3(0, 0.15, 0.01));
  add("Neck", "Chest", Vec3(0, 0.20, 0));
  add("Head", "Neck", Vec3(0, 0.10, 0.02), Vec3(0, 0.15, 0));
  for (const double side : {1.0, -1.0}) {
    const std::string s = side > 0 ? "Left" : "Right";
    add(s + "Shoulder", "Chest", Vec3(side * 0.05, 0.17, 0));
    add(s + "UpperArm", s + "Shoulder", Vec3(side * 0.12, 0, 0));
    add(s + "LowerArm", s + "UpperArm", Vec3(side * 0.28, 0, 0));
    add(s + "Hand", s + "LowerArm", Vec3(side * 0.25, 0, 0), Vec3(side * 0.08, 0, 0));
  }
  for (const double side : {1.0, -1.0}) {
    const std::string s = side > 0 ? "Left" : "Right";
    add(s + "UpperLeg", "Hips", Vec3(side * 0.09, -0.05, 0));
    add(s + "LowerLeg", s + "UpperLeg", Vec3(0, -0.42, 0.01));
    add(s + "Foot", s + "LowerLeg", Vec3(0, -0.40, -0.01));
    add(s + "Toes", s + "Foot", Vec3(0, -0.06, 0.12), Vec3(0, 0, 0.05));
  }
  return d;
}

inline Skeleton build_or_die(const SkeletonDesc& desc) {
  Result<Skeleton> s = build_skeleton(desc);
  EXPECT_TRUE(s.ok()) << s.status().to_string();
  return std::move(s).value();
}

inline Skeleton make_humanoid(bool static_root = false) { return build_or_die(humanoid_desc(static_root)); }

// Random joint rotations (up to ~100 degrees) and a random root path around the rest
// height. With a static root (joint 0 named "Root"), the root stays at its offset and the
// Hips get per-frame translations instead.
inline Motion make_humanoid_motion(const Skeleton& skeleton, std::uint64_t seed, long long num_frames) {
  std::mt19937_64 rng(seed);
  Motion m = make_rest_motion(skeleton, num_frames, 30.0);
  for (Quat& q : m.local_rotations) q = canonical(so3_exp(random_vec(rng, 1.0)));
  const bool static_root = skeleton.joint_name(0) == "Root";
  const auto j = static_cast<size_t>(skeleton.num_joints());
  if (static_root) {
    m.translation_animated.assign(j, 0);
    m.translation_animated[1] = 1;
    m.joint_translations.resize(static_cast<size_t>(num_frames) * j);
  }
  for (long long f = 0; f < num_frames; ++f) {
    const Vec3 t = skeleton.offset(static_root ? 1 : 0) + random_vec(rng, 0.3) + Vec3(0, 0, 0.02 * double(f));
    if (!static_root) {
      m.root_translations[static_cast<size_t>(f)] = t;
      continue;
    }
    for (size_t k = 0; k < j; ++k)
      m.joint_translations[static_cast<size_t>(f) * j + k] = k == 1 ? t : skeleton.offset(static_cast<JointIndex>(k));
  }
  return m;
}

// Joint positions of a whole motion, frame-major.
inline std::vector<Vec3> positions_of(const Skeleton& s, const Motion& m) {
  const Poses p = compute_poses(s, m);
  return {p.positions.begin(), p.positions.end()};
}

// Largest distance between two position sets of one size.
inline double max_distance(std::span<const Vec3> a, std::span<const Vec3> b) {
  EXPECT_EQ(a.size(), b.size());
  double worst = 0.0;
  for (size_t i = 0; i < std::min(a.size(), b.size()); ++i) worst = std::max(worst, (a[i] - b[i]).norm());
  return worst;
}

// Directory of the real BVH fixtures, "" when absent.
inline std::string bvh_fixture_dir() {
  if (const char* env = std::getenv("MOTIONMILL_BVH_DIR"); env != nullptr && *env != '\0') return env;
  const std::string dir = data_path("bvh");
  return std::filesystem::is_directory(dir) ? dir : std::string();
}

// Every fixture except the malformed one, sorted.
inline std::vector<std::string> bvh_fixture_files() {
  std::vector<std::string> out;
  const std::string dir = bvh_fixture_dir();
  if (dir.empty()) return out;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if (e.path().extension() == ".bvh" && name.rfind("MALFORMED", 0) != 0) out.push_back(e.path().string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace motionmill::test
