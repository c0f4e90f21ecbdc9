#include "io/hdf5/archive_schema.h"

#include <cmath>

namespace motionmill::io::schema {

const char* axis_name(Axis axis) {
  switch (axis) {
    case Axis::kX: return "x";
    case Axis::kY: return "y";
    case Axis::kZ: return "z";
  }
  return "y";
}

Result<Axis> parse_axis(const std::string& text, const h5::Where& where, const std::string& attr_name) {
  if (text == "x") return Axis::kX;
  if (text == "y") return Axis::kY;
  if (text == "z") return Axis::kZ;
  return h5::archive_error(ErrorCode::kBadStructure, where,
                           "attribute \"" + attr_name + "\" is \"" + text + "\", expected \"x\", \"y\" or \"z\"");
}

Status check_schema(hid_t file, const std::string& path) {
  const h5::Where root{path, "/"};
  if (!h5::has_attr(file, "schema"))
    return h5::archive_error(ErrorCode::kBadStructure, root,
                             "not a motionmill archive (no \"schema\" attribute on the root group)");
  MOTIONMILL_ASSIGN_OR_RETURN(const std::string name, h5::read_attr_string(file, "schema", root));
  if (name != kSchemaName)
    return h5::archive_error(ErrorCode::kBadStructure, root,
                             "schema is \"" + name + "\", expected \"" + kSchemaName + "\"");
  MOTIONMILL_ASSIGN_OR_RETURN(const std::int64_t version, h5::read_attr_int64(file, "schema_version", root));
  if (version > kSchemaVersion)
    return h5::archive_error(ErrorCode::kUnsupported, root,
                             "schema_version " + std::to_string(version) + " is newer than this reader (" +
                                 std::to_string(kSchemaVersion) + "); update motionmill");
  if (version < 1)
    return h5::archive_error(ErrorCode::kBadStructure, root,
                             "schema_version " + std::to_string(version) + " is not valid");
  return {};
}

Result<Skeleton> read_skeleton_group(hid_t file, const std::string& path, const std::string& name) {
  const h5::Where where{path, "/skeletons/" + name};
  MOTIONMILL_ASSIGN_OR_RETURN(H5Handle group, h5::open_group(file, "skeletons/" + name, where));
  const hid_t g = group.get();
  MOTIONMILL_ASSIGN_OR_RETURN(const h5::DatasetInfo names_info, h5::dataset_info(g, "names", where.child("names")));
  if (names_info.dims.size() != 1)
    return h5::archive_error(ErrorCode::kBadStructure, where.child("names"),
                             "shape " + h5::shape_string(names_info.dims) + ", expected [J]");
  const hsize_t num_joints = names_info.dims[0];
  const auto check_shape = [&](const std::string& dataset, std::vector<hsize_t> expected) -> Status {
    MOTIONMILL_ASSIGN_OR_RETURN(const h5::DatasetInfo info, h5::dataset_info(g, dataset, where.child(dataset)));
    if (info.dims != expected)
      return h5::archive_error(ErrorCode::kBadStructure, where.child(dataset),
                               "shape " + h5::shape_string(info.dims) + ", expected " + h5::shape_string(expected) +
                                   " (" + std::to_string(num_joints) + " joint names)");
    return {};
  };
  MOTIONMILL_RETURN_IF_ERROR(check_shape("parents", {num_joints}));
  MOTIONMILL_RETURN_IF_ERROR(check_shape("offsets", {num_joints, 3}));
  const bool has_end_sites = h5::link_exists(g, "end_sites");
  if (has_end_sites) MOTIONMILL_RETURN_IF_ERROR(check_shape("end_sites", {num_joints, 3}));

  MOTIONMILL_ASSIGN_OR_RETURN(const std::vector<std::string> names, h5::read_strings(g, "names", where.child("names")));
  MOTIONMILL_ASSIGN_OR_RETURN(const std::vector<std::int32_t> parents,
                              h5::read_i32(g, "parents", where.child("parents")));
  MOTIONMILL_ASSIGN_OR_RETURN(const std::vector<float> offsets, h5::read_f32(g, "offsets", where.child("offsets")));
  std::vector<float> end_sites;
  if (has_end_sites) {
    MOTIONMILL_ASSIGN_OR_RETURN(end_sites, h5::read_f32(g, "end_sites", where.child("end_sites")));
  }

  SkeletonDesc desc;
  desc.name = name;
  if (h5::has_attr(g, "up_axis")) {
    MOTIONMILL_ASSIGN_OR_RETURN(const std::string axis, h5::read_attr_string(g, "up_axis", where));
    MOTIONMILL_ASSIGN_OR_RETURN(desc.up_axis, parse_axis(axis, where, "up_axis"));
  }
  desc.joints.resize(names.size());
  for (size_t j = 0; j < names.size(); ++j) {
    JointDesc& joint = desc.joints[j];
    joint.name = names[j];
    const std::int32_t p = parents[j];
    if (j == 0 ? p != -1 : (p < 0 || static_cast<size_t>(p) >= j)) {
      h5::Where at = where.child("parents");
      return h5::archive_error(ErrorCode::kBadStructure, at,
                               "joint \"" + names[j] + "\" (index " + std::to_string(j) + ") has parent " +
                                   std::to_string(p) +
                                   (j == 0 ? ", expected -1 (the root)" : ", expected an index in [0, " +
                                                                              std::to_string(j) + ")"));
    }
    if (j > 0) joint.parent = names[static_cast<size_t>(p)];
    joint.offset = Vec3(offsets[3 * j], offsets[3 * j + 1], offsets[3 * j + 2]);
    if (has_end_sites && !std::isnan(end_sites[3 * j])) {
      joint.end_site = Vec3(end_sites[3 * j], end_sites[3 * j + 1], end_sites[3 * j + 2]);
    }
  }
  Result<Skeleton> skeleton = build_skeleton(desc);
  if (!skeleton.ok()) {
    Status s = std::move(skeleton).take_status();
    s.context().file = path;
    s.context().dataset = where.object;
    return s;
  }
  return skeleton;
}

bool same_stored_skeleton(const Skeleton& a, const Skeleton& b) {
  if (a.num_joints() != b.num_joints() || a.up_axis() != b.up_axis()) return false;
  const auto same_vec = [](const Vec3& u, const Vec3& v) {
    for (int k = 0; k < 3; ++k) {
      if (static_cast<float>(u[k]) != static_cast<float>(v[k])) return false;
    }
    return true;
  };
  for (JointIndex j = 0; j < a.num_joints(); ++j) {
    if (a.joint_name(j) != b.joint_name(j) || a.parent(j) != b.parent(j)) return false;
    if (!same_vec(a.offset(j), b.offset(j))) return false;
    const auto& ea = a.end_site(j);
    const auto& eb = b.end_site(j);
    if (ea.has_value() != eb.has_value()) return false;
    if (ea && !same_vec(*ea, *eb)) return false;
  }
  return true;
}

}  // namespace motionmill::io::schema
