#pragma once
// Fixtures for the archive tests: a scratch directory per test, a skeleton with end
// sites, and a clip that fills every part of the schema.

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <string>

#include "io/hdf5/archive_types.h"
#include "tests/common/test_util.h"

namespace motionmill::io::test {

// A fresh directory under the system temp dir, removed when the object goes away.
class ScratchDir {
 public:
  ScratchDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = std::filesystem::temp_directory_path() /
           ("motionmill_hdf5_" + std::string(info->test_suite_name()) + "_" + info->name() + "_" +
            std::to_string(::getpid()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  ~ScratchDir() {
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }

 private:
  std::filesystem::path dir_;
};

// 7 joints, random tree; joints without children get an end site.
inline Skeleton make_archive_skeleton(std::uint64_t seed = 11, int num_joints = 7) {
  const Skeleton base = motionmill::test::make_random_skeleton(seed, num_joints);
  SkeletonDesc desc = base.to_desc();
  desc.name = "target";
  desc.up_axis = Axis::kZ;
  for (JointDesc& joint : desc.joints) joint.end_site.reset();
  for (const JointIndex leaf : base.leaves()) {
    desc.joints[static_cast<size_t>(leaf)].end_site = Vec3(0.1 * leaf, -0.25, 0.5 + leaf);
  }
  Result<Skeleton> s = build_skeleton(desc);
  EXPECT_TRUE(s.ok()) << s.status().to_string();
  return std::move(s).value();
}

// A clip that uses every part of the schema: joint translations, positions, metrics
// attrs and series, two constraints with extra attrs and a residual series.
inline ClipRecord make_full_clip(const std::string& name, const Skeleton& skeleton, std::uint64_t seed,
                                 long long frames = 37) {
  ClipRecord clip;
  clip.name = name;
  clip.source = "clips/" + name + ".bvh";
  clip.source_sha256 = std::string(64, 'a');
  clip.skeleton = "target";
  clip.length_unit = "cm";
  clip.up_axis = "z";
  clip.motion = motionmill::test::make_random_motion(skeleton, seed, frames, /*translated=*/true);
  clip.motion.fps = 120.0;
  std::mt19937_64 rng(seed + 1);
  clip.positions.resize(static_cast<size_t>(frames * skeleton.num_joints()));
  for (Vec3& p : clip.positions) p = motionmill::test::random_vec(rng, 3.0);
  clip.metrics = {{"bone_length_error_max", 1.5e-7}, {"foot_skate", 0.25}};
  std::vector<float> jitter(static_cast<size_t>(frames));
  for (size_t i = 0; i < jitter.size(); ++i) jitter[i] = 0.001f * static_cast<float>(i) + 0.3f;
  clip.metric_series = {{"jitter", jitter}};
  ConstraintRecord touch;
  touch.type = "touch";
  touch.joints = {"j3", "j5"};
  touch.first = 4;
  touch.last = 9;
  touch.weight = 1000.0;
  touch.attrs = {{"distance", 0.05}};
  touch.series = {{"residual", {0.5f, 0.25f, 0.125f, 0.0625f, 0.03125f, 0.015625f}}};
  ConstraintRecord plant;
  plant.type = "plant";
  plant.joints = {"j6"};
  plant.first = 0;
  plant.last = frames - 1;
  plant.weight = 10.0;
  clip.constraints = {touch, plant};
  return clip;
}

}  // namespace motionmill::io::test
