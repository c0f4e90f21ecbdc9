#include "io/config/skeleton_file.h"

#include <cstdio>
#include <filesystem>
#include <unordered_map>

#include "engine/skeleton/parent_first_order.h"
#include "io/common/text_file.h"
#include "io/config/toml_reader.h"

namespace motionmill::io {

namespace {

constexpr size_t kMaxSkeletonBytes = size_t{16} << 20;

struct ParsedSkeleton {
  SkeletonDesc desc;
  std::vector<int> lines;  // [[joint]] header line of each joint
};

Vec3 to_vec(const std::array<double, 3>& a) { return Vec3(a[0], a[1], a[2]); }

Result<ParsedSkeleton> parse(std::string_view text, const std::string& path) {
  MOTIONMILL_ASSIGN_OR_RETURN(toml::table doc, parse_toml(text, path));
  const TableView root(doc, "", path);
  MOTIONMILL_RETURN_IF_ERROR(root.check_keys({"name", "up_axis", "joint"}));
  ParsedSkeleton out;
  out.desc.name = std::filesystem::path(path).stem().string();
  MOTIONMILL_RETURN_IF_ERROR(root.get_string("name", out.desc.name));
  std::string up = "y";
  MOTIONMILL_RETURN_IF_ERROR(root.get_enum("up_axis", {"y", "z"}, up));
  out.desc.up_axis = up == "z" ? Axis::kZ : Axis::kY;

  const toml::node* joints = root.get("joint");
  if (!joints) {
    ErrorContext ctx;
    ctx.file = path;
    return Status(ErrorCode::kConfig, "no [[joint]] tables (a skeleton needs at least one joint)", std::move(ctx));
  }
  const toml::array* a = joints->as_array();
  if (!a || !a->is_array_of_tables()) return root.type_error(*joints, "joint", "[[joint]] tables");

  std::unordered_map<std::string, int> line_of_name;
  for (size_t i = 0; i < a->size(); ++i) {
    const TableView jt(*a->get(i)->as_table(), "joint", path);
    MOTIONMILL_RETURN_IF_ERROR(jt.check_keys({"name", "parent", "offset", "end_site"}));
    JointDesc jd;
    if (!jt.has("name")) return jt.error_here("missing key \"name\"");
    MOTIONMILL_RETURN_IF_ERROR(jt.get_string("name", jd.name));
    if (jd.name.empty()) return jt.error_at(*jt.get("name"), "name", "empty joint name");
    const int line = static_cast<int>(jt.table().source().begin.line);
    if (auto [it, inserted] = line_of_name.emplace(jd.name, line); !inserted)
      return jt.error_at(*jt.get("name"), "name",
                         "duplicate joint name \"" + jd.name + "\" (first on line " + std::to_string(it->second) + ")");
    MOTIONMILL_RETURN_IF_ERROR(jt.get_string("parent", jd.parent));
    if (!jt.has("offset")) return jt.error_here("joint \"" + jd.name + "\": missing key \"offset\" = [x, y, z]");
    std::array<double, 3> v{};
    MOTIONMILL_RETURN_IF_ERROR(jt.get_vec3("offset", v));
    jd.offset = to_vec(v);
    if (jt.has("end_site")) {
      MOTIONMILL_RETURN_IF_ERROR(jt.get_vec3("end_site", v));
      jd.end_site = to_vec(v);
    }
    out.desc.joints.push_back(std::move(jd));
    out.lines.push_back(line);
  }
  return out;
}

Result<std::string> read_config_text(const std::string& path) {
  Result<std::string> text = read_file(path, kMaxSkeletonBytes);
  if (!text.ok()) {
    Status s = std::move(text).take_status();
    return Status(ErrorCode::kConfig, s.message(), s.context());
  }
  return text;
}

// TOML basic string with escapes (names come from other files and may hold anything).
std::string toml_string(const std::string& s) {
  std::string out = "\"";
  for (unsigned char c : s) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\t': out += "\\t"; break;
      case '\r': out += "\\r"; break;
      default:
        if (c < 0x20 || c == 0x7f) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", c);
          out += buf;
        } else {
          out += static_cast<char>(c);
        }
    }
  }
  return out + "\"";
}

