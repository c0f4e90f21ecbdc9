// The parallel MOTION path (BvhReadOptions::parallel_min_bytes) against the serial one: the
// same bits at 1 and 2 threads, and the same messages (line, frame, joint) for late defects.
#include <gtest/gtest.h>

#include <tbb/task_arena.h>

#include <climits>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>

#include "io/bvh/bvh_reader.h"
#include "io/common/text_file.h"
#include "tests/common/test_util.h"

namespace motionmill::io {
namespace {

constexpr long long kFrames = 20'000;

// Root with 6 channels, a ZXY joint, a joint with (animated) positions; blank lines and CRLF
// rows mixed in so that line numbers and frame numbers diverge.
std::string synthetic_clip(long long frames_declared, long long rows) {
  std::string s =
      "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 90 0\n  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
      "  JOINT Spine\n  {\n    OFFSET 0 10 0\n    CHANNELS 3 Zrotation Xrotation Yrotation\n"
      "    JOINT Head\n    {\n      OFFSET 0 20 0\n      CHANNELS 6 Xposition Yposition Zposition Yrotation Xrotation Zrotation\n"
      "      End Site\n      {\n        OFFSET 0 5 0\n      }\n    }\n  }\n}\nMOTION\n";
  s += "Frames: " + std::to_string(frames_declared) + "\nFrame Time: 0.0083333\n";
  char buf[256];
  for (long long f = 0; f < rows; ++f) {
    const double t = static_cast<double>(f % 997);
    std::snprintf(buf, sizeof buf, "%.4f 90.5 %.3f %.5f -%.4f %.2f 1.5 %.6f 0 0 20.0625 %.3f 12 -7.25 %.4f",
                  t * 0.01, t * 0.02, t * 0.37, t * 0.11, t * 0.7 - 300.0, t * 0.05, t * 1e-3, t * 0.9);
    s += buf;
    s += (f % 5 == 0) ? "\r\n" : "\n";
    if (f % 1000 == 7) s += "  \t \n";  // a blank line between rows
  }
  return s;
}

BvhReadOptions serial_options() {
  BvhReadOptions o;
  o.parallel_min_bytes = LLONG_MAX;
  return o;
}

BvhReadOptions parallel_options() {
  BvhReadOptions o;
  o.parallel_min_bytes = 0;
  return o;
}

Result<BvhData> parse_with_threads(const std::string& text, int threads, const BvhReadOptions& options) {
  tbb::task_arena arena(threads);
  return arena.execute([&] { return parse_bvh(text, "long.bvh", options); });
}

// Any contiguous container (std::vector or the Motion arrays' LargeVector).
template <typename V>
bool same_bytes(const V& a, const V& b) {
  return a.size() == b.size() &&
         (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(typename V::value_type)) == 0);
}

void expect_bit_identical(const BvhData& a, const BvhData& b) {
  EXPECT_EQ(a.motion.num_frames(), b.motion.num_frames());
  EXPECT_TRUE(same_bytes(a.motion.local_rotations, b.motion.local_rotations));
  EXPECT_TRUE(same_bytes(a.motion.root_translations, b.motion.root_translations));
  EXPECT_TRUE(same_bytes(a.motion.joint_translations, b.motion.joint_translations));
  EXPECT_EQ(a.motion.translation_animated, b.motion.translation_animated);
  EXPECT_EQ(a.warnings, b.warnings);
  EXPECT_EQ(a.skeleton.up_axis(), b.skeleton.up_axis());
}

TEST(BvhParallel, OneAndTwoThreadsGiveTheSerialBits) {
  const std::string text = synthetic_clip(kFrames, kFrames);
  Result<BvhData> serial = parse_bvh(text, "long.bvh", serial_options());
  ASSERT_TRUE(serial.ok()) << serial.status().to_string();
  ASSERT_EQ(serial->motion.num_frames(), kFrames);
  ASSERT_EQ(serial->motion.translation_animated.size(), 3u);
  EXPECT_EQ(serial->motion.translation_animated[2], 1);  // Head's positions differ from its OFFSET
  for (int threads : {1, 2}) {
    SCOPED_TRACE(threads);
    Result<BvhData> par = parse_with_threads(text, threads, parallel_options());
    ASSERT_TRUE(par.ok()) << par.status().to_string();
    expect_bit_identical(*serial, *par);
  }
  // The last row is the last of the text: frame 19999 holds its values.
  EXPECT_EQ(serial->motion.root_translations.back().x(), (kFrames - 1) % 997 * 0.01);
}

// The parallel parse of `text` fails as the serial one did: the same message and code at 1
// and 2 threads.
void expect_the_serial_failure_at_any_thread_count(const std::string& text, const Status& serial) {
  for (int threads : {1, 2}) {
    SCOPED_TRACE(threads);
    Result<BvhData> par = parse_with_threads(text, threads, parallel_options());
    ASSERT_FALSE(par.ok());
    EXPECT_EQ(par.status().to_string(), serial.to_string());
    EXPECT_EQ(par.status().code(), serial.code());
  }
}

TEST(BvhParallel, ALateBadValueReportsTheSameLineAtAnyThreadCount) {
  std::string text = synthetic_clip(kFrames, kFrames);
  // Corrupt the row of frame 18'500: find its line from the end of the text.
  const long long bad_frame = 18'500;
  size_t at = text.find("Frame Time:");
  at = text.find('\n', at) + 1;
  long long frame = 0;
  while (true) {
    const size_t nl = text.find('\n', at);
    const bool blank = text.find_first_not_of(" \t\r", at) >= nl;
    if (!blank && frame++ == bad_frame) break;
    at = nl + 1;
  }
  const size_t value = text.find(' ', at) + 1;  // Yposition of the root
  text.replace(value, 4, "9x.5");
  Result<BvhData> serial = parse_bvh(text, "long.bvh", serial_options());
  ASSERT_FALSE(serial.ok());
  EXPECT_EQ(serial.status().context().frame, bad_frame);
  EXPECT_EQ(serial.status().context().joint, "Hips");
  EXPECT_GT(serial.status().context().line, bad_frame + 24);
  expect_the_serial_failure_at_any_thread_count(text, serial.status());
}

// A translation beyond BvhReadOptions::max_abs_translation late in a long clip: the same
// message (line, column, frame, joint, channel) from both paths.
TEST(BvhParallel, ALateTranslationOutOfRangeReportsTheSameLine) {
  std::string text = synthetic_clip(kFrames, kFrames);
  size_t at = text.rfind("90.5 ", text.size() - 2000);  // Hips Yposition of a late row
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 4, "9e99");
  Result<BvhData> serial = parse_bvh(text, "long.bvh", serial_options());
  ASSERT_FALSE(serial.ok());
  EXPECT_EQ(serial.status().code(), ErrorCode::kNumeric);
  EXPECT_EQ(serial.status().context().joint, "Hips");
  EXPECT_NE(serial.status().message().find("Yposition: value \"9e99\" is out of range"), std::string::npos)
      << serial.status().to_string();
  expect_the_serial_failure_at_any_thread_count(text, serial.status());
}

