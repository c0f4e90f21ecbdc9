// Round trips through ArchiveWriter / ArchiveReader, and the writer's refusals.

#include <gtest/gtest.h>

#include <filesystem>

#include "io/hdf5/archive_reader.h"
#include "io/hdf5/archive_summary.h"
#include "io/hdf5/archive_writer.h"
#include "tests/io/hdf5/archive_test_helpers.h"

namespace motionmill::io {
namespace {

using test::make_archive_skeleton;
using test::make_full_clip;
using test::ScratchDir;

float f32(double v) { return static_cast<float>(v); }

void expect_vec3_f32(const Vec3& got, const Vec3& want, const std::string& what) {
  for (int k = 0; k < 3; ++k) EXPECT_EQ(got[k], f32(want[k])) << what << " component " << k;
}

// The reader gives back exactly the float32 rounding of what was written.
void expect_clip_equal_f32(const ClipRecord& got, const ClipRecord& want) {
  EXPECT_EQ(got.name, want.name);
  EXPECT_EQ(got.source, want.source);
  EXPECT_EQ(got.source_sha256, want.source_sha256);
  EXPECT_EQ(got.skeleton, want.skeleton);
  EXPECT_EQ(got.length_unit, want.length_unit);
  EXPECT_EQ(got.up_axis, want.up_axis);
  EXPECT_EQ(got.status, want.status);
  EXPECT_EQ(got.motion.fps, want.motion.fps);  // float64 attr: exact
  EXPECT_EQ(got.motion.num_joints, want.motion.num_joints);
  ASSERT_EQ(got.motion.num_frames(), want.motion.num_frames());
  for (size_t i = 0; i < want.motion.root_translations.size(); ++i)
    expect_vec3_f32(got.motion.root_translations[i], want.motion.root_translations[i], "root " + std::to_string(i));
  ASSERT_EQ(got.motion.local_rotations.size(), want.motion.local_rotations.size());
  for (size_t i = 0; i < want.motion.local_rotations.size(); ++i) {
    const Quat& g = got.motion.local_rotations[i];
    const Quat& w = want.motion.local_rotations[i];
    ASSERT_EQ(g.w(), f32(w.w())) << i;
    ASSERT_EQ(g.x(), f32(w.x())) << i;
    ASSERT_EQ(g.y(), f32(w.y())) << i;
    ASSERT_EQ(g.z(), f32(w.z())) << i;
  }
  ASSERT_EQ(got.motion.joint_translations.size(), want.motion.joint_translations.size());
  for (size_t i = 0; i < want.motion.joint_translations.size(); ++i)
    expect_vec3_f32(got.motion.joint_translations[i], want.motion.joint_translations[i], "translation");
  EXPECT_EQ(got.motion.translation_animated, want.motion.translation_animated);
  ASSERT_EQ(got.positions.size(), want.positions.size());
  for (size_t i = 0; i < want.positions.size(); ++i) expect_vec3_f32(got.positions[i], want.positions[i], "position");
  EXPECT_EQ(got.metrics, want.metrics);  // both sorted by name here
  EXPECT_EQ(got.metric_series, want.metric_series);
  ASSERT_EQ(got.constraints.size(), want.constraints.size());
  for (size_t i = 0; i < want.constraints.size(); ++i) {
    const ConstraintRecord& g = got.constraints[i];
    const ConstraintRecord& w = want.constraints[i];
    EXPECT_EQ(g.type, w.type);
    EXPECT_EQ(g.joints, w.joints);
    EXPECT_EQ(g.first, w.first);
    EXPECT_EQ(g.last, w.last);
    EXPECT_EQ(g.weight, w.weight);
    EXPECT_EQ(g.attrs, w.attrs);
    EXPECT_EQ(g.series, w.series);
  }
}

Result<ArchiveWriter> make_writer(const std::string& path, int compression = 4) {
  ArchiveOptions options;
  options.compression = compression;
  options.job_config = "[output]\narchive = \"x.h5\"\n";
  options.config_hash = "cfg1";
  return ArchiveWriter::create(path, options);
}

TEST(ArchiveRoundTrip, EverySchemaPartComesBackAtFloat32Precision) {
  ScratchDir dir;
  const std::string path = dir.path("lib.h5");
  const Skeleton skeleton = make_archive_skeleton();
  ClipRecord walk = make_full_clip("walk", skeleton, 5);
  ClipRecord still = make_full_clip("still", skeleton, 6, 3);
  still.positions.clear();
  still.motion.joint_translations.clear();
  still.motion.translation_animated.clear();
  still.constraints.clear();
  still.metric_series.clear();
  {
    Result<ArchiveWriter> writer = make_writer(path);
    ASSERT_TRUE(writer.ok()) << writer.status().to_string();
    ASSERT_TRUE(writer->write_skeleton("target", skeleton).ok());
    ASSERT_TRUE(writer->write_clip(walk).ok()) << writer->write_clip(walk).to_string();
    const Status s = writer->write_clip(still);
    ASSERT_TRUE(s.ok()) << s.to_string();
    ASSERT_TRUE(writer->write_failure({"broken", "clips/broken.bvh", "broken.bvh:12: error: bad CHANNELS"}).ok());
    EXPECT_FALSE(std::filesystem::exists(path)) << "the final name appears only at close()";
    EXPECT_TRUE(std::filesystem::exists(path + ".partial"));
    const Status closed = writer->close();
    ASSERT_TRUE(closed.ok()) << closed.to_string();
  }
  EXPECT_TRUE(std::filesystem::exists(path));
  EXPECT_FALSE(std::filesystem::exists(path + ".partial"));

  Result<ArchiveReader> reader = ArchiveReader::open(path);
  ASSERT_TRUE(reader.ok()) << reader.status().to_string();
  EXPECT_EQ(reader->clip_names(), (std::vector<std::string>{"still", "walk"}));
  EXPECT_EQ(reader->skeleton_names(), (std::vector<std::string>{"target"}));

  Result<Skeleton> back = reader->read_skeleton("target");
  ASSERT_TRUE(back.ok()) << back.status().to_string();
  ASSERT_EQ(back->num_joints(), skeleton.num_joints());
  EXPECT_EQ(back->up_axis(), Axis::kZ);
  for (JointIndex j = 0; j < skeleton.num_joints(); ++j) {
    EXPECT_EQ(back->joint_name(j), skeleton.joint_name(j));
    EXPECT_EQ(back->parent(j), skeleton.parent(j));
    expect_vec3_f32(back->offset(j), skeleton.offset(j), "offset");
    ASSERT_EQ(back->end_site(j).has_value(), skeleton.end_site(j).has_value()) << j;
    if (skeleton.end_site(j)) expect_vec3_f32(*back->end_site(j), *skeleton.end_site(j), "end site");
  }

  walk.config_hash = "cfg1";  // filled from the options
  still.config_hash = "cfg1";
  Result<ClipRecord> walk_back = reader->read_clip("walk");
  ASSERT_TRUE(walk_back.ok()) << walk_back.status().to_string();
  expect_clip_equal_f32(*walk_back, walk);
  EXPECT_EQ(walk_back->config_hash, "cfg1");
  Result<ClipRecord> still_back = reader->read_clip("still");
  ASSERT_TRUE(still_back.ok()) << still_back.status().to_string();
  expect_clip_equal_f32(*still_back, still);
  EXPECT_FALSE(still_back->motion.has_joint_translations());

  const std::vector<FailureRecord> failures = reader->failures();
  ASSERT_EQ(failures.size(), 1u);
  EXPECT_EQ(failures[0].clip, "broken");
  EXPECT_EQ(failures[0].source, "clips/broken.bvh");
  EXPECT_EQ(failures[0].error, "broken.bvh:12: error: bad CHANNELS");

  EXPECT_EQ(*reader->root_attribute("schema"), "motionmill.archive");
  EXPECT_EQ(*reader->root_attribute("schema_version"), "1");
  EXPECT_EQ(*reader->root_attribute("job_config"), "[output]\narchive = \"x.h5\"\n");
  EXPECT_EQ(reader->root_attribute("generator")->rfind("motionmill ", 0), 0u);
  const std::string created = *reader->root_attribute("created");
  ASSERT_EQ(created.size(), 20u) << created;  // 2024-05-01T12:00:00Z
  EXPECT_EQ(created[4], '-');
  EXPECT_EQ(created[10], 'T');
  EXPECT_EQ(created.back(), 'Z');
  EXPECT_FALSE(reader->root_attribute("nope").ok());
}

TEST(ArchiveRoundTrip, TranslationAnimatedIsDerivedWhenNotGiven) {
  ScratchDir dir;
  const std::string path = dir.path("lib.h5");
  const Skeleton skeleton = make_archive_skeleton();
  ClipRecord clip = make_full_clip("walk", skeleton, 5);
  clip.motion.translation_animated.clear();
  Result<ArchiveWriter> writer = make_writer(path);
  ASSERT_TRUE(writer.ok());
  ASSERT_TRUE(writer->write_skeleton("target", skeleton).ok());
  ASSERT_TRUE(writer->write_clip(clip).ok());
  ASSERT_TRUE(writer->close().ok());
  Result<ArchiveReader> reader = ArchiveReader::open(path);
  ASSERT_TRUE(reader.ok());
  Result<ClipRecord> back = reader->read_clip("walk");
  ASSERT_TRUE(back.ok()) << back.status().to_string();
  std::vector<std::uint8_t> expected(static_cast<size_t>(skeleton.num_joints()), 0);
  expected[1] = 1;  // make_random_motion animates joint 1 only
  EXPECT_EQ(back->motion.translation_animated, expected);
}

TEST(ArchiveRoundTrip, CompressionZeroAndFourReadTheSame) {
  ScratchDir dir;
  const Skeleton skeleton = make_archive_skeleton();
  const ClipRecord clip = make_full_clip("walk", skeleton, 9, 300);
  for (const int level : {0, 4}) {
    const std::string path = dir.path("lib" + std::to_string(level) + ".h5");
    Result<ArchiveWriter> writer = make_writer(path, level);
    ASSERT_TRUE(writer.ok()) << writer.status().to_string();
    ASSERT_TRUE(writer->write_skeleton("target", skeleton).ok());
    ASSERT_TRUE(writer->write_clip(clip).ok());
    ASSERT_TRUE(writer->close().ok());
  }
  Result<ArchiveReader> plain = ArchiveReader::open(dir.path("lib0.h5"));
  Result<ArchiveReader> packed = ArchiveReader::open(dir.path("lib4.h5"));
  ASSERT_TRUE(plain.ok() && packed.ok());
  Result<ClipRecord> a = plain->read_clip("walk");
  Result<ClipRecord> b = packed->read_clip("walk");
  ASSERT_TRUE(a.ok()) << a.status().to_string();
  ASSERT_TRUE(b.ok()) << b.status().to_string();
  ClipRecord expected = clip;
  expected.config_hash = "cfg1";  // filled from the options
  expect_clip_equal_f32(*a, expected);
  expect_clip_equal_f32(*b, *a);
}

TEST(ArchiveRoundTrip, SkeletonWrittenTwiceIsANoOpWhenEqualAndAnErrorWhenNot) {
  ScratchDir dir;
  const Skeleton skeleton = make_archive_skeleton();
  Result<ArchiveWriter> writer = make_writer(dir.path("lib.h5"));
  ASSERT_TRUE(writer.ok());
  ASSERT_TRUE(writer->write_skeleton("target", skeleton).ok());
  EXPECT_TRUE(writer->write_skeleton("target", skeleton).ok());
  std::vector<Vec3> offsets(skeleton.offsets().begin(), skeleton.offsets().end());
  offsets[2] += Vec3(0.0, 0.01, 0.0);
  const Status s = writer->write_skeleton("target", skeleton.with_offsets(offsets));
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.to_string().find("/skeletons/target"), std::string::npos) << s.to_string();
  EXPECT_FALSE(writer->write_skeleton("a/b", skeleton).ok());
}

TEST(ArchiveWriter, RefusesAnExistingArchiveWithoutOverwrite) {
  ScratchDir dir;
  const std::string path = dir.path("lib.h5");
  const Skeleton skeleton = make_archive_skeleton();
  {
    Result<ArchiveWriter> writer = make_writer(path);
    ASSERT_TRUE(writer.ok());
    ASSERT_TRUE(writer->write_skeleton("target", skeleton).ok());
    ASSERT_TRUE(writer->write_clip(make_full_clip("walk", skeleton, 1)).ok());
    ASSERT_TRUE(writer->close().ok());
  }
  const auto size_before = std::filesystem::file_size(path);
  Result<ArchiveWriter> refused = make_writer(path);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.status().to_string().find(path), std::string::npos);
  EXPECT_NE(refused.status().message().find("overwrite"), std::string::npos) << refused.status().to_string();
  EXPECT_EQ(std::filesystem::file_size(path), size_before);  // untouched

