#include "io/positions/positions.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>

#include "io/config/skeleton_file.h"
#include "tests/common/test_util.h"
#include "tests/io/config/config_test_util.h"

namespace motionmill::io {
namespace {

using test::failed_at;
using test::ScratchDir;

// An .npy writer independent of the reader: preamble, padded dict header, raw bytes.
std::string npy_bytes(const std::string& descr, const std::string& shape, const std::string& values_bytes,
                      bool fortran = false, int major = 1) {
  std::string dict = "{'descr': '" + descr + "', 'fortran_order': " + (fortran ? "True" : "False") +
                     ", 'shape': " + shape + ", }";
  const size_t preamble = major == 1 ? 10 : 12;
  while ((preamble + dict.size() + 1) % 64 != 0) dict += ' ';
  dict += '\n';
  std::string out = "\x93NUMPY";
  out += static_cast<char>(major);
  out += '\0';
  const size_t n = dict.size();
  out += static_cast<char>(n & 0xff);
  out += static_cast<char>((n >> 8) & 0xff);
  if (major != 1) out += std::string(2, '\0');
  return out + dict + values_bytes;
}

template <class T>
std::string raw(const std::vector<T>& values) {  // little-endian host (x86/ARM)
  std::string s(values.size() * sizeof(T), '\0');
  std::memcpy(s.data(), values.data(), s.size());
  return s;
}

std::vector<double> ramp(size_t n) {
  std::vector<double> v(n);
  for (size_t i = 0; i < n; ++i) v[i] = 0.5 * static_cast<double>(i) - 3.0;
  return v;
}

TEST(Positions, ShippedNpyAndCsvHoldTheSameKnownFrames) {
  Result<PositionsData> npy = read_positions(test::data_path("positions/chain5.npy"), 5);
  Result<PositionsData> csv = read_positions(test::data_path("positions/chain5.csv"), 5);
  ASSERT_TRUE(npy.ok()) << npy.status().to_string();
  ASSERT_TRUE(csv.ok()) << csv.status().to_string();
  EXPECT_EQ(npy->num_frames, 4);
  EXPECT_EQ(npy->num_joints, 5);
  EXPECT_TRUE(npy->joint_names.empty());
  EXPECT_EQ(csv->joint_names, (std::vector<std::string>{"Base", "Link1", "Link2", "Link3", "Tip"}));
  ASSERT_EQ(npy->positions.size(), 20u);
  ASSERT_EQ(csv->positions.size(), 20u);
  for (size_t i = 0; i < 20; ++i) EXPECT_EQ(npy->positions[i], csv->positions[i]) << i;  // bit for bit
  // Frame 3: root at x = 0.3, first bone bent 30 degrees about +z.
  const Vec3& link1 = npy->positions[3 * 5 + 1];
  EXPECT_NEAR(link1.x(), 0.3 - 0.5, 1e-15);
  EXPECT_NEAR(link1.y(), std::sqrt(3.0) / 2.0, 1e-15);
  // Rigid: every frame keeps the skeleton file's bone lengths.
  Result<Skeleton> s = load_skeleton(test::data_path("positions/chain5_skeleton.toml"));
  ASSERT_TRUE(s.ok()) << s.status().to_string();
  for (long long f = 0; f < 4; ++f)
    for (int j = 1; j < 5; ++j) {
      const Vec3 bone = npy->positions[static_cast<size_t>(f * 5 + j)] - npy->positions[static_cast<size_t>(f * 5 + s->parent(j))];
      EXPECT_NEAR(bone.norm(), s->offset(j).norm(), 1e-12) << "frame " << f << " joint " << j;
    }
}

TEST(Positions, ReadsFloat32Float64RankTwoAndVersionTwo) {
  ScratchDir dir;
  const std::vector<double> v = ramp(2 * 4 * 3);
  std::vector<float> vf(v.begin(), v.end());
  const std::string f8 = dir.write("a.npy", npy_bytes("<f8", "(2, 4, 3)", raw(v)));
  const std::string f4 = dir.write("b.npy", npy_bytes("<f4", "(2, 4, 3)", raw(vf)));
  const std::string flat = dir.write("c.NPY", npy_bytes("<f8", "(2, 12)", raw(v)));
  const std::string v2 = dir.write("d.npy", npy_bytes("<f8", "(2, 4, 3)", raw(v), false, 2));
  for (const std::string& p : {f8, f4, flat, v2}) {
    Result<PositionsData> r = read_positions(p, 4);
    ASSERT_TRUE(r.ok()) << p << ": " << r.status().to_string();
    EXPECT_EQ(r->num_frames, 2);
    EXPECT_EQ(r->num_joints, 4);
    // frame 1, joint 2 = values 18..20.
    EXPECT_EQ(r->positions[6], Vec3(v[18], v[19], v[20])) << p;
  }
}

TEST(Positions, NpyRejectsWhatItCannotRead) {
  ScratchDir dir;
  const std::string data = raw(ramp(2 * 4 * 3));
  struct Case {
    std::string bytes;
    const char* message;
  };
  const Case cases[] = {
      {npy_bytes("<i4", "(2, 4, 3)", data), "dtype '<i4': expected '<f4' or '<f8'"},
      {npy_bytes(">f8", "(2, 4, 3)", data), "dtype '>f8' is big-endian"},
      {npy_bytes("<f8", "(2, 4, 3)", data, true), "fortran_order is True; expected C order"},
      {npy_bytes("<f8", "(4, 4, 2)", data), "shape (4, 4, 2): expected [frames, joints, 3]"},
      {npy_bytes("<f8", "(2, 11)", data), "shape (2, 11): expected [frames, joints*3]"},
      {npy_bytes("<f8", "(24,)", data), "shape (24,): expected [frames, joints, 3] or [frames, joints*3]"},
      {npy_bytes("<f8", "(0, 4, 3)", ""), "zero frames"},
      {npy_bytes("<f8", "(3, 4, 3)", data), "needs more than 192 bytes of data, the file has 192"},
      {npy_bytes("<f8", "(1, 4, 3)", data), "needs 96 bytes of data, the file has 192"},
      // Never trust the shape: 10^15 frames must fail on size, not on allocation.
      {npy_bytes("<f8", "(1000000000000000, 4, 3)", data), "needs more than 192 bytes"},
      {npy_bytes("<f8", "(99999999999999999999999, 4, 3)", data), "shape: expected non-negative integers"},
      {npy_bytes("<f8", "[2, 4, 3]", data), "shape: expected a tuple"},
      {"\x93NUMPZ\x01\x00\x10\x00{}", "not a NumPy .npy file"},
      {std::string("\x93NUMPY\x01\x00\xff\x7f{'descr'", 17), "header says 32767 bytes"},
      {std::string("\x93NUMPY\x04\x00\x00\x00", 10), "format version 4.0 is not supported"},
  };
  int i = 0;
  for (const Case& c : cases) {
    const std::string path = dir.write("bad" + std::to_string(i++) + ".npy", c.bytes);
    EXPECT_TRUE(failed_at(read_npy(path).status(), ErrorCode::kParse, path, 0, c.message)) << c.message;
  }
}

TEST(Positions, NpyRejectsNanAndInfNamingFrameAndJoint) {
  ScratchDir dir;
  std::vector<double> v = ramp(3 * 4 * 3);
  v[(2 * 4 + 1) * 3 + 2] = std::numeric_limits<double>::quiet_NaN();  // frame 2, joint 1, z
  const std::string nan = dir.write("nan.npy", npy_bytes("<f8", "(3, 4, 3)", raw(v)));
  const Status s = read_npy(nan).status();
  EXPECT_TRUE(failed_at(s, ErrorCode::kParse, nan, 0, "frame 2: joint 1 z is NaN: expected a finite number"));
  EXPECT_EQ(s.context().frame, 2);
  std::vector<float> vf(12, 1.0f);
  vf[4] = std::numeric_limits<float>::infinity();  // frame 0, joint 1, y
  const std::string inf = dir.write("inf.npy", npy_bytes("<f4", "(1, 12)", raw(vf)));
  EXPECT_TRUE(failed_at(read_npy(inf).status(), ErrorCode::kParse, inf, 0, "frame 0: joint 1 y is Inf"));
  // Finite but beyond any body: bone vectors of such values overflow (found by positions_fuzz).
  v = ramp(3 * 4 * 3);
  v[(1 * 4 + 3) * 3 + 1] = -1.6e222;  // frame 1, joint 3, y
  const std::string huge = dir.write("huge.npy", npy_bytes("<f8", "(3, 4, 3)", raw(v)));
  EXPECT_TRUE(failed_at(read_npy(huge).status(), ErrorCode::kParse, huge, 0, "frame 1: joint 3 y is "));
  EXPECT_NE(read_npy(huge).status().message().find("out of range (|value| > 1e+09 file units)"), std::string::npos);
}

TEST(Positions, CsvHeaderVariantsNameTheJoints) {
  ScratchDir dir;
  const std::string dots = dir.write("dots.csv", "Hips.x, Hips.y, Hips.z, Head:X,Head:Y,Head:Z\r\n1,2,3,4,5,6\r\n");
  Result<PositionsData> r = read_csv(dots);
  ASSERT_TRUE(r.ok()) << r.status().to_string();
  EXPECT_EQ(r->joint_names, (std::vector<std::string>{"Hips", "Head"}));
  EXPECT_EQ(r->positions[1], Vec3(4, 5, 6));

  const std::string plain = dir.write("plain.csv", "# comment\n\n 1.5 ,+2,-3e-2\n\n4,5,6\n");
  r = read_csv(plain);
  ASSERT_TRUE(r.ok()) << r.status().to_string();
  EXPECT_TRUE(r->joint_names.empty());
  EXPECT_EQ(r->num_frames, 2);
  EXPECT_EQ(r->num_joints, 1);
  EXPECT_EQ(r->positions[0], Vec3(1.5, 2, -0.03));
}

TEST(Positions, CsvErrorsNameLineAndColumn) {
  ScratchDir dir;
  std::string header;
  std::string row50;
  for (int j = 0; j < 17; ++j) header += std::string(j ? "," : "") + "J" + std::to_string(j) + "_x,J" + std::to_string(j) +
                                         "_y,J" + std::to_string(j) + "_z";
  for (int k = 0; k < 50; ++k) row50 += std::string(k ? "," : "") + "0";
  struct Case {
    std::string text;
    int line;
    int column;
    const char* message;
  };
  const Case cases[] = {
      {"1,2,3\n4,abc,6\n", 2, 3, "expected a number, got \"abc\""},
      {"1,2,3\n4,,6\n", 2, 3, "expected a number, got \"\""},
      {"1,2,3\n4,5,6,\n", 2, 1, "row has 4 values, expected 3"},
      {header + "\n" + row50 + "\n", 2, 1, "row has 50 values, expected 51"},
      {"1,2,3,4\n", 1, 1, "row has 4 values, expected a multiple of 3"},
      {"1,2,3\n4,nan,6\n", 2, 3, "expected a finite number, got \"nan\""},
      {"1,2,3\n4,5,-inf\n", 2, 5, "expected a finite number, got \"-inf\""},
      {"1,2,3\n4,5,1e999\n", 2, 5, "number out of range: \"1e999\""},
      {"1,2,3\n4,-1e222,6\n", 2, 3, "value \"-1e222\" is out of range (|value| > 1e+09 file units)"},
      {"Hips_x,Hips_y\n", 1, 1, "header has 2 columns, expected a multiple of 3"},
      {"Hips_x,Hips_z,Hips_y\n1,2,3\n", 1, 8, "header column \"Hips_z\": expected \"Hips_y\""},
      {"Hips_x,Head_y,Head_z\n1,2,3\n", 1, 8, "header column \"Head_y\": expected \"Hips_y\""},
      {"frame,Hips_x,Hips_y\n", 1, 1, "header column \"frame\": expected \"Joint_x\""},
      {"# only a comment\n\n", 0, 0, "no data rows"},
  };
  int i = 0;
  for (const Case& c : cases) {
    const std::string path = dir.write("bad" + std::to_string(i++) + ".csv", c.text);
    const Status s = read_csv(path).status();
    EXPECT_TRUE(failed_at(s, ErrorCode::kParse, path, c.line, c.message)) << c.text;
    EXPECT_EQ(s.context().column, c.column) << s.to_string();
  }
}

TEST(Positions, ReadPositionsChecksExtensionAndJointCount) {
  ScratchDir dir;
  const std::string csv = dir.write("x.csv", "1,2,3,4,5,6\n");
  EXPECT_TRUE(read_positions(csv, -1).ok());
  EXPECT_TRUE(failed_at(read_positions(csv, 3).status(), ErrorCode::kBadStructure, csv, 0,
                        "holds 2 joints (6 values per frame), expected 3"));
  const std::string txt = dir.write("x.txt", "1,2,3\n");
  EXPECT_TRUE(failed_at(read_positions(txt, -1).status(), ErrorCode::kUnsupported, txt, 0, "expected .npy or .csv"));
  EXPECT_TRUE(failed_at(read_positions(dir.str("missing.npy"), -1).status(), ErrorCode::kIo, dir.str("missing.npy"), 0,
                        "cannot open"));
}

}  // namespace
}  // namespace motionmill::io
