#include "io/bvh/bvh_reader.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "engine/kinematics/fk.h"
#include "engine/math/euler.h"
#include "io/bvh/detail/bvh_euler.h"
#include "engine/skeleton/measure.h"
#include "tests/common/test_util.h"

namespace motionmill::io {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

std::string bvh_path(const std::string& name) { return test::data_path("bvh/" + name); }

// Independent of engine/math/euler: R = R_a(angle_a) * R_b(angle_b) * R_c(angle_c).
Quat intrinsic(const char* axes, double a_deg, double b_deg, double c_deg) {
  auto axis = [](char ch) {
    return ch == 'X' ? Vec3::UnitX() : ch == 'Y' ? Vec3::UnitY() : Vec3::UnitZ();
  };
  return Quat(Eigen::AngleAxisd(a_deg * kDeg, axis(axes[0])) * Eigen::AngleAxisd(b_deg * kDeg, axis(axes[1])) *
              Eigen::AngleAxisd(c_deg * kDeg, axis(axes[2])));
}

// The expected table of /work/shared/data/README.md (frames of the three trimmed copies: 300).
struct Fixture {
  const char* file;
  int joints;
  int end_sites;
  int values_per_row;
  long long frames;
  double frame_time;  // the literal of the file: from_chars and the compiler round alike
  char up;            // 'Y', 'Z', or '?' (README does not say)
};

const Fixture kFixtures[] = {
    {"cmu_12_01_walk_cgspeed.bvh", 31, 7, 96, 524, .0083333, 'Y'},
    {"cmu_14_14_jumpingjacks_120fps_adcmu.bvh", 31, 7, 96, 500, .0083333, 'Y'},
    {"cmu_14_14_jumpingjacks_30fps_adcmu.bvh", 31, 7, 96, 125, .03333, 'Y'},
    {"nonstd_cmu_asf_bassai_6116f_worldpos_noendsite.bvh", 19, 0, 66, 300, 0.008333, 'Z'},  // trimmed
    {"meta27_walk_clap.bvh", 27, 7, 84, 1074, 0.008342, 'Z'},
    {"meta27_running.bvh", 27, 7, 84, 1031, 0.008342, 'Z'},
    {"meta27_jumping_fair1.bvh", 27, 7, 84, 654, 0.008342, 'Z'},
    {"rokoko60_jesse_dance_yxz_100fps.bvh", 60, 13, 183, 1007, 0.010000, 'Y'},
    {"sst20_walk_circle_padded_names.bvh", 20, 5, 63, 1313, 0.008333, 'Y'},
    {"sst20_query_5_1_3_root_offset_exp3.bvh", 20, 5, 63, 1036, 0.00833333, 'Y'},
    {"edge_pybvh_test1_xzy_mixed_orders.bvh", 24, 5, 75, 75, 0.033333, 'Z'},
    {"edge_pybvh_test2_crlf_yxz_space_indent.bvh", 23, 5, 72, 61, 0.008333, 'Y'},
    {"edge_pybvh_test3_crlf_60j_fingers_mixed.bvh", 60, 13, 183, 100, 0.008333, 'Z'},
    {"edge_pybvh_standard_skeleton_1frame.bvh", 24, 5, 75, 1, 0.008333, 'Z'},
    {"edge_pybvh_rotation_first_root.bvh", 4, 2, 15, 4, 0.04, '?'},
    {"edge_pybvh_full_precision_frame_time.bvh", 2, 1, 9, 3, 0.0417083750417, '?'},
    {"edge_bvhanim_test_simple_2joints.bvh", 2, 1, 9, 2, 0.033333333, '?'},
    {"MALFORMED_assimp_Boxing_Toes_frames_off_by_one.bvh", 21, 5, 66, 300, 0.010000, 'Y'},  // trimmed
    {"meta27_rom_5yr_old_5130f_long.bvh", 27, 7, 84, 300, 0.008342, 'Z'},                   // trimmed
    {"synthetic_static_root_cmu_12_01_walk.bvh", 32, 7, 102, 524, .0083333, 'Y'},
};

class BvhFixture : public ::testing::TestWithParam<Fixture> {};

TEST_P(BvhFixture, ReadsWithTheExpectedShape) {
  const Fixture& fx = GetParam();
  Result<BvhData> r = read_bvh(bvh_path(fx.file));
  ASSERT_TRUE(r.ok()) << r.status().to_string();
  const BvhData& d = *r;
  EXPECT_EQ(d.skeleton.num_joints(), fx.joints);
  int end_sites = 0;
  for (JointIndex j = 0; j < d.skeleton.num_joints(); ++j) end_sites += d.skeleton.end_site(j) ? 1 : 0;
  EXPECT_EQ(end_sites, fx.end_sites);
  ASSERT_EQ(d.channels.size(), static_cast<size_t>(fx.joints));
  size_t values = 0;
  for (const BvhJointChannels& c : d.channels) values += c.channels.size();
  EXPECT_EQ(values, static_cast<size_t>(fx.values_per_row));
  EXPECT_EQ(d.motion.num_frames(), fx.frames);
  EXPECT_EQ(d.frame_time, fx.frame_time);  // exact: no rounding on the way
  EXPECT_EQ(d.motion.fps, 1.0 / fx.frame_time);
  EXPECT_TRUE(validate_motion(d.skeleton, d.motion).ok()) << validate_motion(d.skeleton, d.motion).to_string();
  if (fx.up != '?') {
    EXPECT_EQ(d.skeleton.up_axis(), fx.up == 'Y' ? Axis::kY : Axis::kZ);
  }
  const bool malformed = std::string(fx.file).starts_with("MALFORMED");
  EXPECT_EQ(d.warnings.empty(), !malformed);
}

INSTANTIATE_TEST_SUITE_P(AllFixtures, BvhFixture, ::testing::ValuesIn(kFixtures),
                         [](const ::testing::TestParamInfo<Fixture>& param_info) {
                           std::string n = param_info.param.file;
                           n = n.substr(0, n.size() - 4);
                           for (char& c : n) if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                           return n;
                         });

TEST(BvhReader, MalformedFileReadsDeclaredFramesAndWarnsWithTheLine) {
  const std::string path = bvh_path("MALFORMED_assimp_Boxing_Toes_frames_off_by_one.bvh");
  Result<BvhData> r = read_bvh(path);
  ASSERT_TRUE(r.ok()) << r.status().to_string();
  EXPECT_EQ(r->motion.num_frames(), 300);
  ASSERT_EQ(r->warnings.size(), 1u);
  // Header lines 1..129, rows 130..429, the extra row at 430.
  EXPECT_EQ(r->warnings[0].rfind(path + ":430: warning: Frames says 300, but the data has 1 more row(s)", 0), 0u)
      << r->warnings[0];
}

TEST(BvhReader, StaticRootFileGivesTheSamePosesAsTheOriginal) {
  Result<BvhData> a = read_bvh(bvh_path("cmu_12_01_walk_cgspeed.bvh"));
  Result<BvhData> b = read_bvh(bvh_path("synthetic_static_root_cmu_12_01_walk.bvh"));
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_EQ(a->motion.num_frames(), b->motion.num_frames());
  // The Hips below the static root carries the walk: per-frame local translations.
  ASSERT_TRUE(b->motion.has_joint_translations());
  const JointIndex hips = *b->skeleton.find("Hips");
  EXPECT_EQ(b->motion.translation_animated[static_cast<size_t>(hips)], 1);
  EXPECT_FALSE(a->motion.has_joint_translations());
  const Poses pa = compute_poses(a->skeleton, a->motion);
  const Poses pb = compute_poses(b->skeleton, b->motion);
  const double tol = 1e-9 * skeleton_height(a->skeleton);
  int shared = 0;
  for (JointIndex j = 0; j < a->skeleton.num_joints(); ++j) {
    const std::optional<JointIndex> k = b->skeleton.find(a->skeleton.joint_name(j));
    if (!k) continue;
    ++shared;
    for (long long f = 0; f < a->motion.num_frames(); ++f) {
      ASSERT_LE((pa.position(f, j) - pb.position(f, *k)).norm(), tol)
          << a->skeleton.joint_name(j) << " frame " << f;
    }
  }
  EXPECT_EQ(shared, 31);
}

TEST(BvhReader, RotationsBeforePositionsOnTheRoot) {
  // Root: CHANNELS 6 Zrotation Xrotation Yrotation Xposition Yposition Zposition.
  Result<BvhData> r = read_bvh(bvh_path("edge_pybvh_rotation_first_root.bvh"));
  ASSERT_TRUE(r.ok()) << r.status().to_string();
  const Motion& m = r->motion;
  EXPECT_EQ(r->channels[0].rotation_order, EulerOrder::kZXY);
  EXPECT_EQ(r->channels[2].rotation_order, EulerOrder::kZYX);
  EXPECT_EQ(r->channels[3].rotation_order, EulerOrder::kXYZ);
  // Row 0: 5 -3 0 | 10 50 -20 | 1 2 3 | 4 5 6 | 7 8 9
  EXPECT_EQ(m.root_translations[0], Vec3(10, 50, -20));
  EXPECT_TRUE(test::quat_near(m.rotation(0, 0), intrinsic("ZXY", 5, -3, 0), 1e-12));
  EXPECT_TRUE(test::quat_near(m.rotation(0, 1), intrinsic("ZXY", 1, 2, 3), 1e-12));
  EXPECT_TRUE(test::quat_near(m.rotation(0, 2), intrinsic("ZYX", 4, 5, 6), 1e-12));
  EXPECT_TRUE(test::quat_near(m.rotation(0, 3), intrinsic("XYZ", 7, 8, 9), 1e-12));
  // Row 3: 8 0 6 | 13 53 -17 | ...
  EXPECT_EQ(m.root_translations[3], Vec3(13, 53, -17));
  EXPECT_TRUE(test::quat_near(m.rotation(3, 0), intrinsic("ZXY", 8, 0, 6), 1e-12));
}

TEST(BvhReader, PaddedNamesAreTrimmed) {
  Result<BvhData> r = read_bvh(bvh_path("sst20_walk_circle_padded_names.bvh"));
  ASSERT_TRUE(r.ok()) << r.status().to_string();
  EXPECT_EQ(r->skeleton.joint_name(0), "root");
  EXPECT_EQ(r->skeleton.joint_name(1), "pelvis");
  for (const std::string& n : r->skeleton.names()) {
    EXPECT_FALSE(n.empty());
    EXPECT_NE(n.back(), ' ') << '"' << n << '"';
    EXPECT_NE(n.back(), '\t') << '"' << n << '"';
  }
}

TEST(BvhReader, RootPositionChannelsReplaceTheOffset) {
  // rokoko: root OFFSET 0 94 0 and position channels that already hold the hip height.
  Result<BvhData> r = read_bvh(bvh_path("rokoko60_jesse_dance_yxz_100fps.bvh"));
  ASSERT_TRUE(r.ok()) << r.status().to_string();
  EXPECT_EQ(r->skeleton.offset(0), Vec3(0, 94, 0));
  const double hip_height = r->motion.root_translations[0].y();
  EXPECT_GT(hip_height, 60.0);
  EXPECT_LT(hip_height, 130.0);  // not 94 + the channel
}

constexpr const char* kTwoJointHead =
    "HIERARCHY\n"
    "ROOT Hips\n"
    "{\n"
    "  OFFSET 1 2 3\n"
    "  CHANNELS 4 Yposition Zrotation Xrotation Yrotation\n"
    "  JOINT Chest\n"
    "  {\n"
    "    OFFSET 0 10 0\n"
    "    CHANNELS 4 Xrotation Xposition Zposition Yrotation\n"
    "    JOINT Head\n"
    "    {\n"
    "      OFFSET 0 5 0\n"
    "      CHANNELS 0\n"
    "      End Site\n"
    "      {\n"
    "        OFFSET 0 1 0\n"
    "      }\n"
    "    }\n"
    "  }\n"
    "}\n";

TEST(BvhReader, PartialPositionChannelsTakeTheRestFromTheOffset) {
  const std::string text = std::string(kTwoJointHead) +
                           "MOTION\nFrames: 2\nFrame Time: 0.5\n"
                           "7 0 0 0   30 0 0 45\n"
                           "8 10 20 30   0 0 0 0\n";
  Result<BvhData> r = parse_bvh(text, "inline.bvh");
  ASSERT_TRUE(r.ok()) << r.status().to_string();
  const Motion& m = r->motion;
  EXPECT_EQ(r->skeleton.name(), "inline");
  EXPECT_EQ(m.fps, 2.0);
  EXPECT_EQ(m.root_translations[0], Vec3(1, 7, 3));
  EXPECT_EQ(m.root_translations[1], Vec3(1, 8, 3));
  EXPECT_TRUE(test::quat_near(m.rotation(1, 0), intrinsic("ZXY", 10, 20, 30), 1e-12));
  // Chest: Xrotation, then Yrotation: order X, Y (Z appended, angle 0).
  EXPECT_EQ(r->channels[1].rotation_order, EulerOrder::kXYZ);
  EXPECT_TRUE(test::quat_near(m.rotation(0, 1), intrinsic("XYZ", 30, 45, 0), 1e-12));
  // Head: 0 channels is valid, identity rotation.
  EXPECT_TRUE(r->channels[2].channels.empty());
  EXPECT_TRUE(test::quat_near(m.rotation(0, 2), Quat::Identity(), 0));
}

TEST(BvhReader, NonRootPositionsEqualToTheOffsetLeaveTranslationsEmpty) {
  const std::string text = std::string(kTwoJointHead) +
                           "MOTION\nFrames: 2\nFrame Time: 0.5\n"
                           "7 0 0 0   30 0 0 45\n"
                           "8 10 20 30   0 0 0 0\n";
  Result<BvhData> r = parse_bvh(text, "inline.bvh");
  ASSERT_TRUE(r.ok());
  // Chest X, Z channels are 0 0 = its OFFSET's x, z: nothing moves.
  EXPECT_FALSE(r->motion.has_joint_translations());
  EXPECT_TRUE(r->motion.translation_animated.empty());

  const std::string moved = std::string(kTwoJointHead) +
                            "MOTION\nFrames: 2\nFrame Time: 0.5\n"
                            "7 0 0 0   30 0 0 45\n"
                            "8 10 20 30   0 -2 4 0\n";
  Result<BvhData> s = parse_bvh(moved, "inline.bvh");
  ASSERT_TRUE(s.ok()) << s.status().to_string();
  ASSERT_TRUE(s->motion.has_joint_translations());
  EXPECT_EQ(s->motion.translation_animated, (std::vector<std::uint8_t>{0, 1, 0}));
  EXPECT_EQ(s->motion.frame_translations(1)[1], Vec3(-2, 10, 4));
  EXPECT_EQ(s->motion.frame_translations(0)[1], Vec3(0, 10, 0));
  EXPECT_EQ(s->motion.frame_translations(1)[0], s->motion.root_translations[1]);  // root repeats
  EXPECT_EQ(s->motion.frame_translations(1)[2], Vec3(0, 5, 0));                   // Head: its OFFSET

  BvhReadOptions ignore;
  ignore.ignore_non_root_positions = true;
  Result<BvhData> t = parse_bvh(moved, "inline.bvh", ignore);
  ASSERT_TRUE(t.ok());
  EXPECT_FALSE(t->motion.has_joint_translations());
}

TEST(BvhReader, CrlfTabsBomAndNoFinalNewline) {
  const std::string text =
      "\xEF\xBB\xBFhierarchy\r\nROOT\tRoot Bone  \t\r\n{\r\n\tOFFSET\t+1.5 .5 -0\r\n"
      "\tCHANNELS 3 xposition yposition zposition\r\n"
      "\tEnd Site\r\n\t{\r\n\t\tOFFSET 0 1 0\r\n\t}\r\n}\r\n"
      "MOTION\r\nFrames:\t3\r\nFrame Time:\t0.1\r\n"
      "1 2 3 \t\r\n\r\n4 5 6e-005\r\n7 8 9";
  Result<BvhData> r = parse_bvh(text, "crlf.bvh");
  ASSERT_TRUE(r.ok()) << r.status().to_string();
  EXPECT_EQ(r->skeleton.joint_name(0), "Root Bone");
  EXPECT_EQ(r->skeleton.offset(0), Vec3(1.5, 0.5, 0));
  ASSERT_EQ(r->motion.num_frames(), 3);
  EXPECT_EQ(r->motion.root_translations[1], Vec3(4, 5, 6e-5));
  EXPECT_EQ(r->motion.root_translations[2], Vec3(7, 8, 9));
  EXPECT_TRUE(r->warnings.empty());
}

TEST(BvhReader, ErrorLinesCountCrlfAndBlankLines) {
  const std::string text =
      "HIERARCHY\r\nROOT A\r\n{\r\n OFFSET 0 0 0\r\n CHANNELS 3 Xposition Yposition Zposition\r\n}\r\n"
      "MOTION\r\nFrames: 3\r\nFrame Time: 0.1\r\n1 2 3\r\n\r\n4 5 x\r\n";
  Result<BvhData> r = parse_bvh(text, "lines.bvh");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().context().line, 12);
  EXPECT_EQ(r.status().context().column, 5);
  EXPECT_EQ(r.status().to_string(), "lines.bvh:12:5: error: frame 1, joint \"A\": Zposition: expected a number, found \"x\"");
}

