// Rig inference: which known preset a skeleton given without a rig follows.

#include "engine/rig/rig_inference.h"

#include <gtest/gtest.h>

#include <cctype>

#include "tests/engine/retarget/humanoid_fixture.h"

namespace motionmill {
namespace {

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// The 21-joint canonical humanoid under a studio's names: prefix + lower-case name.
Skeleton studio_humanoid(const std::string& prefix, const std::string& renamed_from = "",
                         const std::string& renamed_to = "") {
  SkeletonDesc d = test::humanoid_desc();
  const auto studio = [&](const std::string& name) {
    if (name.empty()) return name;
    return prefix + (name == renamed_from ? renamed_to : lower(name));
  };
  for (JointDesc& j : d.joints) {
    j.name = studio(j.name);
    j.parent = studio(j.parent);
  }
  return test::build_or_die(d);
}

// A preset mapping canonical keys to "st:" + lower-case key.
Rig studio_rig(const std::string& name, const std::vector<std::string>& keys) {
  Rig rig;
  rig.name = name;
  for (const std::string& k : keys) rig.map.emplace_back(k, "st:" + lower(k));
  return rig;
}

std::vector<std::string> humanoid_keys() {
  std::vector<std::string> keys;
  for (const JointDesc& j : test::humanoid_desc().joints) keys.push_back(j.name);
  return keys;
}

TEST(InferRig, APresetNamingEveryBodyKeyFitsUnderTheSkeletonsNames) {
  const Skeleton s = studio_humanoid("st:");
  const std::vector<Rig> known = {studio_rig("studio", humanoid_keys())};
  const std::optional<InferredRig> r = infer_rig(s, known);
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->rig.name, "studio");
  EXPECT_EQ(r->matched, 21);
  EXPECT_EQ(r->listed, 21);
  EXPECT_EQ(r->describe(), "studio (21 of 21 entries)");
  ASSERT_EQ(r->rig.map.size(), 21u);
  EXPECT_EQ(r->rig.map[0], (std::pair<std::string, std::string>("Hips", "st:hips")));
  for (const auto& [key, joint] : r->rig.map) EXPECT_TRUE(s.find(joint).has_value()) << key << " -> " << joint;
}

TEST(InferRig, EntriesNamingNoJointAreDroppedNotFatal) {
  std::vector<std::string> keys = humanoid_keys();
  keys.push_back("LeftThumbProximal");  // the file has no fingers
  const std::optional<InferredRig> r = infer_rig(studio_humanoid("st:"), std::vector<Rig>{studio_rig("studio", keys)});
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->listed, 22);
  EXPECT_EQ(r->matched, 21);
}

TEST(InferRig, ABodyKeyNamingNoJointRulesThePresetOut) {
  // Everything but the head matches: a preset that does not describe the body is no fit,
  // however many other names it shares.
  const Skeleton s = studio_humanoid("st:", "Head", "skull");
  EXPECT_FALSE(infer_preset(s, std::vector<Rig>{studio_rig("studio", humanoid_keys())}).has_value());
}

TEST(InferRig, APresetListingFewBodyKeysIsNoFit) {
  // Hips, Head and one leg: 5 body keys, under the 8 a fit needs.
  const Rig few = studio_rig("few", {"Hips", "Spine", "Chest", "Head", "LeftUpperLeg", "LeftLowerLeg", "LeftFoot"});
  EXPECT_FALSE(infer_preset(studio_humanoid("st:"), std::vector<Rig>{few}).has_value());
}

TEST(InferRig, ThePresetNamingMoreJointsWinsInEitherOrder) {
  const std::vector<std::string> body = {"Hips",          "Head",          "LeftUpperLeg", "LeftLowerLeg",
                                         "LeftFoot",      "RightUpperLeg", "RightLowerLeg", "RightFoot",
                                         "LeftUpperArm",  "LeftLowerArm",  "LeftHand",      "RightUpperArm",
                                         "RightLowerArm", "RightHand"};
  const Rig body_only = studio_rig("body_only", body), full = studio_rig("full", humanoid_keys());
  const Skeleton s = studio_humanoid("st:");
  const std::optional<InferredRig> a = infer_rig(s, std::vector<Rig>{body_only, full});
  const std::optional<InferredRig> b = infer_rig(s, std::vector<Rig>{full, body_only});
  ASSERT_TRUE(a && b);
  EXPECT_EQ(a->rig.name, "full");
  EXPECT_EQ(b->rig.name, "full");
  // Alone, the body keys fit: 14 of 14.
  const std::optional<InferredRig> alone = infer_rig(s, std::vector<Rig>{body_only});
  ASSERT_TRUE(alone.has_value());
  EXPECT_EQ(alone->matched, 14);
}

TEST(InferRig, AnotherNamespacePrefixStillFits) {
  // Exporters number the prefix per character (mixamorig1:): the map takes the file's names.
  const Skeleton s = studio_humanoid("st7:");
  const std::optional<InferredRig> r = infer_rig(s, std::vector<Rig>{studio_rig("studio", humanoid_keys())});
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->matched, 21);
  EXPECT_EQ(r->rig.map[0].second, "st7:hips");
}

TEST(InferRig, NoKnownRigsInferNothing) {
  EXPECT_FALSE(infer_preset(studio_humanoid("st:"), std::span<const Rig>()).has_value());
}

}  // namespace
}  // namespace motionmill
