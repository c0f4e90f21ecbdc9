#include "tests/common/test_util.h"

#include "engine/math/so3.h"

namespace motionmill::test {

std::string data_path(const std::string& relative) {
  return std::string(MOTIONMILL_TEST_DATA_DIR) + "/" + relative;
}
std::string source_path(const std::string& relative) {
  return std::string(MOTIONMILL_SOURCE_DIR) + "/" + relative;
}

Quat random_quat(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Quat q(n(rng), n(rng), n(rng), n(rng));
  q.normalize();
  return q;
}

Vec3 random_vec(std::mt19937_64& rng, double scale) {
  std::uniform_real_distribution<double> u(-scale, scale);
  return Vec3(u(rng), u(rng), u(rng));
}

Skeleton make_random_skeleton(std::uint64_t seed, int num_joints) {
  std::mt19937_64 rng(seed);
  SkeletonDesc desc;
  desc.name = "random" + std::to_string(seed);
  for (int j = 0; j < num_joints; ++j) {
    JointDesc jd;
    jd.name = "j" + std::to_string(j);
    if (j > 0) {
      std::uniform_int_distribution<int> pick(0, j - 1);
      jd.parent = "j" + std::to_string(pick(rng));
    }
    jd.offset = random_vec(rng, 0.5);
    desc.joints.push_back(jd);
  }
  Result<Skeleton> s = build_skeleton(desc);
  EXPECT_TRUE(s.ok()) << s.status().to_string();
  return std::move(s).value();
}

Motion make_random_motion(const Skeleton& skeleton, std::uint64_t seed, long long num_frames,
                          bool translated) {
  std::mt19937_64 rng(seed);
  Motion m = make_rest_motion(skeleton, num_frames, 30.0);
  for (auto& q : m.local_rotations) q = random_quat(rng);
  for (auto& t : m.root_translations) t = random_vec(rng, 2.0);
  if (translated && skeleton.num_joints() > 1) {
    const auto j = static_cast<size_t>(skeleton.num_joints());
    m.translation_animated.assign(j, 0);
    m.translation_animated[1] = 1;
    m.joint_translations.resize(static_cast<size_t>(num_frames) * j);
    for (long long f = 0; f < num_frames; ++f) {
      for (size_t k = 0; k < j; ++k) {
        m.joint_translations[static_cast<size_t>(f) * j + k] =
            k == 1 ? random_vec(rng, 1.0) : skeleton.offset(static_cast<JointIndex>(k));
      }
    }
  }
  return m;
}

::testing::AssertionResult quat_near(const Quat& a, const Quat& b, double tol_rad) {
  const double angle = angle_between(a, b);
  if (angle <= tol_rad) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "rotations differ by " << angle << " rad (tol " << tol_rad
                                       << "): (" << a.w() << ", " << a.x() << ", " << a.y() << ", "
                                       << a.z() << ") vs (" << b.w() << ", " << b.x() << ", " << b.y()
                                       << ", " << b.z() << ")";
}

}  // namespace motionmill::test