TEST(BvhReader, ZeroFramesIsAnEmptyMotion) {
  const std::string text = std::string(kTwoJointHead) + "MOTION\nFrames: 0\nFrame Time: 0.04\n";
  Result<BvhData> r = parse_bvh(text, "empty.bvh");
  ASSERT_TRUE(r.ok()) << r.status().to_string();
  EXPECT_EQ(r->skeleton.num_joints(), 3);
  EXPECT_EQ(r->motion.num_frames(), 0);
  EXPECT_TRUE(r->motion.local_rotations.empty());
  EXPECT_EQ(r->motion.num_joints, 3);
  EXPECT_TRUE(validate_motion(r->skeleton, r->motion).ok());
}

TEST(BvhReader, AbsurdFrameCountsFailWithoutAllocating) {
  const std::string head = std::string(kTwoJointHead) + "MOTION\nFrames: ";
  // Above max_frames: rejected at the header.
  Result<BvhData> a = parse_bvh(head + "1e12\nFrame Time: 0.04\n1 2 3 4 5 6 7 8\n", "big.bvh");
  ASSERT_FALSE(a.ok());
  EXPECT_EQ(a.status().code(), ErrorCode::kNumeric);
  EXPECT_EQ(a.status().context().line, 22);
  // Below the limit but far more than the file holds: storage is sized by the bytes present,
  // and the error names the line where the data ends.
  Result<BvhData> b = parse_bvh(head + "40000000\nFrame Time: 0.04\n7 0 0 0 30 0 0 45\n", "big.bvh");
  ASSERT_FALSE(b.ok());
  EXPECT_EQ(b.status().to_string(),
            "big.bvh:24: error: truncated MOTION data: Frames says 40000000, but the data ends after 1 frames");
  // frames x joints above the memory bound.
  BvhReadOptions small;
  small.max_frame_joints = 30;
  Result<BvhData> c = parse_bvh(head + "11\nFrame Time: 0.04\n", "big.bvh", small);
  ASSERT_FALSE(c.ok());
  EXPECT_NE(c.status().message().find("max_frame_joints"), std::string::npos) << c.status().to_string();
}

