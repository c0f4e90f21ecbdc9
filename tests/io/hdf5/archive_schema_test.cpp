// The on-disk layout (DESIGN §7), checked by a reader written directly against the HDF5 C
// API, independent of ArchiveReader: attribute and dataset types, shapes, chunking,
// filters, and the w-first quaternion layout.

#include <gtest/gtest.h>
#include <hdf5.h>

#include <cmath>
#include <string>
#include <vector>

#include "io/hdf5/archive_writer.h"
#include "tests/io/hdf5/archive_test_helpers.h"

namespace motionmill::io {
namespace {

using test::make_archive_skeleton;
using test::make_full_clip;
using test::ScratchDir;

// Minimal raw-API helpers (ids are closed by hand: this reader shares nothing with the
// code under test).
std::vector<hsize_t> raw_shape(hid_t file, const char* dataset) {
  const hid_t ds = H5Dopen2(file, dataset, H5P_DEFAULT);
  EXPECT_GE(ds, 0) << dataset;
  const hid_t space = H5Dget_space(ds);
  std::vector<hsize_t> dims(static_cast<size_t>(H5Sget_simple_extent_ndims(space)));
  H5Sget_simple_extent_dims(space, dims.data(), nullptr);
  H5Sclose(space);
  H5Dclose(ds);
  return dims;
}

struct RawType {
  H5T_class_t type_class = H5T_NO_CLASS;
  size_t size = 0;
  bool variable_string = false;
  H5T_cset_t cset = H5T_CSET_ERROR;
  H5T_sign_t sign = H5T_SGN_ERROR;
};

RawType describe(hid_t type) {
  RawType t;
  t.type_class = H5Tget_class(type);
  t.size = H5Tget_size(type);
  if (t.type_class == H5T_STRING) {
    t.variable_string = H5Tis_variable_str(type) > 0;
    t.cset = H5Tget_cset(type);
  }
  if (t.type_class == H5T_INTEGER) t.sign = H5Tget_sign(type);
  return t;
}

RawType raw_attr_type(hid_t obj, const char* name) {
  const hid_t attr = H5Aopen(obj, name, H5P_DEFAULT);
  EXPECT_GE(attr, 0) << name;
  const hid_t type = H5Aget_type(attr);
  const RawType t = describe(type);
  H5Tclose(type);
  H5Aclose(attr);
  return t;
}

RawType raw_dataset_type(hid_t file, const char* dataset) {
  const hid_t ds = H5Dopen2(file, dataset, H5P_DEFAULT);
  EXPECT_GE(ds, 0) << dataset;
  const hid_t type = H5Dget_type(ds);
  const RawType t = describe(type);
  H5Tclose(type);
  H5Dclose(ds);
  return t;
}

std::string raw_string_attr(hid_t obj, const char* name) {
  const hid_t attr = H5Aopen(obj, name, H5P_DEFAULT);
  const hid_t mem = H5Tcopy(H5T_C_S1);
  H5Tset_size(mem, H5T_VARIABLE);
  H5Tset_cset(mem, H5T_CSET_UTF8);
  char* value = nullptr;
  EXPECT_GE(H5Aread(attr, mem, &value), 0) << name;
  std::string out = value ? value : "";
  H5free_memory(value);
  H5Tclose(mem);
  H5Aclose(attr);
  return out;
}

void expect_utf8_vlen(const RawType& t, const char* what) {
  EXPECT_EQ(t.type_class, H5T_STRING) << what;
  EXPECT_TRUE(t.variable_string) << what;
  EXPECT_EQ(t.cset, H5T_CSET_UTF8) << what;
}

void expect_float32(const RawType& t, const char* what) {
  EXPECT_EQ(t.type_class, H5T_FLOAT) << what;
  EXPECT_EQ(t.size, 4u) << what;
}

struct RawLayout {
  H5D_layout_t layout = H5D_LAYOUT_ERROR;
  std::vector<hsize_t> chunk;
  bool shuffle = false;
  int deflate_level = -1;  // -1 = no deflate filter
  int shuffle_index = -1, deflate_index = -1;
};

RawLayout raw_layout(hid_t file, const char* dataset) {
  RawLayout out;
  const hid_t ds = H5Dopen2(file, dataset, H5P_DEFAULT);
  const hid_t dcpl = H5Dget_create_plist(ds);
  out.layout = H5Pget_layout(dcpl);
  if (out.layout == H5D_CHUNKED) {
    hsize_t chunk[8] = {};
    const int rank = H5Pget_chunk(dcpl, 8, chunk);
    out.chunk.assign(chunk, chunk + rank);
  }
  const int num_filters = H5Pget_nfilters(dcpl);
  for (int i = 0; i < num_filters; ++i) {
    unsigned flags = 0, config = 0;
    size_t num_values = 4;
    unsigned values[4] = {};
    char name[64];
    const H5Z_filter_t id =
        H5Pget_filter2(dcpl, static_cast<unsigned>(i), &flags, &num_values, values, sizeof name, name, &config);
    if (id == H5Z_FILTER_SHUFFLE) {
      out.shuffle = true;
      out.shuffle_index = i;
    }
    if (id == H5Z_FILTER_DEFLATE) {
      out.deflate_level = num_values > 0 ? static_cast<int>(values[0]) : -2;
      out.deflate_index = i;
    }
  }
  H5Pclose(dcpl);
  H5Dclose(ds);
  return out;
}

std::vector<float> raw_floats(hid_t file, const char* dataset) {
  const std::vector<hsize_t> dims = raw_shape(file, dataset);
  size_t n = 1;
  for (const hsize_t d : dims) n *= d;
  std::vector<float> values(n);
  const hid_t ds = H5Dopen2(file, dataset, H5P_DEFAULT);
  EXPECT_GE(H5Dread(ds, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()), 0) << dataset;
  H5Dclose(ds);
  return values;
}

class ArchiveSchema : public ::testing::Test {
 protected:
  static constexpr long long kFrames = 1500;  // more than one chunk of 1024 frames

