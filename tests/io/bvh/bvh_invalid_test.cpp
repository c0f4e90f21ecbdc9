// Every file in tests/data/bvh/invalid/ must fail with the message its .expect sidecar names:
// line 1 of the sidecar is the expected line number, line 2 a fragment of the message.

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>

#include "io/bvh/bvh_reader.h"
#include "tests/common/test_util.h"

namespace motionmill::io {
namespace {

std::vector<std::string> invalid_cases() {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(test::data_path("bvh/invalid"), ec)) {
    if (entry.path().extension() == ".bvh") names.push_back(entry.path().stem().string());
  }
  std::sort(names.begin(), names.end());
  return names;
}

class BvhInvalid : public ::testing::TestWithParam<std::string> {};

TEST_P(BvhInvalid, FailsWithFileLineAndMessage) {
  const std::string base = test::data_path("bvh/invalid/" + GetParam());
  std::ifstream expect(base + ".expect");
  ASSERT_TRUE(expect) << "missing sidecar " << base << ".expect";
  int line = 0;
  std::string fragment;
  expect >> line;
  std::getline(expect >> std::ws, fragment);
  ASSERT_GT(line, 0);
  ASSERT_FALSE(fragment.empty());

  const std::string path = base + ".bvh";
  Result<BvhData> r = read_bvh(path);
  ASSERT_FALSE(r.ok()) << "accepted an invalid file: " << path;
  const std::string text = r.status().to_string();
  EXPECT_EQ(r.status().context().file, path);
  EXPECT_EQ(r.status().context().line, line) << text;
  EXPECT_EQ(text.rfind(path + ":" + std::to_string(line) + ":", 0), 0u) << text;
  EXPECT_NE(text.find(": error: "), std::string::npos) << text;
  EXPECT_NE(text.find(fragment), std::string::npos) << text << "\n  expected to contain: " << fragment;
}

INSTANTIATE_TEST_SUITE_P(Files, BvhInvalid, ::testing::ValuesIn(invalid_cases()),
                         [](const ::testing::TestParamInfo<std::string>& param_info) { return param_info.param; });

TEST(BvhInvalidCorpus, IsPresent) { EXPECT_GE(invalid_cases().size(), 30u); }

// Every prefix of a valid file is either valid or a clean error (never a crash), and a
// truncated file is never accepted with the wrong number of frames.
TEST(BvhInvalidCorpus, EveryPrefixOfASmallFileIsHandled) {
  Result<std::string> text = [] {
    std::ifstream f(test::data_path("bvh/edge_pybvh_rotation_first_root.bvh"), std::ios::binary);
    return Result<std::string>(std::string(std::istreambuf_iterator<char>(f), {}));
  }();
  ASSERT_TRUE(text.ok());
  const std::string& full = *text;
  for (size_t n = 0; n < full.size(); ++n) {
    Result<BvhData> r = parse_bvh(std::string_view(full).substr(0, n), "prefix.bvh");
    if (r.ok()) {
      EXPECT_EQ(r->motion.num_frames(), 4) << "prefix " << n;
    } else {
      EXPECT_EQ(r.status().to_string().rfind("prefix.bvh:", 0), 0u) << r.status().to_string();
    }
  }
}

}  // namespace
}  // namespace motionmill::io
