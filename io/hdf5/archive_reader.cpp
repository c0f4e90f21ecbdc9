#include "io/hdf5/archive_reader.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <exception>

#include "io/hdf5/archive_schema.h"
#include "io/hdf5/h5_io.h"

namespace motionmill::io {

namespace {

std::vector<std::string> split_joints(const std::string& joined) {
  std::vector<std::string> out;
  if (joined.empty()) return out;
  size_t pos = 0;
  while (true) {
    const size_t comma = joined.find(',', pos);
    out.push_back(joined.substr(pos, comma == std::string::npos ? std::string::npos : comma - pos));
    if (comma == std::string::npos) break;
    pos = comma + 1;
  }
  return out;
}

LargeVector<Vec3> to_vec3(const std::vector<float>& values) {
  LargeVector<Vec3> out(values.size() / 3);
  for (size_t i = 0; i < out.size(); ++i) out[i] = Vec3(values[3 * i], values[3 * i + 1], values[3 * i + 2]);
  return out;
}

// Attributes under `group` that are numbers, and datasets (float series), both sorted.
struct NamedValues {
  std::vector<std::pair<std::string, double>> attrs;
  std::vector<std::pair<std::string, std::vector<float>>> series;
};

Result<NamedValues> read_named_values(hid_t group, const h5::Where& where, const std::vector<std::string>& skip_attrs,
                                      long long expected_length) {
  NamedValues out;
  MOTIONMILL_ASSIGN_OR_RETURN(const std::vector<std::string> attrs, h5::attr_names(group, where));
  for (const std::string& name : attrs) {
    if (std::find(skip_attrs.begin(), skip_attrs.end(), name) != skip_attrs.end()) continue;
    MOTIONMILL_ASSIGN_OR_RETURN(const double value, h5::read_attr_double(group, name, where));
    out.attrs.emplace_back(name, value);
  }
  MOTIONMILL_ASSIGN_OR_RETURN(const std::vector<std::string> members, h5::child_names(group, where));
  for (const std::string& name : members) {
    const h5::Where at = where.child(name);
    MOTIONMILL_ASSIGN_OR_RETURN(const H5I_type_t type, h5::object_type(group, name, at));
    if (type != H5I_DATASET) continue;  // room for later schema additions
    MOTIONMILL_ASSIGN_OR_RETURN(const h5::DatasetInfo info, h5::dataset_info(group, name, at));
    if (info.dims.size() != 1 || (expected_length >= 0 && info.dims[0] != static_cast<hsize_t>(expected_length))) {
      const std::string expected = expected_length >= 0 ? "[" + std::to_string(expected_length) + "]" : "[N]";
      return h5::archive_error(ErrorCode::kBadStructure, at,
                               "shape " + h5::shape_string(info.dims) + ", expected " + expected +
                                   (expected_length >= 0 ? " (one value per frame)" : ""));
    }
    MOTIONMILL_ASSIGN_OR_RETURN(std::vector<float> values, h5::read_f32(group, name, at));
    out.series.emplace_back(name, std::move(values));
  }
  return out;
}

Result<std::vector<ConstraintRecord>> read_constraints(hid_t clip, const h5::Where& where) {
  std::vector<std::pair<long long, ConstraintRecord>> indexed;
  MOTIONMILL_ASSIGN_OR_RETURN(H5Handle group, h5::open_group(clip, "constraints", where));
  MOTIONMILL_ASSIGN_OR_RETURN(const std::vector<std::string> names, h5::child_names(group.get(), where));
  for (const std::string& name : names) {
    const h5::Where at = where.child(name);
    long long index = 0;
    const auto [end, ec] = std::from_chars(name.data(), name.data() + name.size(), index);
    if (ec != std::errc() || end == name.data() + name.size() || *end != '_')
      return h5::archive_error(ErrorCode::kBadStructure, at, "constraint group name is not \"<index>_<type>\"");
    MOTIONMILL_ASSIGN_OR_RETURN(H5Handle cg, h5::open_group(group.get(), name, at));
    ConstraintRecord c;
    MOTIONMILL_ASSIGN_OR_RETURN(c.type, h5::read_attr_string(cg.get(), "type", at));
    MOTIONMILL_ASSIGN_OR_RETURN(const std::string joints, h5::read_attr_string(cg.get(), "joints", at));
    c.joints = split_joints(joints);
    MOTIONMILL_ASSIGN_OR_RETURN(c.weight, h5::read_attr_double(cg.get(), "weight", at));
    MOTIONMILL_ASSIGN_OR_RETURN(const std::vector<std::int64_t> span, h5::read_attr_int64_array(cg.get(), "frames", at));
    if (span.size() != 2)
      return h5::archive_error(ErrorCode::kBadStructure, at,
                               "attribute \"frames\" holds " + std::to_string(span.size()) +
                                   " values, expected 2 (first, last)");
    c.first = span[0];
    c.last = span[1];
    MOTIONMILL_ASSIGN_OR_RETURN(NamedValues extra,
                                read_named_values(cg.get(), at, {"type", "joints", "weight", "frames"}, -1));
    c.attrs = std::move(extra.attrs);
    c.series = std::move(extra.series);
    indexed.emplace_back(index, std::move(c));
  }
  std::stable_sort(indexed.begin(), indexed.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<ConstraintRecord> out;
  out.reserve(indexed.size());
  for (auto& [index, c] : indexed) out.push_back(std::move(c));
  return out;
}

Result<ClipRecord> read_clip_group(hid_t file, const std::string& path, const std::string& name) {
  const h5::Where where{path, "/clips/" + name};
  MOTIONMILL_RETURN_IF_ERROR(h5::check_component_name(name, where, "clip"));
  MOTIONMILL_ASSIGN_OR_RETURN(H5Handle group, h5::open_group(file, "clips/" + name, where));
  const hid_t g = group.get();
  if (!h5::has_attr(g, "status"))
    return h5::archive_error(ErrorCode::kBadStructure, where,
                             "clip is incomplete (no status attribute: its writer was interrupted)");
  ClipRecord clip;
  clip.name = name;
  const auto optional_string = [&](const char* attr, std::string& out) -> Status {
    if (!h5::has_attr(g, attr)) return {};
    MOTIONMILL_ASSIGN_OR_RETURN(out, h5::read_attr_string(g, attr, where));
    return {};
  };
  MOTIONMILL_ASSIGN_OR_RETURN(clip.status, h5::read_attr_string(g, "status", where));
  MOTIONMILL_ASSIGN_OR_RETURN(clip.skeleton, h5::read_attr_string(g, "skeleton", where));
  MOTIONMILL_RETURN_IF_ERROR(optional_string("source", clip.source));
  MOTIONMILL_RETURN_IF_ERROR(optional_string("source_sha256", clip.source_sha256));
  MOTIONMILL_RETURN_IF_ERROR(optional_string("length_unit", clip.length_unit));
  MOTIONMILL_RETURN_IF_ERROR(optional_string("up_axis", clip.up_axis));
  MOTIONMILL_RETURN_IF_ERROR(optional_string("config_hash", clip.config_hash));
  MOTIONMILL_ASSIGN_OR_RETURN(const std::string layout, h5::read_attr_string(g, "quaternion_layout", where));
  if (layout != schema::kQuaternionLayout)
    return h5::archive_error(ErrorCode::kUnsupported, where,
                             "quaternion_layout is \"" + layout + "\", expected \"wxyz\"");
  MOTIONMILL_ASSIGN_OR_RETURN(const double fps, h5::read_attr_double(g, "fps", where));
  if (!(fps > 0.0) || !std::isfinite(fps))
    return h5::archive_error(ErrorCode::kBadStructure, where, "attribute \"fps\" must be positive and finite");
  MOTIONMILL_ASSIGN_OR_RETURN(const std::int64_t frames, h5::read_attr_int64(g, "frames", where));
  if (frames < 1 || static_cast<unsigned long long>(frames) > h5::kMaxElements)
    return h5::archive_error(ErrorCode::kBadStructure, where,
                             "attribute \"frames\" is " + std::to_string(frames) + ", expected at least 1");

  if (!h5::link_exists(file, "skeletons/" + clip.skeleton))
    return h5::archive_error(ErrorCode::kBadStructure, where,
                             "clip refers to skeleton \"" + clip.skeleton + "\", which is not in the archive");
  MOTIONMILL_ASSIGN_OR_RETURN(const Skeleton skeleton, schema::read_skeleton_group(file, path, clip.skeleton));
  const auto f = static_cast<hsize_t>(frames);
  const auto j = static_cast<hsize_t>(skeleton.num_joints());
  // Shapes first, from the metadata alone: a mismatched or hostile file never makes us
  // allocate for data we would reject.
  const auto expect_shape = [&](const std::string& dataset, const std::vector<hsize_t>& expected) -> Status {
    MOTIONMILL_ASSIGN_OR_RETURN(const h5::DatasetInfo info, h5::dataset_info(g, dataset, where.child(dataset)));
    if (info.dims != expected)
      return h5::archive_error(ErrorCode::kBadStructure, where.child(dataset),
                               "shape " + h5::shape_string(info.dims) + ", expected " + h5::shape_string(expected) +
                                   " (skeleton \"" + clip.skeleton + "\")");
    return {};
  };
  const bool has_translations = h5::link_exists(g, "translations");
  const bool has_animated = h5::link_exists(g, "translation_animated");
  const bool has_positions = h5::link_exists(g, "positions");
  MOTIONMILL_RETURN_IF_ERROR(expect_shape("root_translation", {f, 3}));
  MOTIONMILL_RETURN_IF_ERROR(expect_shape("local_rotations", {f, j, 4}));
  if (has_translations) MOTIONMILL_RETURN_IF_ERROR(expect_shape("translations", {f, j, 3}));
  if (has_animated) MOTIONMILL_RETURN_IF_ERROR(expect_shape("translation_animated", {j}));
  if (has_positions) MOTIONMILL_RETURN_IF_ERROR(expect_shape("positions", {f, j, 3}));

  Motion& motion = clip.motion;
  motion.fps = fps;
  motion.num_joints = skeleton.num_joints();
  MOTIONMILL_ASSIGN_OR_RETURN(const std::vector<float> root,
                              h5::read_f32(g, "root_translation", where.child("root_translation")));
  motion.root_translations = to_vec3(root);
  MOTIONMILL_ASSIGN_OR_RETURN(const std::vector<float> rotations,
                              h5::read_f32(g, "local_rotations", where.child("local_rotations")));
  motion.local_rotations.resize(rotations.size() / 4);
  for (size_t i = 0; i < motion.local_rotations.size(); ++i) {
    // Stored w, x, y, z; Eigen's constructor takes (w, x, y, z) too.
    motion.local_rotations[i] = Quat(rotations[4 * i], rotations[4 * i + 1], rotations[4 * i + 2], rotations[4 * i + 3]);
  }
  if (has_translations) {
    MOTIONMILL_ASSIGN_OR_RETURN(const std::vector<float> translations,
                                h5::read_f32(g, "translations", where.child("translations")));
    motion.joint_translations = to_vec3(translations);
  }
  if (has_animated) {
    MOTIONMILL_ASSIGN_OR_RETURN(motion.translation_animated,
                                h5::read_u8(g, "translation_animated", where.child("translation_animated")));
  }
  if (has_positions) {
    MOTIONMILL_ASSIGN_OR_RETURN(const std::vector<float> positions, h5::read_f32(g, "positions", where.child("positions")));
    clip.positions = to_vec3(positions);
  }
  if (Status s = validate_motion(skeleton, motion); !s.ok()) {
    s.context().file = path;
    s.context().dataset = where.object;
    return s;
  }
  if (h5::link_exists(g, "constraints")) {
    MOTIONMILL_ASSIGN_OR_RETURN(clip.constraints, read_constraints(g, where.child("constraints")));
  }
  if (h5::link_exists(g, "metrics")) {
    const h5::Where mwhere = where.child("metrics");
    MOTIONMILL_ASSIGN_OR_RETURN(H5Handle metrics, h5::open_group(g, "metrics", mwhere));
    MOTIONMILL_ASSIGN_OR_RETURN(NamedValues values, read_named_values(metrics.get(), mwhere, {}, frames));
    clip.metrics = std::move(values.attrs);
    clip.metric_series = std::move(values.series);
  }
  return clip;
}

Status internal_error(const std::string& path, const std::string& object, const std::exception& e) {
  return h5::archive_error(ErrorCode::kInternal, {path, object}, std::string("unexpected exception: ") + e.what());
}

}  // namespace

Result<ArchiveReader> ArchiveReader::open(const std::string& path) {
  h5::disable_auto_error_printing();
  const h5::Where root{path, "/"};
  ArchiveReader reader;
  reader.path_ = path;
  reader.file_ = H5Handle(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Kind::kFile);
  if (!reader.file_) return h5::hdf5_error(root, "cannot open archive");
  MOTIONMILL_RETURN_IF_ERROR(schema::check_schema(reader.file_.get(), path));
  // The top-level groups are listed once, here: a group damaged by an interrupted write is
  // an error of open, not an archive that seems empty (clip_names() and the others return
  // lists, not errors), and a dense group's listing (a child process) is not made twice.
  const auto list = [&](const char* group, std::vector<std::string>& names) -> Status {
    if (!h5::link_exists(reader.file_.get(), group)) return {};
    const h5::Where where{path, std::string("/") + group};
    MOTIONMILL_ASSIGN_OR_RETURN(H5Handle g, h5::open_group(reader.file_.get(), group, where));
    MOTIONMILL_ASSIGN_OR_RETURN(names, h5::child_names(g.get(), where));
    return {};
  };
  MOTIONMILL_RETURN_IF_ERROR(list("clips", reader.clip_names_));
  MOTIONMILL_RETURN_IF_ERROR(list("skeletons", reader.skeleton_names_));
  MOTIONMILL_RETURN_IF_ERROR(list("failures", reader.failure_names_));
  return reader;
}

std::vector<std::string> ArchiveReader::clip_names() const { return clip_names_; }

std::vector<std::string> ArchiveReader::skeleton_names() const { return skeleton_names_; }

Result<Skeleton> ArchiveReader::read_skeleton(const std::string& name) const {
  const h5::Where where{path_, "/skeletons/" + name};
  MOTIONMILL_RETURN_IF_ERROR(h5::check_component_name(name, where, "skeleton"));
  try {
    return schema::read_skeleton_group(file_.get(), path_, name);
  } catch (const std::exception& e) {
    return internal_error(path_, where.object, e);
  }
}

Result<ClipRecord> ArchiveReader::read_clip(const std::string& name) const {
  try {
    return read_clip_group(file_.get(), path_, name);
  } catch (const std::exception& e) {
    return internal_error(path_, "/clips/" + name, e);
  }
}

std::vector<FailureRecord> ArchiveReader::failures() const {
  std::vector<FailureRecord> out;
  for (const std::string& name : failure_names_) {
    const h5::Where where{path_, "/failures/" + name};
    FailureRecord record;
    record.clip = name;
    Result<H5Handle> g = h5::open_group(file_.get(), "failures/" + name, where);
    if (!g.ok()) {
      record.error = g.status().to_string();
      out.push_back(std::move(record));
      continue;
    }
    Result<std::string> source = h5::read_attr_string(g->get(), "source", where);
    Result<std::string> error = h5::read_attr_string(g->get(), "error", where);
    record.source = source.ok() ? *source : std::string();
    record.error = error.ok() ? *error : error.status().to_string();
    out.push_back(std::move(record));
  }
  return out;
}

Result<std::string> ArchiveReader::root_attribute(const std::string& name) const {
  const h5::Where root{path_, "/"};
  if (!h5::has_attr(file_.get(), name))
    return h5::archive_error(ErrorCode::kNotFound, root, "no root attribute \"" + name + "\"");
  return h5::read_attr_as_text(file_.get(), name, root);
}

}  // namespace motionmill::io
