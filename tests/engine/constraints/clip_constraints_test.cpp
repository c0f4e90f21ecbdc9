#include "engine/constraints/clip_constraints.h"

#include <gtest/gtest.h>

#include <numeric>

#include "engine/math/so3.h"
#include "engine/motion/motion.h"

namespace motionmill {
namespace {

// hips -> (l_leg -> l_foot -> l_toe), (r_leg -> r_foot -> r_toe), chest -> (l_hand, r_hand). Y up.
Skeleton body() {
  SkeletonDesc d;
  d.joints = {{"hips", "", Vec3(0, 1, 0), {}},         {"l_leg", "hips", Vec3(0.1, -0.5, 0), {}},
              {"l_foot", "l_leg", Vec3(0, -0.4, 0), {}}, {"l_toe", "l_foot", Vec3(0, -0.05, 0.1), {}},
              {"r_leg", "hips", Vec3(-0.1, -0.5, 0), {}}, {"r_foot", "r_leg", Vec3(0, -0.4, 0), {}},
              {"r_toe", "r_foot", Vec3(0, -0.05, 0.1), {}}, {"chest", "hips", Vec3(0, 0.5, 0), {}},
              {"l_hand", "chest", Vec3(0.5, 0, 0), {}},   {"r_hand", "chest", Vec3(-0.5, 0, 0), {}}};
  d.joints[3].end_site = Vec3(0, -0.05, 0.05);  // the lowest rest point: y = 0
  return std::move(build_skeleton(d)).value();
}

struct Fixture {
  Skeleton s = body();
  Motion m;
  Poses poses;
  std::vector<JointIndex> identity = std::vector<JointIndex>(10);
  ConstraintContext ctx;
  Fixture() {
    m = make_rest_motion(s, 40, 30);
    for (long long f = 0; f < 40; ++f) {
      m.root_translations[static_cast<size_t>(f)] = Vec3(0.02 * static_cast<double>(f), 1.0, 0);
      m.rotation(f, 7) = so3_exp(Vec3(0, 0.05 * static_cast<double>(f), 0));
    }
    poses = compute_poses(s, m);
    std::iota(identity.begin(), identity.end(), 0);
    ctx.target = &s;
    ctx.unconstrained_target = &poses;
    ctx.reference = &poses;
    ctx.reference_of_target = identity;
    ctx.blend_frames = 4;
  }
};

// A plant of `joint` over frames [first, last].
Constraint plant_span(JointIndex joint, long long first, long long last) {
  Constraint c;
  c.type = ConstraintType::kPlant;
  c.joints = {joint};
  c.first = first;
  c.last = last;
  return c;
}

// A floor under `joint` over frames [first, last].
Constraint floor_span(JointIndex joint, long long first, long long last) {
  Constraint c = plant_span(joint, first, last);
  c.type = ConstraintType::kFloor;
  return c;
}

// A touch of joints a and b over frames [first, last].
Constraint touch_span(JointIndex a, JointIndex b, long long first, long long last) {
  Constraint c;
  c.type = ConstraintType::kTouch;
  c.joints = {a, b};
  c.first = first;
  c.last = last;
  return c;
}

TEST(SpanRamp, EasesInAndOutSmoothly) {
  EXPECT_EQ(span_ramp(10, 10, 20, 4), 1.0);
  EXPECT_EQ(span_ramp(20, 10, 20, 4), 1.0);
  EXPECT_EQ(span_ramp(5, 10, 20, 4), 0.0);
  EXPECT_EQ(span_ramp(25, 10, 20, 4), 0.0);
  double prev = 0;
  for (long long f = 6; f <= 10; ++f) {
    const double w = span_ramp(f, 10, 20, 4);
    EXPECT_GT(w, prev) << f;
    EXPECT_DOUBLE_EQ(w, span_ramp(30 - f, 10, 20, 4)) << "symmetric " << f;
    prev = w;
  }
  // smoothstep(1 - d / 5) at d = 1..4
  EXPECT_DOUBLE_EQ(span_ramp(9, 10, 20, 4), 0.896);
  EXPECT_DOUBLE_EQ(span_ramp(6, 10, 20, 4), 0.104);
  EXPECT_DOUBLE_EQ(ease_smoothstep(0.5), 0.5);
  EXPECT_EQ(span_ramp(9, 10, 20, 0), 0.0);
}

TEST(ClipConstraints, PinRampsWeightAndTargetOutsideItsSpan) {
  Fixture fx;
  Constraint pin;
  pin.type = ConstraintType::kPin;
  pin.joints = {8};
  pin.first = 10;
  pin.last = 14;
  pin.weight = 50;
  pin.point = Vec3(1, 2, 3);
  Result<ClipConstraints> cc = ClipConstraints::build({pin}, fx.ctx);
  ASSERT_TRUE(cc.ok()) << cc.status().to_string();
  EXPECT_EQ(cc->num_frames(), 40);
  EXPECT_EQ(cc->num_active_frames(), 13);
  EXPECT_EQ(cc->max_rows(), 3);
  for (long long f = 0; f < 40; ++f) EXPECT_EQ(cc->active(f), f >= 6 && f <= 18) << f;
  for (long long f = 10; f <= 14; ++f) {
    ASSERT_EQ(cc->terms(f).size(), 1u);
    EXPECT_EQ(cc->terms(f)[0].weight, 50);
    EXPECT_EQ(cc->terms(f)[0].target, Vec3(1, 2, 3));
  }
  const FrameTerm t = cc->terms(8)[0];
  EXPECT_DOUBLE_EQ(t.ramp, span_ramp(8, 10, 14, 4));
  EXPECT_DOUBLE_EQ(t.weight, 50 * t.ramp);
  const Vec3 x = fx.poses.position(8, 8);
  EXPECT_LT((t.target - (x + t.ramp * (Vec3(1, 2, 3) - x))).norm(), 1e-15);
}

TEST(ClipConstraints, PlantHoldsTheMeanHorizontalPositionAtRestClearance) {
  Fixture fx;
  fx.ctx.floor_height = 0.25;
  Constraint plant;
  plant.type = ConstraintType::kPlant;
  plant.joints = {2};
  plant.first = 5;
  plant.last = 15;
  Result<ClipConstraints> cc = ClipConstraints::build({plant}, fx.ctx);
  ASSERT_TRUE(cc.ok()) << cc.status().to_string();
  Vec3 mean = Vec3::Zero();
  for (long long f = 5; f <= 15; ++f) mean += fx.poses.position(f, 2);
  mean /= 11;
  // l_foot rest height 0.1; lowest rest point 0 (the toe's end site): clearance 0.1.
  const Vec3 expected(mean.x(), 0.25 + 0.1, mean.z());
  for (long long f = 5; f <= 15; ++f) EXPECT_LT((cc->terms(f)[0].target - expected).norm(), 1e-12);
  const std::vector<double> clear = rest_clearances(fx.s, Axis::kY);
  EXPECT_NEAR(clear[2], 0.1, 1e-12);
  EXPECT_NEAR(clear[3], 0.05, 1e-12);
}

// A body whose rest lies along +X (the fixture's offsets turned a quarter about z) stands
// in the pose whose global rotations turn them back: its clearances there are the standing
// body's rest clearances, and a context with that pose puts a plant at them. Its own rest
// heights say nothing: the toe lies above the foot.
TEST(ClipConstraints, ClearancesOfALyingRestComeFromItsStandingPose) {
  Fixture fx;
  const Quat turn(Eigen::AngleAxisd(M_PI / 2, Vec3::UnitZ()));
  SkeletonDesc d = fx.s.to_desc();
  for (JointDesc& j : d.joints) {
    j.offset = turn * j.offset;
    if (j.end_site) j.end_site = turn * *j.end_site;
  }
  const Skeleton lying = std::move(build_skeleton(d)).value();
  const std::vector<Quat> standing(static_cast<size_t>(lying.num_joints()), turn.conjugate());
  const std::vector<double> want = rest_clearances(fx.s, Axis::kY);
  const std::vector<double> got = pose_clearances(lying, standing, Axis::kY);
  const std::vector<double> lying_rest = rest_clearances(lying, Axis::kY);
  for (size_t j = 0; j < want.size(); ++j) EXPECT_NEAR(got[j], want[j], 1e-12) << j;
  EXPECT_GT(std::abs(lying_rest[2] - want[2]), 0.05);
  // The plant of the fixture's test above, on the same poses, with the standing pose given.
  fx.ctx.target = &lying;
  fx.ctx.floor_height = 0.25;
  fx.ctx.standing_rotations = standing;
  Result<ClipConstraints> cc = ClipConstraints::build({plant_span(2, 5, 15)}, fx.ctx);
  ASSERT_TRUE(cc.ok()) << cc.status().to_string();
  EXPECT_NEAR(cc->terms(10)[0].target.y(), 0.25 + 0.1, 1e-12);
  // A pose of the wrong size is an error, not a read past its end.
  fx.ctx.standing_rotations = std::span<const Quat>(standing).first(3);
  EXPECT_FALSE(ClipConstraints::build({plant_span(2, 5, 15)}, fx.ctx).ok());
}

// A floor term keeps the joint's standing clearance times how far the reference's own
// joint dips below its planted height (an ankle at heel strike): the fixture's l_foot is
// planted at 0.1 above the floor on frames 5-15 and dips to 0.06 once, so its floor level
// is 0.06, not its rest clearance 0.1 (which pushed ankles up against their plants).
TEST(ClipConstraints, AFloorLetsAJointDipAsTheReferenceJointDoes) {
  Fixture fx;
  std::vector<Vec3> mapped(fx.poses.positions.begin(), fx.poses.positions.end());
  const auto nj = static_cast<size_t>(fx.s.num_joints());
  mapped[30 * nj + 2].y() = 0.06;
  fx.ctx.reference_mapped_positions = mapped;
  const Constraint floor = floor_span(2, 0, 39);
  Result<ClipConstraints> alone = ClipConstraints::build({floor}, fx.ctx);
  ASSERT_TRUE(alone.ok()) << alone.status().to_string();
  EXPECT_NEAR(alone->terms(20)[0].level, 0.1, 1e-12) << "no plant: the standing clearance";
  Result<ClipConstraints> cc = ClipConstraints::build({plant_span(2, 5, 15), floor}, fx.ctx);
  ASSERT_TRUE(cc.ok()) << cc.status().to_string();
  ASSERT_EQ(cc->terms(20).size(), 1u);
  EXPECT_EQ(cc->terms(20)[0].kind, TermKind::kAbove);
  EXPECT_NEAR(cc->terms(20)[0].level, 0.06, 1e-12);
  EXPECT_NEAR(cc->terms(10).back().level, 0.06, 1e-12);
}

TEST(ClipConstraints, RampsLastAtLeastBlendSecondsAtHighFrameRates) {
  EXPECT_EQ(effective_blend_frames(5, 0.1, 30), 5);
  EXPECT_EQ(effective_blend_frames(5, 0.1, 120), 12);
  EXPECT_EQ(effective_blend_frames(5, 0.0, 120), 5);
  EXPECT_EQ(effective_blend_frames(0, 0.1, 119.88), 12);
  Fixture fx;
  fx.ctx.fps = 100;  // 0.1 s = 10 frames > blend_frames = 4
  Constraint pin;
  pin.type = ConstraintType::kPin;
  pin.joints = {8};
  pin.first = 15;
  pin.last = 20;
  Result<ClipConstraints> cc = ClipConstraints::build({pin}, fx.ctx);
  ASSERT_TRUE(cc.ok()) << cc.status().to_string();
  EXPECT_EQ(cc->blend_frames(), 10);
  for (long long f = 0; f < 40; ++f) EXPECT_EQ(cc->active(f), f >= 5 && f <= 30) << f;
  fx.ctx.blend_seconds = -1;
  EXPECT_FALSE(ClipConstraints::build({pin}, fx.ctx).ok());
}

TEST(ClipConstraints, AnkleAndToePlantsHoldOneRigidFoot) {
  // A foot that slides, pitches and turns: the ankle and toe plants of one foot overlap.
  Fixture fx;
  for (long long f = 0; f < 40; ++f) {
    const double t = static_cast<double>(f);
    fx.m.rotation(f, 1) = so3_exp(Vec3(0.01 * t, 0, 0.004 * t));
    fx.m.rotation(f, 2) = so3_exp(Vec3(-0.015 * t, 0.02 * t, 0));
  }
  fx.poses = compute_poses(fx.s, fx.m);
  const Constraint ankle = plant_span(2, 8, 22), toe = plant_span(3, 14, 30);
  Result<ClipConstraints> cc = ClipConstraints::build({toe, ankle}, fx.ctx);
  ASSERT_TRUE(cc.ok()) << cc.status().to_string();
  const double bone = fx.s.offset(3).norm();
  EXPECT_NEAR((cc->plant_anchor(0) - cc->plant_anchor(1)).norm(), bone, 1e-12);
  // Independent means would not be a foot: that is what made the hard solve fail.
  Vec3 mean_ankle = Vec3::Zero(), mean_toe = Vec3::Zero();
  for (long long f = 8; f <= 22; ++f) mean_ankle += fx.poses.position(f, 2) / 15.0;
  for (long long f = 14; f <= 30; ++f) mean_toe += fx.poses.position(f, 3) / 17.0;
  EXPECT_GT(std::abs((mean_ankle - mean_toe).norm() - bone), 1e-3);
  for (long long f = 0; f < 40; ++f) {
    const auto terms = cc->terms(f);
    const FrameTerm* by_joint[4] = {nullptr, nullptr, nullptr, nullptr};
    for (const FrameTerm& t : terms) by_joint[t.joint] = &t;
    const bool any = by_joint[2] != nullptr || by_joint[3] != nullptr;
    EXPECT_EQ(any, f >= 8 - 4 && f <= 30 + 4) << f;
    if (!any) continue;
    ASSERT_TRUE(by_joint[2] != nullptr && by_joint[3] != nullptr) << "both joints of the foot, frame " << f;
    // A rigid foot on every frame, ramps included.
    EXPECT_NEAR((by_joint[2]->target - by_joint[3]->target).norm(), bone, 1e-12) << f;
    // Each joint holds its anchor over its own span.
    if (f >= 8 && f <= 22) {
      EXPECT_LT((by_joint[2]->target - cc->plant_anchor(1)).norm(), 1e-12) << f;
    }
    if (f >= 14 && f <= 30) {
      EXPECT_LT((by_joint[3]->target - cc->plant_anchor(0)).norm(), 1e-12) << f;
    }
    // The leg moves, not the pelvis: hips (the root) is the chain root of both.
    EXPECT_EQ(by_joint[2]->chain_root, 0);
    EXPECT_EQ(by_joint[3]->chain_root, 0);
  }
  // Outside the ramps: the frame is untouched.
  EXPECT_TRUE(cc->terms(2).empty());
  EXPECT_TRUE(cc->terms(36).empty());
}

// Heel off: the toe stays planted while the hips walk on, and the ankle, following the
// toe as a rigid foot, ends up beyond the leg's reach. The foot is moved into reach (the
// hard solve cannot converge otherwise), on the toe's span mostly by turning about the
// toe: the toe barely leaves its anchor, the targets stay continuous; the foot is rigid
// and in reach on the ramps too.
TEST(ClipConstraints, AFootBeyondTheLegsReachIsTurnedIntoReachAboutItsToe) {
  Fixture fx;
  for (long long f = 0; f < 40; ++f)  // a long stride: the hips move 0.04 per frame
    fx.m.root_translations[static_cast<size_t>(f)] = Vec3(0.04 * static_cast<double>(f), 1.0, 0);
  fx.poses = compute_poses(fx.s, fx.m);
  const Constraint ankle = plant_span(2, 5, 12), toe = plant_span(3, 5, 36);
  Result<ClipConstraints> cc = ClipConstraints::build({ankle, toe}, fx.ctx);
  ASSERT_TRUE(cc.ok()) << cc.status().to_string();
  const double leg = fx.s.offset(1).norm() + fx.s.offset(2).norm(), bone = fx.s.offset(3).norm();
  const Vec3 toe_anchor = cc->plant_anchor(1);
  const Vec3 foot = fx.poses.position(20, 2) - fx.poses.position(20, 3);  // the transfer's foot (constant)
  int fitted = 0;
  double toe_slide = 0, ankle_move = 0;
  Vec3 previous = Vec3::Zero();
  for (long long f = 1; f < 40; ++f) {  // the spans and their ramps
    const FrameTerm* by_joint[4] = {nullptr, nullptr, nullptr, nullptr};
    for (const FrameTerm& t : cc->terms(f)) by_joint[t.joint] = &t;
    ASSERT_TRUE(by_joint[2] != nullptr && by_joint[3] != nullptr) << f;
    const Vec3& a = by_joint[2]->target;
    const Vec3& t = by_joint[3]->target;
    const Vec3& hip = fx.poses.position(f, 0);
    EXPECT_NEAR((a - t).norm(), bone, 1e-12) << "rigid foot, frame " << f;
    EXPECT_LT((a - hip).norm(), leg) << "ankle in reach, frame " << f;
    const bool beyond = (toe_anchor + foot - hip).norm() > leg;  // where the foot as is would be
    if (beyond) {
      ++fitted;
      EXPECT_GT((a - (toe_anchor + foot)).norm(), 1e-6) << f;
    }
    if (f >= 5 && f <= 36) toe_slide = std::max(toe_slide, (t - toe_anchor).norm());
    if (f >= 17) ankle_move = std::max(ankle_move, (a - (toe_anchor + foot)).norm());
    if (f > 17 && f <= 36) {  // between the ramps: no step much larger than the hips' (0.04)
      EXPECT_LT((a - previous).norm(), 0.06) << "continuous, frame " << f;
    }
    previous = a;
  }
  EXPECT_GE(fitted, 3);
  EXPECT_GT(ankle_move, 0.01);
  EXPECT_LT(toe_slide, 0.05 * ankle_move) << "the toe moves " << toe_slide << ", the ankle " << ankle_move;
}

TEST(ClipConstraints, TouchTargetsSitAroundTheUnconstrainedMidpoint) {
  Fixture fx;
  Constraint touch = touch_span(8, 9, 0, 39);
  Result<ClipConstraints> cc = ClipConstraints::build({touch}, fx.ctx);
  ASSERT_TRUE(cc.ok()) << cc.status().to_string();
  for (long long f : {0LL, 17LL, 39LL}) {
    const auto terms = cc->terms(f);
    ASSERT_EQ(terms.size(), 2u);
    const Vec3 a = fx.poses.position(f, 8), b = fx.poses.position(f, 9);
    // Reference = the same poses: the targets are the joints themselves.
    EXPECT_LT((terms[0].target - a).norm(), 1e-12);
    EXPECT_LT((terms[1].target - b).norm(), 1e-12);
  }
  touch.distance = 0.2;
  cc = ClipConstraints::build({touch}, fx.ctx);
  ASSERT_TRUE(cc.ok());
  const Vec3 a = fx.poses.position(3, 8), b = fx.poses.position(3, 9);
  const Vec3 mid = 0.5 * (a + b), u = (b - a).normalized();
  EXPECT_LT((cc->terms(3)[0].target - (mid - 0.1 * u)).norm(), 1e-12);
  EXPECT_LT((cc->terms(3)[1].target - (mid + 0.1 * u)).norm(), 1e-12);
  // Meeting at the mapped reference point.
  std::vector<Vec3> mapped(fx.poses.positions.size());
  for (size_t i = 0; i < mapped.size(); ++i) mapped[i] = fx.poses.positions[i] + Vec3(0, 0, 1);
  fx.ctx.reference_mapped_positions = mapped;
  touch.distance = 0.0;
  touch.meet_at_reference = true;
  cc = ClipConstraints::build({touch}, fx.ctx);
  ASSERT_TRUE(cc.ok()) << cc.status().to_string();
  EXPECT_LT((cc->terms(3)[0].target - (mid + Vec3(0, 0, 1))).norm(), 1e-12);
  EXPECT_LT((cc->terms(3)[1].target - (mid + Vec3(0, 0, 1))).norm(), 1e-12);
  // Where the root map places points other than the shape map does (travel by the stride,
  // heights by the leg), the meeting point is where the body travelled to.
  fx.ctx.reference_placement = Vec3(0.5, 1.0, 2.0);
  cc = ClipConstraints::build({touch}, fx.ctx);
  ASSERT_TRUE(cc.ok()) << cc.status().to_string();
  const Vec3 placed = Vec3(0.5, 1.0, 2.0).cwiseProduct(mid + Vec3(0, 0, 1));
  EXPECT_LT((cc->terms(3)[0].target - placed).norm(), 1e-12);
  EXPECT_LT((cc->terms(3)[1].target - placed).norm(), 1e-12);
}

// The reference's distance is taken as the root mode maps the reference: on a body twice
// the reference's size (mapped positions x2) the hands are held twice as far apart. It used
// to be the raw reference distance, so a clap in centimetres was held metres apart on a
// body in metres.
TEST(ClipConstraints, TouchDistanceScalesWithTheMappedReference) {
  Fixture fx;
  std::vector<Vec3> mapped(fx.poses.positions.size());
  for (size_t i = 0; i < mapped.size(); ++i) mapped[i] = 2.0 * fx.poses.positions[i];
  fx.ctx.reference_mapped_positions = mapped;
  Constraint touch = touch_span(8, 9, 0, 39);
  Result<ClipConstraints> cc = ClipConstraints::build({touch}, fx.ctx);
  ASSERT_TRUE(cc.ok()) << cc.status().to_string();
  for (long long f : {0LL, 17LL, 39LL}) {
    const double reference = (fx.poses.position(f, 9) - fx.poses.position(f, 8)).norm();
    EXPECT_NEAR((cc->terms(f)[1].target - cc->terms(f)[0].target).norm(), 2.0 * reference, 1e-12) << f;
  }
}

// A toe held after its ankle's plant has ended (heel off): the foot keeps the transfer's
// orientation about the toe, so the toe's anchor must keep that ankle in the leg's reach
// (up to 1% of it, left to the per-frame fit) on every such frame. Judged with the toe's
// longer reach (leg + foot) alone, the ankle was left at 1.1 leg lengths from a hip that
// walks on, and the per-frame fit popped the foot when the toe let go (sst20's circle walk
// onto Mixamo: jitter_ratio 3.7 -> 7.4 with the trimmed ankle plants).
TEST(ClipConstraints, AToeHeldAfterItsHeelLiftsKeepsTheAnkleInReach) {
  Fixture fx;
  // The body walks 0.02 per frame along +z, the way its toes point, legs straight.
  Motion m = make_rest_motion(fx.s, 40, 30);
  for (long long f = 0; f < 40; ++f) m.root_translations[static_cast<size_t>(f)] = Vec3(0, 1.0, 0.02 * static_cast<double>(f));
  const Poses walk = compute_poses(fx.s, m);
  fx.ctx.unconstrained_target = &walk;
  fx.ctx.reference = &walk;
  const Constraint ankle = plant_span(2, 0, 10);
  const Constraint toe = plant_span(3, 0, 39);
  Result<ClipConstraints> cc = ClipConstraints::build({ankle, toe}, fx.ctx);
  ASSERT_TRUE(cc.ok()) << cc.status().to_string();
  const Vec3 anchor = cc->plant_anchor(1);
  const double leg = fx.s.offset(1).norm() + fx.s.offset(2).norm();
  Vec3 mean = Vec3::Zero();
  for (long long f = 0; f <= 39; ++f) mean += walk.position(f, 3) / 40.0;
  double worst = 0, worst_at_mean = 0;
  for (long long f = 11; f <= 39; ++f) {
    const Vec3 bone = walk.position(f, 2) - walk.position(f, 3);
    worst = std::max(worst, (anchor + bone - walk.position(f, 0)).norm());
    worst_at_mean = std::max(worst_at_mean, (mean + bone - walk.position(f, 0)).norm());
  }
  EXPECT_GT(worst_at_mean, 1.05 * leg);  // the premise: the toe's mean is out of reach
  EXPECT_LE(worst, 1.01 * leg + 1e-9) << worst / leg;
}

// A touch turns the arms and spine, not the pelvis, once the clip's feet are held:
// turning the pelvis swings a free foot, which its plant's ramp then pulls back at once.
TEST(ClipConstraints, ATouchLeavesThePelvisAloneWhileTheFeetAreHeld) {
  Fixture fx;
  const Constraint touch = touch_span(8, 9, 0, 39);
  Result<ClipConstraints> alone = ClipConstraints::build({touch}, fx.ctx);
  ASSERT_TRUE(alone.ok()) << alone.status().to_string();
  for (const FrameTerm& t : alone->terms(5)) EXPECT_EQ(t.chain_root, kNoParent);  // no feet: the whole body
  Constraint floor;
  floor.type = ConstraintType::kFloor;
  floor.joints = {2};
  floor.first = 0;
  floor.last = 39;
  Constraint other_floor = floor;
  other_floor.joints = {5};
  Result<ClipConstraints> held = ClipConstraints::build({touch, floor, other_floor}, fx.ctx);
  ASSERT_TRUE(held.ok()) << held.status().to_string();
  int touches = 0;
  for (const FrameTerm& t : held->terms(5)) {
    if (t.type != ConstraintType::kTouch) continue;
    ++touches;
    EXPECT_EQ(t.chain_root, 7) << "the chest, the pelvis's child above the hands";
  }
  EXPECT_EQ(touches, 2);
}

// A detected ankle plant whose reference heel rises over its last frames (heel off) ends
// where the rise passes 1% of the leg; the span's mean, and so its anchor, then stays where
// the foot stands. An explicit plant keeps the frames it was given, and a foot that slides
// flat keeps its span: that sliding is what a plant removes.
TEST(ClipConstraints, ADetectedPlantEndsWhereTheReferenceHeelRises) {
  Fixture fx;
  // The reference: the left foot standing still, then rising 0.01 per frame from frame 30.
  Motion m = make_rest_motion(fx.s, 40, 30);
  for (long long f = 0; f < 40; ++f) {
    m.root_translations[static_cast<size_t>(f)] = Vec3(0, 1.0, 0);
    if (f >= 30) m.rotation(f, 1) = so3_exp(Vec3(0.05 * static_cast<double>(f - 29), 0, 0));
  }
  const Poses reference = compute_poses(fx.s, m);
  fx.ctx.reference = &reference;
  fx.ctx.unconstrained_target = &reference;
  fx.ctx.reference_mapped_positions = std::span<const Vec3>(reference.positions.data(), reference.positions.size());
  Constraint detected = plant_span(2, 0, 39);
  detected.detected = true;
  Result<ClipConstraints> cc = ClipConstraints::build({detected}, fx.ctx);
  ASSERT_TRUE(cc.ok()) << cc.status().to_string();
  const Constraint& trimmed = cc->constraints()[0];
  EXPECT_EQ(trimmed.first, 0);
  // The ankle (0.4 below the knee joint, leg reach 0.9) turns about the knee joint l_leg:
  // it rises 0.4 (1 - cos(0.05 k)) at frame 29 + k, over 0.009 from k = 5 (frame 34).
  EXPECT_GE(trimmed.last, 30);
  EXPECT_LE(trimmed.last, 33);
  ASSERT_EQ(cc->terms(10).size(), 1u);
  const double trimmed_off = (cc->terms(10)[0].target - reference.position(0, 2)).norm();
  Constraint explicit_plant = plant_span(2, 0, 39);
  cc = ClipConstraints::build({explicit_plant}, fx.ctx);
  ASSERT_TRUE(cc.ok());
  EXPECT_EQ(cc->constraints()[0].last, 39);
  // Held through the rise, the anchor (the span's mean, lifted into reach) leaves the
  // standing foot 4x further (measured: 0.0059 trimmed).
  const double explicit_off = (cc->terms(10)[0].target - reference.position(0, 2)).norm();
  EXPECT_LT(4 * trimmed_off, explicit_off);
  // The same foot sliding flat (the whole body moving along x, the knee bent so that the
  // span's mean stays in the leg's reach) keeps every frame.
  Motion slide = make_rest_motion(fx.s, 40, 30);
  for (long long f = 0; f < 40; ++f) {
    slide.root_translations[static_cast<size_t>(f)] = Vec3(0.001 * static_cast<double>(f), 1.0, 0);
    slide.rotation(f, 1) = so3_exp(Vec3(0.5, 0, 0));
  }
  const Poses sliding = compute_poses(fx.s, slide);
  fx.ctx.reference = &sliding;
  fx.ctx.unconstrained_target = &sliding;
  fx.ctx.reference_mapped_positions = std::span<const Vec3>(sliding.positions.data(), sliding.positions.size());
  cc = ClipConstraints::build({detected}, fx.ctx);
  ASSERT_TRUE(cc.ok());
  EXPECT_EQ(cc->constraints()[0].first, 0);
  EXPECT_EQ(cc->constraints()[0].last, 39);
}

TEST(ClipConstraints, FloorIsOneSidedAtRestClearance) {
  Fixture fx;
  fx.ctx.floor_height = -1.0;
  Constraint floor;
  floor.type = ConstraintType::kFloor;
  floor.joints = {3};
  floor.first = 0;
  floor.last = 39;
  Result<ClipConstraints> cc = ClipConstraints::build({floor}, fx.ctx);
  ASSERT_TRUE(cc.ok());
  const FrameTerm& t = cc->terms(0)[0];
  EXPECT_EQ(t.kind, TermKind::kAbove);
  EXPECT_EQ(t.normal, Vec3::UnitY());
  EXPECT_NEAR(t.level, -1.0 + 0.05, 1e-12);
  EXPECT_EQ(cc->max_rows(), 1);
}

TEST(ClipConstraints, RejectsBadConstraintsWithClearMessages) {
  Fixture fx;
  Constraint c;
  c.type = ConstraintType::kTouch;
  c.joints = {8};
  Status st = ClipConstraints::build({c}, fx.ctx).status();
  EXPECT_NE(st.message().find("touch needs 2 joint(s), got 1"), std::string::npos) << st.message();
  c.joints = {8, 9};
  c.first = 30;
  c.last = 45;
  st = ClipConstraints::build({c}, fx.ctx).status();
  EXPECT_NE(st.message().find("constraint 0 (touch l_hand+r_hand frames [30, 45])"), std::string::npos) << st.message();
  EXPECT_NE(st.message().find("< 40"), std::string::npos) << st.message();
  c.last = 35;
  c.weight = -1;
  st = ClipConstraints::build({c}, fx.ctx).status();
  EXPECT_NE(st.message().find("weight"), std::string::npos) << st.message();
  c.weight = 1;
  std::vector<JointIndex> unmapped(10, kNoParent);
  fx.ctx.reference_of_target = unmapped;
  st = ClipConstraints::build({c}, fx.ctx).status();
  EXPECT_NE(st.message().find("distance = reference needs both joints mapped"), std::string::npos) << st.message();
  c.distance = 0.0;
  EXPECT_TRUE(ClipConstraints::build({c}, fx.ctx).ok());
  fx.ctx.blend_frames = -1;
  EXPECT_FALSE(ClipConstraints::build({c}, fx.ctx).ok());
  EXPECT_EQ(constraint_type_from_name("plant"), ConstraintType::kPlant);
  EXPECT_FALSE(constraint_type_from_name("glue").has_value());
}

}  // namespace
}  // namespace motionmill