std::string toml_vec(const Vec3& v) {
  return "[" + format_double(v.x()) + ", " + format_double(v.y()) + ", " + format_double(v.z()) + "]";
}

}  // namespace

Result<SkeletonDesc> parse_skeleton_file(std::string_view text, const std::string& path_for_messages) {
  MOTIONMILL_ASSIGN_OR_RETURN(ParsedSkeleton p, parse(text, path_for_messages));
  return std::move(p.desc);
}

Result<SkeletonDesc> load_skeleton_file(const std::string& path) {
  MOTIONMILL_ASSIGN_OR_RETURN(std::string text, read_config_text(path));
  return parse_skeleton_file(text, path);
}

// A structure error (it names a joint) at that joint's [[joint]] line.
Status at_joint_line(const Status& s, const ParsedSkeleton& p, const std::string& path_for_messages) {
  ErrorContext ctx = s.context();
  ctx.file = path_for_messages;
  for (size_t j = 0; j < p.desc.joints.size(); ++j)
    if (!ctx.joint.empty() && p.desc.joints[j].name == ctx.joint) {
      ctx.line = p.lines[j];
      break;
    }
  return Status(ErrorCode::kConfig, s.message(), std::move(ctx));
}

Result<Skeleton> parse_skeleton(std::string_view text, const std::string& path_for_messages) {
  MOTIONMILL_ASSIGN_OR_RETURN(ParsedSkeleton p, parse(text, path_for_messages));
  Result<Skeleton> built = build_skeleton(p.desc);
  if (built.ok()) return built;
  return at_joint_line(built.status(), p, path_for_messages);
}

Result<PositionsTopology> parse_positions_topology(std::string_view text, const std::string& path_for_messages) {
  MOTIONMILL_ASSIGN_OR_RETURN(ParsedSkeleton p, parse(text, path_for_messages));
  Result<std::vector<size_t>> order = parent_first_order(p.desc);
  if (!order.ok()) return at_joint_line(order.status(), p, path_for_messages);
  PositionsTopology out;
  out.skeleton = reordered(p.desc, *order);
  if (Result<Skeleton> built = build_skeleton(out.skeleton); !built.ok())
    return at_joint_line(built.status(), p, path_for_messages);
  for (size_t k = 0; k < order->size(); ++k) {
    if ((*order)[k] != k) {
      out.file_order = std::move(*order);
      break;
    }
  }
  return out;
}

Result<PositionsTopology> load_positions_topology(const std::string& path) {
  MOTIONMILL_ASSIGN_OR_RETURN(std::string text, read_config_text(path));
  return parse_positions_topology(text, path);
}

Result<Skeleton> load_skeleton(const std::string& path) {
  MOTIONMILL_ASSIGN_OR_RETURN(std::string text, read_config_text(path));
  return parse_skeleton(text, path);
}

Result<std::string> skeleton_file_text(const Skeleton& skeleton) {
  if (skeleton.up_axis() == Axis::kX)
    return Status(ErrorCode::kUnsupported, "skeleton \"" + skeleton.name() +
                                               "\" is x-up; skeleton files hold \"y\" or \"z\" only");
  std::string out = "# motionmill skeleton file (DESIGN 10): joints in parent-first order, offsets in the\n"
                    "# parent's frame, in the skeleton's own length unit.\n";
  out += "name = " + toml_string(skeleton.name()) + "\n";
  out += std::string("up_axis = \"") + (skeleton.up_axis() == Axis::kZ ? "z" : "y") + "\"\n";
  for (JointIndex j = 0; j < skeleton.num_joints(); ++j) {
    out += "\n[[joint]]\nname = " + toml_string(skeleton.joint_name(j)) + "\n";
    const JointIndex p = skeleton.parent(j);
    out += "parent = " + toml_string(p == kNoParent ? std::string() : skeleton.joint_name(p)) + "\n";
    out += "offset = " + toml_vec(skeleton.offset(j)) + "\n";
    if (const auto& e = skeleton.end_site(j)) out += "end_site = " + toml_vec(*e) + "\n";
  }
  return out;
}

Status write_skeleton_file(const std::string& path, const Skeleton& skeleton) {
  Result<std::string> text = skeleton_file_text(skeleton);
  if (!text.ok()) return std::move(text).take_status().with_file(path);
  return write_file_atomic(path, *text);
}

}  // namespace motionmill::io