  ArchiveOptions options;
  options.overwrite = true;
  Result<ArchiveWriter> replacing = ArchiveWriter::create(path, options);
  ASSERT_TRUE(replacing.ok()) << replacing.status().to_string();
  // Until close() the old archive is intact under its name.
  {
    Result<ArchiveReader> old = ArchiveReader::open(path);
    ASSERT_TRUE(old.ok());
    EXPECT_EQ(old->clip_names(), (std::vector<std::string>{"walk"}));
  }
  ASSERT_TRUE(replacing->close().ok());
  Result<ArchiveReader> fresh = ArchiveReader::open(path);
  ASSERT_TRUE(fresh.ok());
  EXPECT_TRUE(fresh->clip_names().empty());
}

TEST(ArchiveWriter, RefusesALeftoverPartialWithoutResumeOrOverwrite) {
  ScratchDir dir;
  const std::string path = dir.path("lib.h5");
  {
    Result<ArchiveWriter> writer = make_writer(path);
    ASSERT_TRUE(writer.ok());
    writer->abandon();
  }
  ASSERT_TRUE(std::filesystem::exists(path + ".partial"));
  Result<ArchiveWriter> refused = make_writer(path);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.status().message().find("resume"), std::string::npos) << refused.status().to_string();
}

TEST(ArchiveWriter, RejectsBadClipsWithClearMessages) {
  ScratchDir dir;
  const std::string path = dir.path("lib.h5");
  const Skeleton skeleton = make_archive_skeleton();
  Result<ArchiveWriter> writer = make_writer(path);
  ASSERT_TRUE(writer.ok());
  ASSERT_TRUE(writer->write_skeleton("target", skeleton).ok());

  ClipRecord unknown = make_full_clip("walk", skeleton, 1);
  unknown.skeleton = "nobody";
  Status s = writer->write_clip(unknown);
  EXPECT_EQ(s.code(), ErrorCode::kNotFound);
  // Errors name the archive as the user gave it, not the .partial being written.
  EXPECT_NE(s.to_string().find("lib.h5:/clips/walk: error: "), std::string::npos) << s.to_string();
  EXPECT_NE(s.to_string().find("\"nobody\""), std::string::npos) << s.to_string();

  ClipRecord bad_quat = make_full_clip("walk", skeleton, 1);
  bad_quat.motion.rotation(3, 2).coeffs() *= 1.5;
  s = writer->write_clip(bad_quat);
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.to_string().find("frame 3"), std::string::npos) << s.to_string();
  EXPECT_NE(s.to_string().find("/clips/walk"), std::string::npos) << s.to_string();

  ClipRecord short_series = make_full_clip("walk", skeleton, 1);
  short_series.metric_series[0].second.pop_back();
  s = writer->write_clip(short_series);
  EXPECT_NE(s.to_string().find("/clips/walk/metrics/jitter"), std::string::npos) << s.to_string();

  ClipRecord short_positions = make_full_clip("walk", skeleton, 1);
  short_positions.positions.pop_back();
  EXPECT_FALSE(writer->write_clip(short_positions).ok());

  ClipRecord bad_name = make_full_clip("a/b", skeleton, 1);
  EXPECT_EQ(writer->write_clip(bad_name).code(), ErrorCode::kInvalidArgument);

  ClipRecord bad_span = make_full_clip("walk", skeleton, 1);
  bad_span.constraints[0].first = 10;
  bad_span.constraints[0].last = 2;
  EXPECT_FALSE(writer->write_clip(bad_span).ok());

  ClipRecord reserved = make_full_clip("walk", skeleton, 1);
  reserved.constraints[0].attrs.push_back({"weight", 2.0});
  EXPECT_FALSE(writer->write_clip(reserved).ok());

  // None of the refused clips left a group behind; the good one still goes in once.
  const ClipRecord good = make_full_clip("walk", skeleton, 1);
  s = writer->write_clip(good);
  ASSERT_TRUE(s.ok()) << s.to_string();
  EXPECT_FALSE(writer->write_clip(good).ok()) << "the same clip twice";
  ASSERT_TRUE(writer->close().ok());
  EXPECT_FALSE(writer->write_clip(good).ok()) << "after close";
  EXPECT_FALSE(writer->close().ok()) << "close twice";

  Result<ArchiveReader> reader = ArchiveReader::open(path);
  ASSERT_TRUE(reader.ok());
  EXPECT_EQ(reader->clip_names(), (std::vector<std::string>{"walk"}));
}