  void write_archive(int compression) {
    skeleton_ = make_archive_skeleton();
    ClipRecord clip = make_full_clip("walk", skeleton_, 3, kFrames);
    // A known, non-symmetric rotation: w, x, y, z all differ.
    known_ = Quat(0.5, 0.1, -0.3, 0.7).normalized();
    clip.motion.rotation(2, 1) = known_;
    ArchiveOptions options;
    options.compression = compression;
    options.job_config = "[solver]\nmethod = \"lm\"\n";
    options.config_hash = "abc123";
    Result<ArchiveWriter> writer = ArchiveWriter::create(path_, options);
    ASSERT_TRUE(writer.ok()) << writer.status().to_string();
    ASSERT_TRUE(writer->write_skeleton("target", skeleton_).ok());
    const Status s = writer->write_clip(clip);
    ASSERT_TRUE(s.ok()) << s.to_string();
    ASSERT_TRUE(writer->write_failure({"bad", "bad.bvh", "bad.bvh:3: error: expected ROOT"}).ok());
    ASSERT_TRUE(writer->close().ok());
    file_ = H5Fopen(path_.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    ASSERT_GE(file_, 0);
  }
  void TearDown() override {
    if (file_ >= 0) H5Fclose(file_);
  }

  ScratchDir dir_;
  std::string path_ = dir_.path("schema.h5");
  Skeleton skeleton_;
  Quat known_;
  hid_t file_ = -1;
};

TEST_F(ArchiveSchema, RootAttributesHaveTheContractTypes) {
  write_archive(4);
  expect_utf8_vlen(raw_attr_type(file_, "schema"), "schema");
  EXPECT_EQ(raw_string_attr(file_, "schema"), "motionmill.archive");
  const RawType version = raw_attr_type(file_, "schema_version");
  EXPECT_EQ(version.type_class, H5T_INTEGER);
  EXPECT_EQ(version.size, 4u);
  EXPECT_EQ(version.sign, H5T_SGN_2);
  int value = 0;
  const hid_t attr = H5Aopen(file_, "schema_version", H5P_DEFAULT);
  H5Aread(attr, H5T_NATIVE_INT, &value);
  H5Aclose(attr);
  EXPECT_EQ(value, 1);
  for (const char* name : {"generator", "job_config", "created"}) expect_utf8_vlen(raw_attr_type(file_, name), name);
  EXPECT_EQ(raw_string_attr(file_, "job_config"), "[solver]\nmethod = \"lm\"\n");
}

TEST_F(ArchiveSchema, SkeletonDatasetsHaveTheContractTypesAndShapes) {
  write_archive(4);
  const auto j = static_cast<hsize_t>(skeleton_.num_joints());
  expect_utf8_vlen(raw_dataset_type(file_, "/skeletons/target/names"), "names");
  EXPECT_EQ(raw_shape(file_, "/skeletons/target/names"), (std::vector<hsize_t>{j}));
  const RawType parents = raw_dataset_type(file_, "/skeletons/target/parents");
  EXPECT_EQ(parents.type_class, H5T_INTEGER);
  EXPECT_EQ(parents.size, 4u);
  EXPECT_EQ(raw_shape(file_, "/skeletons/target/parents"), (std::vector<hsize_t>{j}));
  expect_float32(raw_dataset_type(file_, "/skeletons/target/offsets"), "offsets");
  EXPECT_EQ(raw_shape(file_, "/skeletons/target/offsets"), (std::vector<hsize_t>{j, 3}));
  expect_float32(raw_dataset_type(file_, "/skeletons/target/end_sites"), "end_sites");
  const std::vector<float> ends = raw_floats(file_, "/skeletons/target/end_sites");
  for (JointIndex k = 0; k < skeleton_.num_joints(); ++k) {
    const auto& site = skeleton_.end_site(k);
    EXPECT_EQ(std::isnan(ends[3 * static_cast<size_t>(k)]), !site.has_value()) << "joint " << k;
  }
  const hid_t g = H5Gopen2(file_, "/skeletons/target", H5P_DEFAULT);
  EXPECT_EQ(raw_string_attr(g, "up_axis"), "z");
  H5Gclose(g);
}

TEST_F(ArchiveSchema, ClipAttributesAndDatasetsHaveTheContractTypesShapesAndFilters) {
  write_archive(6);
  const auto j = static_cast<hsize_t>(skeleton_.num_joints());
  const auto f = static_cast<hsize_t>(kFrames);
  const hid_t clip = H5Gopen2(file_, "/clips/walk", H5P_DEFAULT);
  ASSERT_GE(clip, 0);
  for (const char* name : {"source", "source_sha256", "skeleton", "length_unit", "up_axis", "quaternion_layout",
                           "status", "config_hash"})
    expect_utf8_vlen(raw_attr_type(clip, name), name);
  EXPECT_EQ(raw_string_attr(clip, "quaternion_layout"), "wxyz");
  EXPECT_EQ(raw_string_attr(clip, "status"), "complete");
  EXPECT_EQ(raw_string_attr(clip, "config_hash"), "abc123");
  const RawType fps = raw_attr_type(clip, "fps");
  EXPECT_EQ(fps.type_class, H5T_FLOAT);
  EXPECT_EQ(fps.size, 8u);
  const RawType frames = raw_attr_type(clip, "frames");
  EXPECT_EQ(frames.type_class, H5T_INTEGER);
  EXPECT_EQ(frames.size, 8u);
  H5Gclose(clip);

  struct Expected {
    const char* path;
    std::vector<hsize_t> shape;
  };
  const std::vector<Expected> datasets = {
      {"/clips/walk/root_translation", {f, 3}},      {"/clips/walk/local_rotations", {f, j, 4}},
      {"/clips/walk/translations", {f, j, 3}},       {"/clips/walk/positions", {f, j, 3}},
      {"/clips/walk/metrics/jitter", {f}},           {"/clips/walk/constraints/0_touch/residual", {6}},
  };
  for (const Expected& e : datasets) {
    SCOPED_TRACE(e.path);
    expect_float32(raw_dataset_type(file_, e.path), e.path);
    EXPECT_EQ(raw_shape(file_, e.path), e.shape);
    const RawLayout layout = raw_layout(file_, e.path);
    ASSERT_EQ(layout.layout, H5D_CHUNKED);
    std::vector<hsize_t> chunk = e.shape;
    chunk[0] = std::min<hsize_t>(chunk[0], 1024);
    EXPECT_EQ(layout.chunk, chunk);
    EXPECT_TRUE(layout.shuffle);
    EXPECT_EQ(layout.deflate_level, 6);
    EXPECT_LT(layout.shuffle_index, layout.deflate_index) << "shuffle must run before deflate";
  }
  const RawType animated = raw_dataset_type(file_, "/clips/walk/translation_animated");
  EXPECT_EQ(animated.type_class, H5T_INTEGER);
  EXPECT_EQ(animated.size, 1u);
  EXPECT_EQ(animated.sign, H5T_SGN_NONE);
  EXPECT_EQ(raw_shape(file_, "/clips/walk/translation_animated"), (std::vector<hsize_t>{j}));
}

TEST_F(ArchiveSchema, QuaternionsAreStoredWFirst) {
  write_archive(4);
  const std::vector<float> q = raw_floats(file_, "/clips/walk/local_rotations");
  const size_t at = (2 * static_cast<size_t>(skeleton_.num_joints()) + 1) * 4;  // frame 2, joint 1
  EXPECT_EQ(q[at + 0], static_cast<float>(known_.w()));
  EXPECT_EQ(q[at + 1], static_cast<float>(known_.x()));
  EXPECT_EQ(q[at + 2], static_cast<float>(known_.y()));
  EXPECT_EQ(q[at + 3], static_cast<float>(known_.z()));
}

TEST_F(ArchiveSchema, ConstraintsMetricsAndFailuresHaveTheContractAttributes) {
  write_archive(4);
  const hid_t c = H5Gopen2(file_, "/clips/walk/constraints/0_touch", H5P_DEFAULT);
  ASSERT_GE(c, 0);
  EXPECT_EQ(raw_string_attr(c, "type"), "touch");
  EXPECT_EQ(raw_string_attr(c, "joints"), "j3,j5");
  const RawType weight = raw_attr_type(c, "weight");
  EXPECT_EQ(weight.type_class, H5T_FLOAT);
  EXPECT_EQ(weight.size, 8u);
  const hid_t attr = H5Aopen(c, "frames", H5P_DEFAULT);
  const hid_t space = H5Aget_space(attr);
  EXPECT_EQ(H5Sget_simple_extent_npoints(space), 2);
  long long span[2] = {};
  H5Aread(attr, H5T_NATIVE_LLONG, span);
  EXPECT_EQ(span[0], 4);
  EXPECT_EQ(span[1], 9);
  H5Sclose(space);
  H5Aclose(attr);
  H5Gclose(c);
  EXPECT_GT(H5Lexists(file_, "/clips/walk/constraints/1_plant", H5P_DEFAULT), 0);

  const hid_t m = H5Gopen2(file_, "/clips/walk/metrics", H5P_DEFAULT);
  const RawType skate = raw_attr_type(m, "foot_skate");
  EXPECT_EQ(skate.type_class, H5T_FLOAT);
  EXPECT_EQ(skate.size, 8u);
  H5Gclose(m);

  const hid_t failure = H5Gopen2(file_, "/failures/bad", H5P_DEFAULT);
  ASSERT_GE(failure, 0);
  expect_utf8_vlen(raw_attr_type(failure, "error"), "error");
  EXPECT_EQ(raw_string_attr(failure, "error"), "bad.bvh:3: error: expected ROOT");
  EXPECT_EQ(raw_string_attr(failure, "source"), "bad.bvh");
  H5Gclose(failure);
}

TEST_F(ArchiveSchema, CompressionZeroIsChunkedWithoutFilters) {
  write_archive(0);
  const RawLayout layout = raw_layout(file_, "/clips/walk/local_rotations");
  EXPECT_EQ(layout.layout, H5D_CHUNKED);
  EXPECT_FALSE(layout.shuffle);
  EXPECT_EQ(layout.deflate_level, -1);
}

}  // namespace
}  // namespace motionmill::io
