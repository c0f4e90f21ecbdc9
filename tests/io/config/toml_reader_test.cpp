#include "io/config/toml_reader.h"

#include <gtest/gtest.h>

#include <cmath>

namespace motionmill::io {
namespace {

TEST(TomlReader, EditDistanceCountsTyposAndTranspositions) {
  EXPECT_EQ(edit_distance("", ""), 0);
  EXPECT_EQ(edit_distance("lambda", "lambda"), 0);
  EXPECT_EQ(edit_distance("lamda", "lambda"), 1);      // deletion
  EXPECT_EQ(edit_distance("dampnig", "damping"), 1);   // transposition
  EXPECT_EQ(edit_distance("kitten", "sitting"), 3);
  EXPECT_EQ(edit_distance("abc", ""), 3);
}

TEST(TomlReader, ClosestMatchOnlySuggestsLikelyTypos) {
  const std::vector<std::string> keys = {"method", "mode", "lambda", "max_iterations", "tolerance", "blend_frames"};
  EXPECT_EQ(closest_match("lamda", keys), "lambda");
  EXPECT_EQ(closest_match("Mode", keys), "mode");  // case does not count
  EXPECT_EQ(closest_match("tolerence", keys), "tolerance");
  EXPECT_EQ(closest_match("colour", keys), "");
  EXPECT_EQ(closest_match("x", keys), "");
}

TEST(TomlReader, FormatDoubleRoundTrips) {
  for (double v : {0.0, 1.0, -2.5, 0.1, 1.0 / 3.0, 1e-300, 6.02214076e23, -0.0}) {
    const std::string s = format_double(v);
    EXPECT_EQ(std::stod(s), v) << s;
    EXPECT_NE(s.find_first_of(".eE"), std::string::npos) << s << " would read back as a TOML integer";
  }
}

TEST(TomlReader, DescribesNodesForMessages) {
  Result<toml::table> t = parse_toml("s = \"ten\"\ni = 10\nf = 2.5\nb = true\na = [1]\n[t]\n", "x.toml");
  ASSERT_TRUE(t.ok());
  EXPECT_EQ(describe_node(*t->get("s")), "string \"ten\"");
  EXPECT_EQ(describe_node(*t->get("i")), "integer 10");
  EXPECT_EQ(describe_node(*t->get("f")), "float 2.5");
  EXPECT_EQ(describe_node(*t->get("b")), "boolean true");
  EXPECT_EQ(describe_node(*t->get("a")), "array");
  EXPECT_EQ(describe_node(*t->get("t")), "table");
}

}  // namespace
}  // namespace motionmill::io
