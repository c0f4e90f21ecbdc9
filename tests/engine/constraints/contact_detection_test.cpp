#include "engine/constraints/contact_detection.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

namespace motionmill {
namespace {

// hips -> leg -> foot -> toe (+ a mirrored leg) and a spine; ~1 unit tall, Y up.
Skeleton walker() {
  SkeletonDesc d;
  d.joints = {{"hips", "", Vec3(0, 0.9, 0), {}},        {"l_leg", "hips", Vec3(0.1, -0.45, 0), {}},
              {"l_foot", "l_leg", Vec3(0, -0.4, 0), {}}, {"l_toe", "l_foot", Vec3(0, -0.05, 0.1), {}},
              {"r_leg", "hips", Vec3(-0.1, -0.45, 0), {}}, {"r_foot", "r_leg", Vec3(0, -0.4, 0), {}},
              {"r_toe", "r_foot", Vec3(0, -0.05, 0.1), {}}, {"spine", "hips", Vec3(0, 0.3, 0), {}},
              {"head", "spine", Vec3(0, 0.2, 0), {}}};
  return std::move(build_skeleton(d)).value();
}

TEST(HysteresisSpans, KeepsLongEnoughRunsAndBridgesWithStay) {
  const std::vector<std::uint8_t> enter = {0, 1, 1, 0, 0, 1, 0, 0, 1, 1, 1, 1};
  const std::vector<std::uint8_t> stay = {0, 1, 1, 1, 0, 1, 0, 0, 1, 1, 1, 1};
  const auto spans = hysteresis_spans(enter, stay, 2);
  ASSERT_EQ(spans.size(), 2u);
  EXPECT_EQ(spans[0], (std::array<long long, 2>{1, 3}));
  EXPECT_EQ(spans[1], (std::array<long long, 2>{8, 11}));
}

// Poses in which only the left foot joint (2) moves: planted for `stance` frames of each
// `period`, then a swing that lifts it 0.1 and moves it 0.7 forward; `noise` adds white
// noise of that std per axis (keypoints from a pose estimator or a Kinect).
Poses walking_foot(const Skeleton& s, long long frames, long long period, long long stance, double noise = 0) {
  Poses p;
  p.num_joints = s.num_joints();
  p.positions.assign(static_cast<size_t>(frames * p.num_joints), Vec3(0, 0.5, 0));
  p.global_rotations.assign(p.positions.size(), Quat::Identity());
  std::mt19937_64 rng(17);
  std::normal_distribution<double> jitter(0.0, noise > 0 ? noise : 1.0);
  for (long long f = 0; f < frames; ++f) {
    const long long cycle = f / period, t = f % period;
    Vec3 x(0.1, 0.1, 0.7 * static_cast<double>(cycle));
    if (t >= stance) {
      const double ph = static_cast<double>(t - stance + 1) / static_cast<double>(period - stance);
      x.z() += 0.7 * (0.5 - 0.5 * std::cos(std::numbers::pi * ph));
      x.y() += 0.1 * std::sin(std::numbers::pi * ph);
    }
    if (noise > 0) x += Vec3(jitter(rng), jitter(rng), jitter(rng));
    p.positions[static_cast<size_t>(f * p.num_joints + 2)] = x;
  }
  return p;
}

std::vector<Constraint> plants_of(const std::vector<Constraint>& cs) {
  std::vector<Constraint> plants;
  for (const Constraint& c : cs)
    if (c.type == ConstraintType::kPlant) plants.push_back(c);
  return plants;
}

TEST(DetectContacts, FindsThePlantedPhasesOfASyntheticWalkingFoot) {
  const Skeleton s = walker();
  const double fps = 100;
  const long long frames = 400, period = 100, stance = 60;
  const Poses p = walking_foot(s, frames, period, stance);
  std::vector<JointIndex> identity = {0, 1, 2, 3, 4, 5, 6, 7, 8};
  const std::vector<JointIndex> feet = {2};
  const std::vector<Constraint> cs = detect_contacts(s, p, fps, identity, s, feet, ContactDetectionOptions{});
  int floors = 0;
  for (const Constraint& c : cs) {
    EXPECT_TRUE(c.detected);
    EXPECT_EQ(c.joints, std::vector<JointIndex>{2});
    if (c.type == ConstraintType::kFloor) {
      ++floors;
      EXPECT_EQ(c.first, 0);
      EXPECT_EQ(c.last, frames - 1);
    }
  }
  EXPECT_EQ(floors, 1);
  const std::vector<Constraint> plants = plants_of(cs);
  ASSERT_EQ(plants.size(), 4u);
  for (size_t i = 0; i < plants.size(); ++i) {
    const long long first = static_cast<long long>(i) * period, last = first + stance - 1;
    EXPECT_NEAR(static_cast<double>(plants[i].first), static_cast<double>(i == 0 ? 0 : first - 2), 3.0) << i;
    EXPECT_NEAR(static_cast<double>(plants[i].last), static_cast<double>(last), 3.0) << i;
    // Never claims a swing frame where the foot is clearly moving.
    EXPECT_LE(plants[i].last, last + 3);
  }
}

// Keypoint noise of 0.6% of the body's height (a centimetre on a person) at 30 fps: the
// speed window widens with the noise it measures, so each stance is still one plant.
TEST(DetectContacts, NoisyKeypointsStillGiveOnePlantPerStance) {
  const Skeleton s = walker();
  const double fps = 30;
  const long long frames = 240, period = 30, stance = 18;
  std::vector<JointIndex> identity = {0, 1, 2, 3, 4, 5, 6, 7, 8};
  const std::vector<JointIndex> feet = {2};
  const std::vector<Constraint> clean =
      plants_of(detect_contacts(s, walking_foot(s, frames, period, stance), fps, identity, s, feet, {}));
  const std::vector<Constraint> noisy =
      plants_of(detect_contacts(s, walking_foot(s, frames, period, stance, 0.006), fps, identity, s, feet, {}));
  ASSERT_EQ(clean.size(), 8u);
  ASSERT_EQ(noisy.size(), clean.size());
  for (size_t i = 0; i < clean.size(); ++i) {
    EXPECT_NEAR(static_cast<double>(noisy[i].first), static_cast<double>(clean[i].first), 3.0) << i;
    EXPECT_NEAR(static_cast<double>(noisy[i].last), static_cast<double>(clean[i].last), 3.0) << i;
  }
}

TEST(DetectContacts, FindsAClapBetweenTwoHands) {
  const Skeleton s = walker();
  const long long frames = 120;
  Poses p;
  p.num_joints = s.num_joints();
  p.positions.assign(static_cast<size_t>(frames * p.num_joints), Vec3::Zero());
  p.global_rotations.assign(p.positions.size(), Quat::Identity());
  for (long long f = 0; f < frames; ++f) {
    // Hands (joints 3 and 6 here) 0.6 apart, meeting (0.02 apart) over frames 50..69.
    const double gap = (f >= 50 && f < 70) ? 0.02 : 0.6;
    p.positions[static_cast<size_t>(f * p.num_joints + 3)] = Vec3(-gap / 2, 1, 0.3);
    p.positions[static_cast<size_t>(f * p.num_joints + 6)] = Vec3(gap / 2, 1, 0.3);
  }
  std::vector<JointIndex> identity = {0, 1, 2, 3, 4, 5, 6, 7, 8};
  ContactDetectionOptions opt;
  opt.feet = false;
  opt.pairs = {{3, 6}};
  const std::vector<Constraint> cs = detect_contacts(s, p, 30, identity, s, {}, opt);
  ASSERT_EQ(cs.size(), 1u);
  EXPECT_EQ(cs[0].type, ConstraintType::kTouch);
  EXPECT_EQ(cs[0].first, 50);
  EXPECT_EQ(cs[0].last, 69);
  EXPECT_FALSE(cs[0].distance.has_value());
}

TEST(GuessFootJoints, PicksTheLowestLeavesAndTheirAnkles) {
  const Skeleton s = walker();
  EXPECT_EQ(guess_foot_joints(s), (std::vector<JointIndex>{2, 3, 5, 6}));
}

}  // namespace
}  // namespace motionmill