TEST(BvhReader, AMillionJointsHitMaxJoints) {
  // A chain a million deep: the parser must neither recurse nor build it all.
  std::string text = "HIERARCHY\nROOT j0\n{\nOFFSET 0 0 0\n";
  constexpr int kJoints = 1'000'000;
  text.reserve(static_cast<size_t>(kJoints) * 32);
  for (int j = 1; j < kJoints; ++j) text += "JOINT j" + std::to_string(j) + "\n{\nOFFSET 0 1 0\n";
  Result<BvhData> r = parse_bvh(text, "deep.bvh");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), ErrorCode::kNumeric);
  EXPECT_NE(r.status().message().find("more than 100000 joints"), std::string::npos) << r.status().to_string();
  EXPECT_EQ(r.status().context().joint, "j100000");
  EXPECT_EQ(r.status().context().line, 3 * 100000 + 2);  // joint jN is on line 3N + 2
}

TEST(BvhReader, ReadReportsAMissingFile) {
  Result<BvhData> r = read_bvh(bvh_path("no_such_file.bvh"));
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), ErrorCode::kIo);
  EXPECT_NE(r.status().to_string().find("no_such_file.bvh"), std::string::npos);
}

TEST(BvhReader, NonStandardWorldPositionsCanBeIgnored) {
  const std::string path = bvh_path("nonstd_cmu_asf_bassai_6116f_worldpos_noendsite.bvh");
  Result<BvhData> standard = read_bvh(path);
  ASSERT_TRUE(standard.ok());
  EXPECT_TRUE(standard->motion.has_joint_translations());  // thorax/head positions are read as local
  BvhReadOptions opt;
  opt.ignore_non_root_positions = true;
  Result<BvhData> ignored = read_bvh(path, opt);
  ASSERT_TRUE(ignored.ok());
  EXPECT_FALSE(ignored->motion.has_joint_translations());
  EXPECT_EQ(ignored->channels[0].channels.size(), 6u);
}

