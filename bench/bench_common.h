#pragma once
// Shared fixtures for the micro-benchmarks: deterministic random skeletons and motions.

#include <random>
#include <string>

#include "engine/motion/motion.h"
#include "engine/skeleton/skeleton.h"

namespace motionmill::bench {

inline Skeleton random_skeleton(int num_joints, std::uint64_t seed = 1) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  SkeletonDesc desc;
  for (int j = 0; j < num_joints; ++j) {
    JointDesc jd;
    jd.name = "j" + std::to_string(j);
    if (j > 0) jd.parent = "j" + std::to_string(std::uniform_int_distribution<int>(0, j - 1)(rng));
    jd.offset = Vec3(u(rng), u(rng), u(rng));
    desc.joints.push_back(jd);
  }
  return std::move(build_skeleton(desc)).value();
}

inline Motion random_motion(const Skeleton& s, long long frames, std::uint64_t seed = 2) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0, 1);
  Motion m = make_rest_motion(s, frames, 30);
  for (Quat& q : m.local_rotations) q = Quat(n(rng), n(rng), n(rng), n(rng)).normalized();
  for (Vec3& t : m.root_translations) t = Vec3(n(rng), n(rng), n(rng));
  return m;
}

}  // namespace motionmill::bench
