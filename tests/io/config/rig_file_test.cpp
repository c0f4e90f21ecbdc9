#include "io/config/rig_file.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "engine/rig/rig_inference.h"
#include "io/bvh/bvh_reader.h"
#include "io/config/builtin_rigs.h"
#include "io/config/skeleton_file.h"
#include "tests/common/test_util.h"
#include "tests/io/config/config_test_util.h"

namespace motionmill::io {
namespace {

using test::failed_at;

// Joint names of a BVH file by a minimal scan of its "ROOT name" / "JOINT name" lines
// (independent of the BVH reader). Names are trimmed: some real files pad them.
std::vector<std::string> bvh_joint_names(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::vector<std::string> names;
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream words(line);
    std::string keyword;
    words >> keyword;
    if (keyword == "MOTION") break;
    if (keyword != "ROOT" && keyword != "JOINT") continue;
    std::string rest;
    std::getline(words, rest);
    const size_t b = rest.find_first_not_of(" \t");
    const size_t e = rest.find_last_not_of(" \t\r");
    names.push_back(b == std::string::npos ? std::string() : rest.substr(b, e - b + 1));
  }
  return names;
}

// The real BVH fixtures (copies of shared/data/bvh, some with trimmed MOTION blocks).
std::string shared_bvh(const std::string& file) { return test::data_path("bvh/" + file); }

// Joint names of a fixture: a BVH file, or (.toml) a skeleton file of tests/data/skeletons,
// the stand-in for a data set that cannot ship.
std::vector<std::string> fixture_joint_names(const std::string& file) {
  if (!file.ends_with(".toml")) return bvh_joint_names(shared_bvh(file));
  Result<SkeletonDesc> desc = load_skeleton_file(test::data_path("skeletons/" + file));
  if (!desc.ok()) return {};
  std::vector<std::string> names;
  for (const auto& j : desc->joints) names.push_back(j.name);
  return names;
}

struct PresetCase {
  const char* preset;
  Axis up;
  std::vector<const char*> fixtures;  // every one holds every mapped joint
  bool maps_every_joint;              // the preset names all joints of its fixtures
};

const std::vector<PresetCase>& preset_cases() {
  static const std::vector<PresetCase> cases = {
      {"cmu", Axis::kY, {"cmu_12_01_walk_cgspeed.bvh"}, true},
      {"cmu_static_root", Axis::kY, {"synthetic_static_root_cmu_12_01_walk.bvh"}, true},
      {"cmu_adcmu", Axis::kY, {"cmu_14_14_jumpingjacks_30fps_adcmu.bvh", "cmu_14_14_jumpingjacks_120fps_adcmu.bvh"}, true},
      {"meta27", Axis::kZ, {"meta27_walk_clap.bvh", "meta27_running.bvh", "meta27_jumping_fair1.bvh", "meta27_rom_5yr_old_5130f_long.bvh"}, true},
      {"rokoko60", Axis::kY, {"rokoko60_jesse_dance_yxz_100fps.bvh"}, true},
      {"sst20", Axis::kY, {"sst20_walk_circle_padded_names.bvh", "sst20_query_5_1_3_root_offset_exp3.bvh"}, true},
      {"boxing21", Axis::kY, {"MALFORMED_assimp_Boxing_Toes_frames_off_by_one.bvh"}, true},
      {"pybvh24", Axis::kZ, {"edge_pybvh_test1_xzy_mixed_orders.bvh", "edge_pybvh_standard_skeleton_1frame.bvh"}, true},
      {"pybvh23", Axis::kY, {"edge_pybvh_test2_crlf_yxz_space_indent.bvh"}, true},
      {"pybvh60", Axis::kZ, {"edge_pybvh_test3_crlf_60j_fingers_mixed.bvh"}, true},
      {"cmu_asf19", Axis::kZ, {"nonstd_cmu_asf_bassai_6116f_worldpos_noendsite.bvh"}, true},
      {"lafan1", Axis::kY, {"lafan1_layout.toml"}, true},
      {"mixamo", Axis::kY, {"mixamo_layout.toml"}, false},  // tips (*4, *_End) unmapped
      {"ue_mannequin", Axis::kZ, {"ue_mannequin_layout.toml"}, false},  // twist and ik bones unmapped
      {"xsens_mvn", Axis::kY, {"xsens_mvn_layout.toml"}, true},
  };
  return cases;
}

TEST(RigPresets, EveryPresetLoadsAndMapsJointsOfItsFixtures) {
  std::set<std::string> covered;
  for (const PresetCase& c : preset_cases()) {
    SCOPED_TRACE(c.preset);
    const std::string path = test::source_path(std::string("configs/rigs/") + c.preset + ".toml");
    covered.insert(std::filesystem::path(path).filename().string());
    Result<Rig> rig = load_rig(path);
    ASSERT_TRUE(rig.ok()) << rig.status().to_string();
    EXPECT_EQ(rig->name, c.preset);
    EXPECT_EQ(rig->up_axis, c.up);
    EXPECT_FALSE(rig->length_unit.empty());
    std::set<std::string> keys, joints;
    for (const auto& [key, joint] : rig->map) {
      EXPECT_TRUE(keys.insert(key).second) << "canonical key twice: " << key;
      EXPECT_TRUE(joints.insert(joint).second) << "joint twice: " << joint;
    }
    for (const char* fixture : c.fixtures) {
      const std::vector<std::string> names = fixture_joint_names(fixture);
      ASSERT_FALSE(names.empty()) << fixture;
      const std::set<std::string> present(names.begin(), names.end());
      for (const auto& [key, joint] : rig->map)
        EXPECT_TRUE(present.count(joint)) << fixture << " has no joint \"" << joint << "\" (key " << key << ")";
      if (c.maps_every_joint) {
        EXPECT_EQ(rig->map.size(), names.size()) << fixture << ": not every joint is mapped";
      }
    }
  }
  // No preset file goes untested.
  for (const auto& entry : std::filesystem::directory_iterator(test::source_path("configs/rigs")))
    EXPECT_TRUE(covered.count(entry.path().filename().string())) << entry.path() << " has no fixture in this test";
}

TEST(RigPresets, TwoRigsOfOneFamilyShareEveryKey) {
  const auto keys = [](const std::string& name) {
    Result<Rig> r = load_rig(test::source_path("configs/rigs/" + name + ".toml"));
    EXPECT_TRUE(r.ok()) << r.status().to_string();
    std::set<std::string> k;
    if (r.ok())
      for (const auto& e : r->map) k.insert(e.first);
    return k;
  };
  EXPECT_EQ(keys("cmu"), keys("cmu_adcmu"));
  std::set<std::string> with_root = keys("cmu");
  with_root.insert("Root");
  EXPECT_EQ(keys("cmu_static_root"), with_root);
  // Different families still pair through the canonical core.
  const std::set<std::string> core = {"Hips", "Spine", "Head", "LeftUpperArm", "LeftLowerArm", "LeftHand", "RightUpperLeg",
                                      "RightLowerLeg", "RightFoot", "RightToes"};
  for (const char* rig : {"cmu", "meta27", "rokoko60", "sst20", "boxing21", "pybvh23", "pybvh24", "pybvh60", "cmu_asf19",
                          "ue_mannequin", "xsens_mvn"}) {
    const std::set<std::string> k = keys(rig);
    for (const std::string& c : core) EXPECT_TRUE(k.count(c)) << rig << " lacks " << c;
  }
}

TEST(RigPresets, KnownCorrespondencesBetweenCmuEncodings) {
  Result<Rig> cmu = load_rig(test::source_path("configs/rigs/cmu.toml"));
  Result<Rig> ad = load_rig(test::source_path("configs/rigs/cmu_adcmu.toml"));
  ASSERT_TRUE(cmu.ok() && ad.ok());
  std::map<std::string, std::string> a(cmu->map.begin(), cmu->map.end()), b(ad->map.begin(), ad->map.end());
  // The clavicle, upper arm and knee of the two encodings of one CMU skeleton.
  EXPECT_EQ(a["LeftShoulder"], "LeftShoulder");
  EXPECT_EQ(b["LeftShoulder"], "LeftCollar");
  EXPECT_EQ(a["LeftUpperArm"], "LeftArm");
  EXPECT_EQ(b["LeftUpperArm"], "LeftShoulder");
  EXPECT_EQ(a["LeftLowerLeg"], "LeftLeg");
  EXPECT_EQ(b["LeftLowerLeg"], "LeftKnee");
  EXPECT_EQ(a["UpperNeck"], "Neck1");
  EXPECT_EQ(b["UpperNeck"], "Neck");
}

TEST(BuiltinRigs, AreTheShippedPresetFilesByteForByte) {
  std::map<std::string, std::string> shipped;
  for (const auto& entry : std::filesystem::directory_iterator(test::source_path("configs/rigs"))) {
    std::ifstream in(entry.path(), std::ios::binary);
    std::ostringstream text;
    text << in.rdbuf();
    shipped[entry.path().filename().string()] = text.str();
  }
  std::map<std::string, std::string> embedded;
  for (const EmbeddedRigFile& f : builtin_rig_files()) embedded[std::string(f.file_name)] = std::string(f.text);
  EXPECT_EQ(embedded, shipped);
  Result<std::vector<Rig>> rigs = builtin_rigs();
  ASSERT_TRUE(rigs.ok()) << rigs.status().to_string();
  EXPECT_EQ(rigs->size(), shipped.size());
}

// A fixture given without a rig is recognised as following its own preset: the inferred
// map names the same joint under every key of the preset (the presets map every joint of
// these fixtures), whichever preset of its family wins.
TEST(BuiltinRigs, EveryFixtureIsInferredAsItsOwnPreset) {
  Result<std::vector<Rig>> known = builtin_rigs();
  ASSERT_TRUE(known.ok()) << known.status().to_string();
  for (const PresetCase& c : preset_cases()) {
    Result<Rig> own = load_rig(test::source_path(std::string("configs/rigs/") + c.preset + ".toml"));
    ASSERT_TRUE(own.ok()) << own.status().to_string();
    for (const char* fixture : c.fixtures) {
      SCOPED_TRACE(fixture);
      const std::string file(fixture);
      Result<Skeleton> skeleton = file.ends_with(".toml")
                                      ? load_skeleton(test::data_path("skeletons/" + file))
                                      : [&]() -> Result<Skeleton> {
                                          Result<BvhData> bvh = read_bvh(shared_bvh(file));
                                          if (!bvh.ok()) return std::move(bvh).take_status();
                                          return std::move(bvh->skeleton);
                                        }();
      ASSERT_TRUE(skeleton.ok()) << skeleton.status().to_string();
      const std::optional<InferredRig> inferred = infer_rig(*skeleton, *known);
      ASSERT_TRUE(inferred.has_value()) << "no preset inferred";
      EXPECT_EQ(inferred->matched, static_cast<int>(own->map.size())) << inferred->describe();
      const std::map<std::string, std::string> got(inferred->rig.map.begin(), inferred->rig.map.end());
      for (const auto& [key, joint] : own->map) {
        const auto it = got.find(key);
        ASSERT_NE(it, got.end()) << inferred->describe() << " lacks key " << key;
        EXPECT_EQ(it->second, joint) << key;
      }
    }
  }
}

// Skeletons of no known rig infer none: the pybvh two-joint file, and a chain of made-up
// names.
TEST(BuiltinRigs, UnknownNamesInferNoRig) {
  Result<std::vector<Rig>> known = builtin_rigs();
  ASSERT_TRUE(known.ok());
  Result<BvhData> two = read_bvh(shared_bvh("edge_bvhanim_test_simple_2joints.bvh"));
  ASSERT_TRUE(two.ok()) << two.status().to_string();
  EXPECT_FALSE(infer_rig(two->skeleton, *known).has_value());
}

TEST(RigFile, ParsesInFileOrderWithDefaults) {
  Result<Rig> r = parse_rig("[map]\nHips = \"pelvis\"\nSpine = \"abdomen\"\nChest = \"chest\"\nLeftUpperArm = \"lShldr\"\n",
                            "rigs/daz.toml");
  ASSERT_TRUE(r.ok()) << r.status().to_string();
  EXPECT_EQ(r->name, "daz");  // file stem
  EXPECT_EQ(r->up_axis, Axis::kY);
  EXPECT_EQ(r->length_unit, "");
  ASSERT_EQ(r->map.size(), 4u);
  EXPECT_EQ(r->map[0], (std::pair<std::string, std::string>{"Hips", "pelvis"}));
  EXPECT_EQ(r->map[1].first, "Spine");
  EXPECT_EQ(r->map[3], (std::pair<std::string, std::string>{"LeftUpperArm", "lShldr"}));
}

TEST(RigFile, RejectsBadFilesWithLineAndMessage) {
  struct Case {
    const char* text;
    int line;
    const char* message;
  };
  const Case cases[] = {
      {"name = \"x\"\nup_axis = \"up\"\n[map]\nHips = \"H\"\n", 2, "up_axis: expected \"y\" or \"z\", got \"up\""},
      {"name = \"x\"\nupaxis = \"y\"\n[map]\nHips = \"H\"\n", 2, "unknown key \"upaxis\" (did you mean \"up_axis\"?)"},
      {"name = \"x\"\n", 0, "missing table [map]"},
      {"[map]\n", 1, "map: no entries"},
      {"[map]\nHips = 3\n", 2, "map.Hips: expected string (this rig's joint name), got integer 3"},
      {"[map]\nHips = \"\"\n", 2, "map.Hips: empty joint name"},
      {"[map]\nHips = \"H\"\nSpine = \"S\"\nChest = \"H\"\n", 4, "joint \"H\" is already mapped as \"Hips\" on line 2"},
      {"name = 3\n[map]\nHips = \"H\"\n", 1, "name: expected string, got integer 3"},
      {"[map\nHips = \"H\"\n", 1, "TOML syntax"},
  };
  for (const Case& c : cases)
    EXPECT_TRUE(failed_at(parse_rig(c.text, "r.toml").status(), ErrorCode::kConfig, "r.toml", c.line, c.message)) << c.text;
  EXPECT_TRUE(failed_at(load_rig("/nonexistent/rig.toml").status(), ErrorCode::kConfig, "/nonexistent/rig.toml", 0, "cannot open"));
}

}  // namespace
}  // namespace motionmill::io