// Translations the float32 archive cannot hold (an OFFSET or position channel of 1e39 became
// inf in /clips/*/positions with exit 0) are rejected with their line, column, joint and channel;
// rotation channels have no such bound (any angle is a rotation).
TEST(BvhReader, TranslationsBeyondMaxAbsTranslationAreRejected) {
  const std::string head = std::string(kTwoJointHead) + "MOTION\nFrames: 2\nFrame Time: 0.04\n";
  // Row: Hips Yposition Zrot Xrot Yrot | Chest Xrot Xposition Zposition Yrot
  Result<BvhData> ok = parse_bvh(head + "1e9 1e12 -1e15 3e300 0 -1e9 0 0\n1 2 3 4 5 6 7 8\n", "ok.bvh");
  ASSERT_TRUE(ok.ok()) << ok.status().to_string();
  EXPECT_EQ(ok->motion.root_translations[0].y(), 1e9);
  EXPECT_TRUE(ok->motion.local_rotations[0].coeffs().allFinite());

  const std::string row_text = head + "1 2 3 4 5 6 7 8\n1 2 3 4 5 -2.5e9 7 8\n";
  Result<BvhData> row = parse_bvh(row_text, "row.bvh");
  ASSERT_FALSE(row.ok());
  EXPECT_EQ(row.status().code(), ErrorCode::kNumeric);
  EXPECT_EQ(row.status().to_string(),
            "row.bvh:25:11: error: frame 1, joint \"Chest\": Xposition: value \"-2.5e9\" is out of range "
            "(|value| > 1e+09 file units, BvhReadOptions::max_abs_translation)");
  // Checked even where non-root positions are ignored, and the bound is an option.
  BvhReadOptions ignore;
  ignore.ignore_non_root_positions = true;
  EXPECT_FALSE(parse_bvh(row_text, "row.bvh", ignore).ok());
  BvhReadOptions wide;
  wide.max_abs_translation = 1e10;
  EXPECT_TRUE(parse_bvh(row_text, "row.bvh", wide).ok());

  std::string offset_text = std::string(kTwoJointHead) + "MOTION\nFrames: 0\nFrame Time: 0.04\n";
  offset_text.replace(offset_text.find("OFFSET 0 5 0"), 12, "OFFSET 0 5 -1e39");
  Result<BvhData> offset = parse_bvh(offset_text, "offset.bvh");
  ASSERT_FALSE(offset.ok());
  EXPECT_EQ(offset.status().code(), ErrorCode::kNumeric);
  EXPECT_EQ(offset.status().context().line, 12);
  EXPECT_EQ(offset.status().context().joint, "Head");
  EXPECT_NE(offset.status().message().find("OFFSET: value \"-1e39\" is out of range"), std::string::npos)
      << offset.status().to_string();
}