TEST(BvhParallel, TruncatedAndExtraRowsMatchTheSerialMessages) {
  for (const long long declared : {kFrames + 3, kFrames - 100}) {
    SCOPED_TRACE(declared);
    const std::string text = synthetic_clip(declared, kFrames);
    Result<BvhData> serial = parse_bvh(text, "long.bvh", serial_options());
    for (int threads : {1, 2}) {
      Result<BvhData> par = parse_with_threads(text, threads, parallel_options());
      ASSERT_EQ(par.ok(), serial.ok());
      if (!serial.ok()) {
        EXPECT_EQ(par.status().to_string(), serial.status().to_string());
      } else {
        ASSERT_EQ(serial->warnings.size(), 1u);
        expect_bit_identical(*serial, *par);
      }
    }
    EXPECT_EQ(serial.ok(), declared < kFrames);
  }
}

// Every shipped file (CRLF, tabs, BOMs, malformed ones) through the parallel path at 2 threads.
TEST(BvhParallel, EveryDataFileGivesTheSerialResult) {
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(test::data_path("bvh"))) {
    if (entry.path().extension() != ".bvh") continue;
    SCOPED_TRACE(entry.path().string());
    Result<std::string> text = read_file(entry.path().string());
    ASSERT_TRUE(text.ok());
    Result<BvhData> serial = parse_bvh(*text, "long.bvh", serial_options());
    Result<BvhData> par = parse_with_threads(*text, 2, parallel_options());
    ASSERT_EQ(par.ok(), serial.ok());
    if (serial.ok()) {
      expect_bit_identical(*serial, *par);
    } else {
      EXPECT_EQ(par.status().to_string(), serial.status().to_string());
    }
    ++files;
  }
  EXPECT_GE(files, 10);
}

}  // namespace
}  // namespace motionmill::io