TEST(ArchiveWriter, RejectsACompressionLevelOutOfRange) {
  ScratchDir dir;
  ArchiveOptions options;
  options.compression = 10;
  Result<ArchiveWriter> writer = ArchiveWriter::create(dir.path("lib.h5"), options);
  ASSERT_FALSE(writer.ok());
  EXPECT_EQ(writer.status().code(), ErrorCode::kInvalidArgument);
  EXPECT_FALSE(std::filesystem::exists(dir.path("lib.h5.partial")));
}

TEST(ArchiveSummary, ListsRootSkeletonsClipsShapesMetricsAndFailures) {
  ScratchDir dir;
  const std::string path = dir.path("lib.h5");
  const Skeleton skeleton = make_archive_skeleton();
  {
    Result<ArchiveWriter> writer = make_writer(path);
    ASSERT_TRUE(writer.ok());
    ASSERT_TRUE(writer->write_skeleton("target", skeleton).ok());
    ASSERT_TRUE(writer->write_clip(make_full_clip("walk", skeleton, 1, 40)).ok());
    ASSERT_TRUE(writer->write_failure({"broken", "broken.bvh", "no MOTION section"}).ok());
    ASSERT_TRUE(writer->close().ok());
  }
  Result<std::string> summary = summarize_archive(path);
  ASSERT_TRUE(summary.ok()) << summary.status().to_string();
  const std::string& text = *summary;
  for (const char* needle :
       {"schema: motionmill.archive", "schema_version: 1", "target: 7 joints", "walk: status complete",
        "40 frames at 120 fps", "local_rotations  float32 [40,7,4]", "root_translation  float32 [40,3]",
        "translations  float32 [40,7,3]", "positions  float32 [40,7,3]", "metrics/jitter  float32 [40]",
        "constraints/0_touch/residual  float32 [6]", "foot_skate=0.25", "broken (broken.bvh): no MOTION section"}) {
    EXPECT_NE(text.find(needle), std::string::npos) << "missing \"" << needle << "\" in:\n" << text;
  }
}

}  // namespace
}  // namespace motionmill::io