// Files that put 6 channels on every joint (LAFAN1, Bandai-Namco, Axis Neuron, MotionBuilder)
// write each joint's OFFSET into its position channels, often with other digits than the
// OFFSET line or recomputed per frame. Such rounding made every bone "animated": the retarget
// then carried the reference's bone vectors (scaled by the leg ratio) instead of the target's
// lengths, so `--scale legs=1.2` gave legs x1.15 and arms x1.15, with a bone-length error of 0.
TEST(BvhReader, RoundedOffsetsInPositionChannelsAreNotMotion) {
  const std::string head =
      "HIERARCHY\nROOT Hips\n{\n OFFSET 0 90 0\n CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation\n"
      " JOINT LeftUpLeg\n {\n  OFFSET 10.548506 -0.000038 0.103457\n"
      "  CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation\n"
      "  JOINT LeftLeg\n  {\n   OFFSET 0.000002 -43.500038 -0.000017\n"
      "   CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation\n"
      "   End Site\n   {\n    OFFSET 0 -42 0\n   }\n  }\n }\n}\nMOTION\nFrames: 3\nFrame Time: 0.033333\n";
  // The OFFSETs printed with 4 decimals, and a per-frame jitter of 2e-5 (size ~133: 1.5e-7 of it).
  const std::string rounded = head +
                              "1 90 2 10 20 30 10.5485 -0.0000 0.1035 1 2 3 0.0000 -43.5000 -0.0000 4 5 6\n"
                              "1 90 2 10 20 30 10.548526 -0.000018 0.103437 1 2 3 0.000022 -43.500058 0.000003 4 5 6\n"
                              "1 90 2 10 20 30 10.548486 -0.000058 0.103477 1 2 3 -0.000018 -43.500018 -0.000037 4 5 6\n";
  Result<BvhData> r = parse_bvh(rounded, "rounded.bvh");
  ASSERT_TRUE(r.ok()) << r.status().to_string();
  EXPECT_FALSE(r->motion.has_joint_translations());
  EXPECT_TRUE(r->motion.translation_animated.empty());
  EXPECT_EQ(r->skeleton.offset(2), Vec3(0.000002, -43.500038, -0.000017));

  // Exact comparison on request: the same rows are motion.
  BvhReadOptions exact;
  exact.translation_tolerance = 0;
  Result<BvhData> e = parse_bvh(rounded, "rounded.bvh", exact);
  ASSERT_TRUE(e.ok()) << e.status().to_string();
  ASSERT_TRUE(e->motion.has_joint_translations());
  EXPECT_EQ(e->motion.translation_animated, (std::vector<std::uint8_t>{0, 1, 1}));

  // A real displacement (1 mm on the knee, 7.5e-6 of the size... times 100) stays motion, and the
  // rounded joint beside it gets its OFFSET, not its rounded channels.
  const std::string moving = head +
                             "1 90 2 10 20 30 10.5485 -0.0000 0.1035 1 2 3 0.0000 -43.5000 -0.0000 4 5 6\n"
                             "1 90 2 10 20 30 10.5485 -0.0000 0.1035 1 2 3 0.0000 -43.6000 -0.0000 4 5 6\n"
                             "1 90 2 10 20 30 10.5485 -0.0000 0.1035 1 2 3 0.0000 -43.4000 -0.0000 4 5 6\n";
  Result<BvhData> m = parse_bvh(moving, "moving.bvh");
  ASSERT_TRUE(m.ok()) << m.status().to_string();
  ASSERT_TRUE(m->motion.has_joint_translations());
  EXPECT_EQ(m->motion.translation_animated, (std::vector<std::uint8_t>{0, 0, 1}));
  const Vec3* frame1 = m->motion.joint_translations.data() + 1 * 3;
  EXPECT_EQ(frame1[1], Vec3(10.548506, -0.000038, 0.103457));  // the OFFSET
  EXPECT_EQ(frame1[2], Vec3(0.0, -43.6, -0.0));                 // the channels
}

