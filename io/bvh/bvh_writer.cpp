#include "io/bvh/bvh_writer.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <numbers>

#include "io/common/text_file.h"

namespace motionmill::io {

namespace {

constexpr double kRadToDeg = 180.0 / std::numbers::pi;
// Deeper levels are written at this indentation: BVH ignores whitespace, and a long chain
// must not make the file quadratic in size.
constexpr int kMaxIndent = 32;

// Appends v: shortest exact form when digits <= 0, else `digits` significant digits.
void append_number(std::string& out, double v, int digits) {
  if (v == 0.0) v = 0.0;  // no "-0"
  char buf[64];
  const auto r = digits <= 0 ? std::to_chars(buf, buf + sizeof buf, v)
                             : std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, digits);
  out.append(buf, r.ptr);
}

size_t shortest_length(double v) {
  char buf[64];
  return static_cast<size_t>(std::to_chars(buf, buf + sizeof buf, v).ptr - buf);
}

void indent(std::string& out, int depth) { out.append(static_cast<size_t>(std::min(depth, kMaxIndent)), '\t'); }

void append_vec(std::string& out, const Vec3& v, int digits) {
  for (int k = 0; k < 3; ++k) {
    out += ' ';
    append_number(out, v[k], digits);
  }
}

bool same_shape(const Skeleton& s, const Motion& m) {
  const auto j = static_cast<size_t>(s.num_joints());
  const auto f = static_cast<size_t>(m.num_frames());
  return s.num_joints() > 0 && m.num_joints == s.num_joints() && m.local_rotations.size() == f * j &&
         (m.joint_translations.empty() || m.joint_translations.size() == f * j);
}

}  // namespace

double bvh_frame_time_for_fps(double fps) {
  const double t = 1.0 / fps;
  if (!std::isfinite(t) || !(t > 0)) return t;
  // 1 / (1 / t0) is not always t0; a few neighbours of 1 / fps hold the t0 a reader saw
  // (the shortest one whose reciprocal is fps).
  double best = t;
  size_t best_len = SIZE_MAX;
  double lo = t, hi = t;
  for (int step = 0; step <= 4; ++step) {
    for (double c : {lo, hi}) {
      if (1.0 / c == fps && shortest_length(c) < best_len) {
        best = c;
        best_len = shortest_length(c);
      }
    }
    lo = std::nextafter(lo, 0.0);
    hi = std::nextafter(hi, 1e300);
  }
  return best;
}

