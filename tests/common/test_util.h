#pragma once
// Shared test helpers: random skeletons and motions with printed seeds, sign-aware
// quaternion comparison, paths to test data.

#include <gtest/gtest.h>

#include <random>
#include <string>

#include "engine/motion/motion.h"
#include "engine/skeleton/skeleton.h"

namespace motionmill::test {

// tests/data/<relative>.
std::string data_path(const std::string& relative);
// <repo>/<relative>.
std::string source_path(const std::string& relative);

Quat random_quat(std::mt19937_64& rng);
Vec3 random_vec(std::mt19937_64& rng, double scale = 1.0);

// A random tree of `num_joints` joints (parent < child), offsets up to 0.5 long.
Skeleton make_random_skeleton(std::uint64_t seed, int num_joints);
// Random rotations and root translations; with `translated` joint 1 also gets
// per-frame local translations.
Motion make_random_motion(const Skeleton& skeleton, std::uint64_t seed, long long num_frames,
                          bool translated = false);

// Sign-aware: q and -q are equal. Reports the angle between them in the failure.
::testing::AssertionResult quat_near(const Quat& a, const Quat& b, double tol_rad);

}  // namespace motionmill::test