// "Frame Time:" with its value missing took the first number of the first row as the frame
// time (the message then blamed that row). The value must be on the label's line; the spellings
// readers meet keep working.
TEST(BvhReader, FrameTimeValueMustBeOnItsLine) {
  const std::string head = std::string(kTwoJointHead) + "MOTION\nFrames: 1\n";
  const std::string row = "0.5 2 3 4 5 6 7 8\n";
  Result<BvhData> missing = parse_bvh(head + "Frame Time: \t\n" + row, "ft.bvh");
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.status().to_string(),
            "ft.bvh:23:14: error: expected a value after \"Frame Time:\" on the same line, found the end of the line");
  Result<BvhData> at_eof = parse_bvh(head + "Frame Time:", "ft.bvh");
  ASSERT_FALSE(at_eof.ok());
  EXPECT_NE(at_eof.status().message().find("found the end of the file"), std::string::npos);
  for (const char* spelling : {"Frame Time: 0.04\n", "Frame Time:0.04\n", "frame time :\t0.04  \r\n",
                               "Frame Time : 0.04\n", "FRAME TIME:\t.04\n"}) {
    Result<BvhData> r = parse_bvh(head + spelling + row, "ft.bvh");
    ASSERT_TRUE(r.ok()) << spelling << ": " << r.status().to_string();
    EXPECT_EQ(r->frame_time, 0.04) << spelling;
    EXPECT_EQ(r->motion.root_translations[0].y(), 0.5) << spelling;
  }
}

}  // namespace
}  // namespace motionmill::io