std::string format_bvh(const Skeleton& skeleton, const Motion& motion, std::span<const BvhJointChannels> channels,
                       const BvhWriteOptions& options) {
  if (!same_shape(skeleton, motion)) return {};
  const int num_joints = skeleton.num_joints();
  const auto nj = static_cast<size_t>(num_joints);
  const long long num_frames = motion.num_frames();
  const bool use_channels = channels.size() == nj;

  // What each joint gets.
  std::vector<EulerOrder> order(nj);
  std::vector<std::uint8_t> write_position(nj), write_rotation(nj);
  for (int j = 0; j < num_joints; ++j) {
    const auto ju = static_cast<size_t>(j);
    order[ju] = options.rotation_order ? *options.rotation_order
                                       : (use_channels ? channels[ju].rotation_order : EulerOrder::kZXY);
    bool position = options.positions_on_all_joints || (use_channels && channels[ju].has_position());
    bool rotation = options.positions_on_all_joints || !use_channels || channels[ju].has_rotation();
    for (long long f = 0; f < num_frames && !(position && rotation); ++f) {
      const Vec3& t = j == 0 ? motion.root_translations[static_cast<size_t>(f)]
                             : (motion.has_joint_translations() ? motion.frame_translations(f)[ju]
                                                                : skeleton.offset(j));
      if (t != skeleton.offset(j)) position = true;
      if (motion.rotation(f, j).vec().squaredNorm() != 0.0) rotation = true;
    }
    write_position[ju] = position;
    write_rotation[ju] = rotation;
  }

  std::string out;
  const size_t values_per_frame = [&] {
    size_t n = 0;
    for (size_t j = 0; j < nj; ++j) n += (write_position[j] ? 3 : 0) + (write_rotation[j] ? 3 : 0);
    return n;
  }();
  out.reserve(512 + nj * 160 + static_cast<size_t>(num_frames) * values_per_frame * 14);

  // Hierarchy, depth-first without recursion (a chain may be very deep).
  std::vector<JointIndex> dfs;
  dfs.reserve(nj);
  out += "HIERARCHY\n";
  struct Item {
    JointIndex joint;
    bool close;  // emit this joint's closing brace (and its End Site) instead of opening it
  };
  std::vector<Item> stack{{0, false}};
  std::vector<int> depth(nj, 0);
  while (!stack.empty()) {
    const Item item = stack.back();
    stack.pop_back();
    const JointIndex j = item.joint;
    const auto ju = static_cast<size_t>(j);
    const int d = depth[ju];
    if (item.close) {
      if (const std::optional<Vec3>& es = skeleton.end_site(j)) {
        indent(out, d + 1);
        out += "End Site\n";
        indent(out, d + 1);
        out += "{\n";
        indent(out, d + 2);
        out += "OFFSET";
        append_vec(out, *es, 0);
        out += '\n';
        indent(out, d + 1);
        out += "}\n";
      }
      indent(out, d);
      out += "}\n";
      continue;
    }
    dfs.push_back(j);
    indent(out, d);
    out += j == 0 ? "ROOT " : "JOINT ";
    out += skeleton.joint_name(j);
    out += '\n';
    indent(out, d);
    out += "{\n";
    indent(out, d + 1);
    out += "OFFSET";
    append_vec(out, write_position[ju] ? Vec3::Zero() : skeleton.offset(j), 0);
    out += '\n';
    indent(out, d + 1);
    const int count = (write_position[ju] ? 3 : 0) + (write_rotation[ju] ? 3 : 0);
    out += "CHANNELS ";
    out += std::to_string(count);
    if (write_position[ju]) out += " Xposition Yposition Zposition";
    if (write_rotation[ju]) {
      const EulerAxes axes = euler_axes(order[ju]);
      for (int axis : {axes.first, axes.second, axes.third}) {
        out += ' ';
        out += bvh_channel_name(static_cast<BvhChannel>(3 + axis));
      }
    }
    out += '\n';
    stack.push_back({j, true});
    const auto kids = skeleton.children(j);
    for (auto it = kids.rbegin(); it != kids.rend(); ++it) {
      depth[static_cast<size_t>(*it)] = d + 1;
      stack.push_back({*it, false});
    }
  }

  out += "MOTION\nFrames: ";
  out += std::to_string(num_frames);
  out += "\nFrame Time: ";
  append_number(out, bvh_frame_time_for_fps(motion.fps), 0);
  out += '\n';
  const int digits = options.significant_digits;
  for (long long f = 0; f < num_frames; ++f) {
    const std::span<const Vec3> translations = motion.frame_translations(f);
    bool first = true;
    auto put = [&](double v) {
      if (!first) out += ' ';
      first = false;
      append_number(out, v, digits);
    };
    for (JointIndex j : dfs) {
      const auto ju = static_cast<size_t>(j);
      if (write_position[ju]) {
        const Vec3& t = j == 0 ? motion.root_translations[static_cast<size_t>(f)]
                               : (translations.empty() ? skeleton.offset(j) : translations[ju]);
        put(t.x());
        put(t.y());
        put(t.z());
      }
      if (write_rotation[ju]) {
        const Vec3 angles = quat_to_euler(order[ju], motion.rotation(f, j)) * kRadToDeg;
        put(angles[0]);
        put(angles[1]);
        put(angles[2]);
      }
    }
    out += '\n';
  }
  return out;
}

Status write_bvh(const std::string& path, const Skeleton& skeleton, const Motion& motion,
                 std::span<const BvhJointChannels> channels, const BvhWriteOptions& options) {
  ErrorContext ctx;
  ctx.file = path;
  if (skeleton.num_joints() == 0) return Status(ErrorCode::kInvalidArgument, "cannot write a skeleton with no joints", ctx);
  if (!channels.empty() && channels.size() != static_cast<size_t>(skeleton.num_joints()))
    return Status(ErrorCode::kInvalidArgument,
                  "channels: " + std::to_string(channels.size()) + " entries, need 0 or " +
                      std::to_string(skeleton.num_joints()) + " (one per joint)",
                  ctx);
  Status valid = validate_motion(skeleton, motion);
  if (!valid.ok()) return std::move(valid).with_file(path);
  return write_file_atomic(path, format_bvh(skeleton, motion, channels, options));
}

}  // namespace motionmill::io
