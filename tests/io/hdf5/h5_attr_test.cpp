// Attribute writes: a new attribute is created at once, an existing one is replaced (the
// status of a re-marked clip), also by a value of another type, and a failure names the
// attribute. Groups made one after another (from the one shared creation list) keep
// their attributes compact.

#include <gtest/gtest.h>
#include <hdf5.h>

#include <string>
#include <vector>

#include "io/hdf5/h5_io.h"
#include "tests/io/hdf5/archive_test_helpers.h"

namespace motionmill::io {
namespace {

class H5Attributes : public ::testing::Test {
 protected:
  void SetUp() override {
    h5::disable_auto_error_printing();
    path_ = dir_.path("attrs.h5");
    // The archive's bounds: the 1.0 format (HDF5's default) has no dense attribute storage.
    const hid_t fapl = H5Pcreate(H5P_FILE_ACCESS);
    ASSERT_GE(H5Pset_libver_bounds(fapl, H5F_LIBVER_V18, H5F_LIBVER_V110), 0);
    file_ = H5Fcreate(path_.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl);
    H5Pclose(fapl);
    ASSERT_GE(file_, 0);
  }
  void TearDown() override {
    if (file_ >= 0) H5Fclose(file_);
  }
  h5::Where where() const { return {path_, "/g"}; }

  test::ScratchDir dir_;
  std::string path_;
  hid_t file_ = -1;
};

TEST_F(H5Attributes, ANewAttributeIsWrittenAndAnExistingOneReplaced) {
  Result<H5Handle> g = h5::create_group(file_, "g", where());
  ASSERT_TRUE(g.ok()) << g.status().to_string();
  ASSERT_TRUE(h5::write_attr_string(g->get(), "status", "incomplete", where()).ok());
  ASSERT_TRUE(h5::write_attr_double(g->get(), "weight", 2.5, where()).ok());
  const Status again = h5::write_attr_string(g->get(), "status", "complete", where());
  ASSERT_TRUE(again.ok()) << again.to_string();
  Result<std::string> status = h5::read_attr_string(g->get(), "status", where());
  ASSERT_TRUE(status.ok()) << status.status().to_string();
  EXPECT_EQ(*status, "complete");
  Result<double> weight = h5::read_attr_double(g->get(), "weight", where());
  ASSERT_TRUE(weight.ok());
  EXPECT_EQ(*weight, 2.5);
  Result<std::vector<std::string>> names = h5::attr_names(g->get(), where());
  ASSERT_TRUE(names.ok());
  EXPECT_EQ(*names, (std::vector<std::string>{"status", "weight"}));
}

TEST_F(H5Attributes, AReplacementMayChangeTheType) {
  Result<H5Handle> g = h5::create_group(file_, "g", where());
  ASSERT_TRUE(g.ok());
  ASSERT_TRUE(h5::write_attr_double(g->get(), "frames", 3.0, where()).ok());
  const std::int64_t span[2] = {4, 9};
  ASSERT_TRUE(h5::write_attr_int64_array(g->get(), "frames", span, where()).ok());
  Result<std::vector<std::int64_t>> back = h5::read_attr_int64_array(g->get(), "frames", where());
  ASSERT_TRUE(back.ok()) << back.status().to_string();
  EXPECT_EQ(*back, (std::vector<std::int64_t>{4, 9}));
}

TEST_F(H5Attributes, AFailedWriteNamesTheAttribute) {
  const Status s = h5::write_attr_double(H5I_INVALID_HID, "max_residual", 1.0, where());
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.code(), ErrorCode::kHdf5);
  EXPECT_NE(s.to_string().find("max_residual"), std::string::npos) << s.to_string();
  EXPECT_NE(s.to_string().find(path_), std::string::npos) << s.to_string();
}

TEST_F(H5Attributes, GroupsMadeOneAfterAnotherKeepManyAttributesCompact) {
  for (const char* name : {"a", "b", "c"}) {
    Result<H5Handle> g = h5::create_group(file_, name, {path_, std::string("/") + name});
    ASSERT_TRUE(g.ok()) << g.status().to_string();
    for (int i = 0; i < 12; ++i)  // past HDF5's default of 8 compact attributes
      ASSERT_TRUE(h5::write_attr_double(g->get(), "m" + std::to_string(i), i, where()).ok());
    H5O_info_t info;
    ASSERT_GE(H5Oget_info2(g->get(), &info, H5O_INFO_NUM_ATTRS | H5O_INFO_META_SIZE), 0);
    EXPECT_EQ(info.num_attrs, 12u);
    // Dense storage would keep the attributes in a fractal heap, not in the header.
    EXPECT_EQ(info.meta_size.attr.heap_size, 0u) << name;
  }
}

}  // namespace
}  // namespace motionmill::io
