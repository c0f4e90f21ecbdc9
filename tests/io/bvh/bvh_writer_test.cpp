#include "io/bvh/bvh_writer.h"

#include <gtest/gtest.h>

#include <charconv>
#include <filesystem>
#include <random>

#include "engine/kinematics/fk.h"
#include "engine/skeleton/measure.h"
#include "io/bvh/bvh_reader.h"
#include "io/common/text_file.h"
#include "tests/common/test_util.h"

namespace motionmill::io {
namespace {

const char* const kAllFixtures[] = {
    "cmu_12_01_walk_cgspeed.bvh",
    "cmu_14_14_jumpingjacks_120fps_adcmu.bvh",
    "cmu_14_14_jumpingjacks_30fps_adcmu.bvh",
    "nonstd_cmu_asf_bassai_6116f_worldpos_noendsite.bvh",
    "meta27_walk_clap.bvh",
    "meta27_running.bvh",
    "meta27_jumping_fair1.bvh",
    "rokoko60_jesse_dance_yxz_100fps.bvh",
    "sst20_walk_circle_padded_names.bvh",
    "sst20_query_5_1_3_root_offset_exp3.bvh",
    "edge_pybvh_test1_xzy_mixed_orders.bvh",
    "edge_pybvh_test2_crlf_yxz_space_indent.bvh",
    "edge_pybvh_test3_crlf_60j_fingers_mixed.bvh",
    "edge_pybvh_standard_skeleton_1frame.bvh",
    "edge_pybvh_rotation_first_root.bvh",
    "edge_pybvh_full_precision_frame_time.bvh",
    "edge_bvhanim_test_simple_2joints.bvh",
    "MALFORMED_assimp_Boxing_Toes_frames_off_by_one.bvh",
    "meta27_rom_5yr_old_5130f_long.bvh",
    "synthetic_static_root_cmu_12_01_walk.bvh",
};

// Largest distance between the two motions' joint positions, joints matched by name.
double max_position_error(const Skeleton& sa, const Motion& ma, const Skeleton& sb, const Motion& mb,
                          std::string* out_worst = nullptr) {
  EXPECT_EQ(ma.num_frames(), mb.num_frames());
  const Poses pa = compute_poses(sa, ma);
  const Poses pb = compute_poses(sb, mb);
  double worst = 0;
  for (JointIndex j = 0; j < sa.num_joints(); ++j) {
    const std::optional<JointIndex> k = sb.find(sa.joint_name(j));
    EXPECT_TRUE(k.has_value()) << sa.joint_name(j);
    if (!k) continue;
    for (long long f = 0; f < std::min(ma.num_frames(), mb.num_frames()); ++f) {
      const double e = (pa.position(f, j) - pb.position(f, *k)).norm();
      if (e > worst) {
        worst = e;
        if (out_worst) *out_worst = sa.joint_name(j) + " frame " + std::to_string(f);
      }
    }
  }
  return worst;
}

struct Variant {
  const char* name;
  BvhWriteOptions options;
};

std::vector<Variant> variants() {
  Variant as_read{"as_read", {}};
  Variant zyx{"zyx", {}};
  zyx.options.rotation_order = EulerOrder::kZYX;
  Variant all_pos{"positions_on_all_joints", {}};
  all_pos.options.positions_on_all_joints = true;
  return {as_read, zyx, all_pos};
}

class BvhRoundTrip : public ::testing::TestWithParam<const char*> {};

TEST_P(BvhRoundTrip, ReadFormatParseKeepsEveryJointPosition) {
  const std::string path = test::data_path(std::string("bvh/") + GetParam());
  Result<BvhData> first = read_bvh(path);
  ASSERT_TRUE(first.ok()) << first.status().to_string();
  const BvhData& a = *first;
  const double height = skeleton_height(a.skeleton);
  ASSERT_GT(height, 0);
  for (const Variant& v : variants()) {
    SCOPED_TRACE(v.name);
    const std::string text = format_bvh(a.skeleton, a.motion, a.channels, v.options);
    ASSERT_FALSE(text.empty());
    Result<BvhData> second = parse_bvh(text, "roundtrip.bvh");
    ASSERT_TRUE(second.ok()) << second.status().to_string();
    const BvhData& b = *second;
    EXPECT_TRUE(b.warnings.empty());
    ASSERT_EQ(b.skeleton.num_joints(), a.skeleton.num_joints());
    EXPECT_EQ(b.motion.num_frames(), a.motion.num_frames());
    EXPECT_EQ(b.frame_time, a.frame_time);  // exactly
    EXPECT_EQ(b.motion.fps, a.motion.fps);
    std::string worst;
    const double err = max_position_error(a.skeleton, a.motion, b.skeleton, b.motion, &worst);
    EXPECT_LE(err, 1e-6 * height) << "worst: " << worst << " (height " << height << ")";
    for (JointIndex j = 0; j < a.skeleton.num_joints(); ++j) {
      const auto ju = static_cast<size_t>(j);
      EXPECT_EQ(b.skeleton.joint_name(j), a.skeleton.joint_name(j));  // read files are depth-first
      EXPECT_EQ(b.skeleton.end_site(j), a.skeleton.end_site(j)) << a.skeleton.joint_name(j);
      // Joints with position channels carry OFFSET 0 0 0 (Blender- and three.js-style
      // readers agree); the others keep their OFFSET exactly.
      if (b.channels[ju].has_position()) {
        EXPECT_EQ(b.skeleton.offset(j), Vec3::Zero()) << a.skeleton.joint_name(j);
      } else {
        EXPECT_EQ(b.skeleton.offset(j), a.skeleton.offset(j)) << a.skeleton.joint_name(j);
      }
      if (v.options.rotation_order) {
        EXPECT_EQ(b.channels[ju].rotation_order, *v.options.rotation_order);
      } else if (a.channels[ju].has_rotation()) {
        EXPECT_EQ(b.channels[ju].rotation_order, a.channels[ju].rotation_order);
      }
      if (v.options.positions_on_all_joints) {
        EXPECT_EQ(b.channels[ju].channels.size(), 6u);
      }
      if (a.channels[ju].has_position()) {
        EXPECT_TRUE(b.channels[ju].has_position());
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(AllFixtures, BvhRoundTrip, ::testing::ValuesIn(kAllFixtures),
                         [](const ::testing::TestParamInfo<const char*>& param_info) {
                           std::string n = param_info.param;
                           n = n.substr(0, n.size() - 4);
                           for (char& c : n) if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                           return n;
                         });

TEST(BvhWriter, AddingOffsetsToChannelsGivesTheSameRootAsReplacingThem) {
  // rokoko: root OFFSET 0 94 0 with absolute position channels. After writing, a reader that
  // adds the OFFSET (three.js) and one that replaces it (Blender, ours) agree.
  Result<BvhData> a = read_bvh(test::data_path("bvh/rokoko60_jesse_dance_yxz_100fps.bvh"));
  ASSERT_TRUE(a.ok());
  const std::string text = format_bvh(a->skeleton, a->motion, a->channels);
  EXPECT_NE(text.find("ROOT Hips\n{\n\tOFFSET 0 0 0\n\tCHANNELS 6 Xposition Yposition Zposition Yrotation "
                      "Xrotation Zrotation\n"),
            std::string::npos)
      << text.substr(0, 300);
  Result<BvhData> b = parse_bvh(text, "w.bvh");
  ASSERT_TRUE(b.ok());
  EXPECT_EQ(b->skeleton.offset(0) + b->motion.root_translations[5], a->motion.root_translations[5]);
}

TEST(BvhWriter, FrameTimeIsWrittenInFull) {
  Result<BvhData> a = read_bvh(test::data_path("bvh/edge_pybvh_full_precision_frame_time.bvh"));
  ASSERT_TRUE(a.ok());
  const std::string text = format_bvh(a->skeleton, a->motion, a->channels);
  EXPECT_NE(text.find("\nFrame Time: 0.0417083750417\n"), std::string::npos) << text;
}

TEST(BvhWriter, FrameTimeForFpsInvertsTheReadersReciprocal) {
  // For decimal frame times as files write them, 1 / (1 / t) may differ from t in the last
  // bit; the writer must still print t itself.
  for (int k = 1; k < 20000; k += 7) {
    for (const std::string prefix : {"0.00", "0.0", ".0083", "0.04170837504"}) {
      const std::string s = prefix + std::to_string(k);
      double t = 0;
      std::from_chars(s.data(), s.data() + s.size(), t);
      const double fps = 1.0 / t;
      const double back = bvh_frame_time_for_fps(fps);
      EXPECT_EQ(1.0 / back, fps) << s;
      EXPECT_EQ(back, t) << s;
    }
  }
}

TEST(BvhWriter, NonDepthFirstSkeletonsAndAnimatedTranslationsRoundTrip) {
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const Skeleton s = test::make_random_skeleton(seed, 12);
    const Motion m = test::make_random_motion(s, seed + 100, 20, /*translated=*/true);
    const std::string text = format_bvh(s, m, {});
    Result<BvhData> b = parse_bvh(text, "random.bvh");
    ASSERT_TRUE(b.ok()) << b.status().to_string();
    EXPECT_EQ(b->motion.fps, m.fps);
    EXPECT_LE(max_position_error(s, m, b->skeleton, b->motion), 1e-8);
    // Joint 1's translation is animated and comes back as such.
    const JointIndex k = *b->skeleton.find(s.joint_name(1));
    ASSERT_TRUE(b->motion.has_joint_translations());
    EXPECT_EQ(b->motion.translation_animated[static_cast<size_t>(k)], 1);
  }
}

TEST(BvhWriter, JointsWithoutChannelsStayWithoutChannels) {
  const std::string src =
      "HIERARCHY\nROOT A\n{\n OFFSET 0 1 0\n CHANNELS 3 Zrotation Xrotation Yrotation\n"
      " JOINT B\n {\n  OFFSET 0 2 0\n  CHANNELS 0\n  End Site\n  {\n   OFFSET 0 1 0\n  }\n }\n}\n"
      "MOTION\nFrames: 2\nFrame Time: 0.5\n10 20 30\n0 0 90\n";
  Result<BvhData> a = parse_bvh(src, "a.bvh");
  ASSERT_TRUE(a.ok()) << a.status().to_string();
  const std::string text = format_bvh(a->skeleton, a->motion, a->channels);
  // The root has no position channels and its translation never leaves the OFFSET: none written.
  EXPECT_NE(text.find("ROOT A\n{\n\tOFFSET 0 1 0\n\tCHANNELS 3 Zrotation Xrotation Yrotation\n"), std::string::npos)
      << text;
  EXPECT_NE(text.find("\tJOINT B\n\t{\n\t\tOFFSET 0 2 0\n\t\tCHANNELS 0\n"), std::string::npos) << text;
  Result<BvhData> b = parse_bvh(text, "b.bvh");
  ASSERT_TRUE(b.ok()) << b.status().to_string();
  EXPECT_LE(max_position_error(a->skeleton, a->motion, b->skeleton, b->motion), 1e-12);
  // Without channel info every joint gets rotations (a retargeted motion may rotate any joint).
  const std::string plain = format_bvh(a->skeleton, a->motion, {});
  EXPECT_NE(plain.find("\tJOINT B\n\t{\n\t\tOFFSET 0 2 0\n\t\tCHANNELS 3 Zrotation Xrotation Yrotation\n"),
            std::string::npos)
      << plain;
}

TEST(BvhWriter, ZeroFramesRoundTrip) {
  const Skeleton s = test::make_random_skeleton(7, 4);
  const Motion m = make_rest_motion(s, 0, 24.0);
  Result<BvhData> b = parse_bvh(format_bvh(s, m, {}), "zero.bvh");
  ASSERT_TRUE(b.ok()) << b.status().to_string();
  EXPECT_EQ(b->motion.num_frames(), 0);
  EXPECT_EQ(b->motion.fps, 24.0);
}

TEST(BvhWriter, WriteBvhIsAtomicAndChecksItsInput) {
  const std::string dir = ::testing::TempDir() + "/bvh_writer_test";
  std::filesystem::create_directories(dir);
  const std::string path = dir + "/out.bvh";
  Result<BvhData> a = read_bvh(test::data_path("bvh/edge_pybvh_rotation_first_root.bvh"));
  ASSERT_TRUE(a.ok());
  ASSERT_TRUE(write_bvh(path, a->skeleton, a->motion, a->channels).ok());
  EXPECT_FALSE(std::filesystem::exists(path + ".partial"));
  Result<BvhData> b = read_bvh(path);
  ASSERT_TRUE(b.ok()) << b.status().to_string();
  EXPECT_LE(max_position_error(a->skeleton, a->motion, b->skeleton, b->motion), 1e-9);

  // Bad input: nothing replaces the good file.
  Motion broken = a->motion;
  broken.root_translations[2].x() = std::nan("");
  const Status s = write_bvh(path, a->skeleton, broken, a->channels);
  EXPECT_FALSE(s.ok());
  EXPECT_EQ(s.context().file, path);
  EXPECT_NE(s.to_string().find("frame 2"), std::string::npos) << s.to_string();
  std::vector<BvhJointChannels> too_few(a->channels.begin(), a->channels.end() - 1);
  const Status t = write_bvh(path, a->skeleton, a->motion, too_few);
  EXPECT_FALSE(t.ok());
  EXPECT_NE(t.message().find("channels: 3 entries, need 0 or 4"), std::string::npos) << t.to_string();
  Result<BvhData> still = read_bvh(path);
  ASSERT_TRUE(still.ok());
  EXPECT_EQ(still->motion.num_frames(), 4);
  std::filesystem::remove_all(dir);
}

TEST(BvhWriter, MismatchedShapesFormatToNothing) {
  const Skeleton s = test::make_random_skeleton(9, 3);
  Motion m = make_rest_motion(s, 2, 30.0);
  m.num_joints = 2;
  EXPECT_TRUE(format_bvh(s, m, {}).empty());
}

}  // namespace
}  // namespace motionmill::io