namespace motionmill::io {
namespace {

TEST(BvhEulerFastPath, MatchesEulerToQuatForEveryOrder) {
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> small(-400.0, 400.0);
  std::uniform_real_distribution<double> wide(-2e6, 2e6);
  const double specials[] = {0.0, -0.0, 45.0, 90.0, -90.0, 135.0, 180.0, -180.0, 270.0, 360.0, 720.0, 1e-300, 999999.5};
  for (EulerOrder order : {EulerOrder::kXYZ, EulerOrder::kXZY, EulerOrder::kYXZ, EulerOrder::kYZX,
                           EulerOrder::kZXY, EulerOrder::kZYX}) {
    const EulerAxes axes = euler_axes(order);
    for (int i = 0; i < 3000; ++i) {
      auto pick = [&](int k) {
        if (i < 13) return specials[static_cast<size_t>((i + k) % 13)];
        return i % 10 == 0 ? wide(rng) : small(rng);
      };
      const Vec3 deg(pick(0), pick(5), pick(9));
      const Quat fast = detail::euler_deg_to_quat(axes, deg[0], deg[1], deg[2]);
      const Quat ref = euler_to_quat(order, deg * (std::numbers::pi / 180.0));
      // Same sign too (no sign flip from the quadrant logic); large angles lose relative
      // accuracy in the degree -> radian product of the reference itself.
      const double tol = 1e-15 + 1e-17 * deg.cwiseAbs().maxCoeff();
      ASSERT_LE((fast.coeffs() - ref.coeffs()).cwiseAbs().maxCoeff(), tol)
          << euler_order_name(order) << " " << deg.transpose();
    }
  }
}

}  // namespace
}  // namespace motionmill::io
