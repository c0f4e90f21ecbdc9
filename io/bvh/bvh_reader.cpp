#include "io/bvh/bvh_reader.h"

#include <algorithm>
#include <charconv>
#include <climits>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <cstring>
#include <optional>
#include <unordered_map>

#include <tbb/parallel_for.h>
#include <tbb/task_group.h>

#include "engine/skeleton/measure.h"
#include "io/bvh/bvh_up_axis.h"
#include "io/bvh/detail/bvh_euler.h"
#include "io/bvh/detail/bvh_number.h"
#include "io/common/sha256_stream.h"
#include "io/common/text_file.h"

namespace motionmill::io {

namespace {

using detail::is_line_blank;
using detail::is_space;
using detail::NumberStatus;
using detail::parse_number;


bool equals_nocase(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i) {
    auto lower = [](char c) { return (c >= 'A' && c <= 'Z') ? static_cast<char>(c - 'A' + 'a') : c; };
    if (lower(a[i]) != lower(b[i])) return false;
  }
  return true;
}

bool starts_with_nocase(std::string_view text, std::string_view prefix) {
  return text.size() >= prefix.size() && equals_nocase(text.substr(0, prefix.size()), prefix);
}

// A token quoted for a message, shortened so that a megabyte of garbage stays one line.
std::string quoted(std::string_view token) {
  constexpr size_t kMax = 40;
  std::string out = "\"";
  for (char c : token.substr(0, kMax)) out += (static_cast<unsigned char>(c) < 0x20) ? '?' : c;
  if (token.size() > kMax) out += "...";
  return out + "\"";
}

int clamp_int(long long v) { return static_cast<int>(std::min<long long>(v, INT_MAX)); }

// "1e+09" for BvhReadOptions::max_abs_translation in messages.
std::string short_number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

struct Token {
  std::string_view text;  // empty at end of input
  long long line = 0;
  long long column = 0;
  bool eof() const { return text.empty(); }
};

// What one joint's channels do with the numbers of a row.
struct JointPlan {
  int rotation_value[3] = {-1, -1, -1};  // row index of the angle for each axis of `order`
  int position_value[3] = {-1, -1, -1};  // row index of X/Y/Z position, -1 = from OFFSET
  EulerOrder order = EulerOrder::kZXY;
  EulerAxes axes{2, 0, 1};
  bool has_rotation = false;
  int position_slot = -1;  // non-root joints with (used) position channels: slot in the buffer
};

class BvhParser {
 public:
  BvhParser(std::string_view text, const std::string& path, const BvhReadOptions& options)
      : text_(text), path_(path), options_(options) {}

  Result<BvhData> run();

 private:
  // ---- lexing -------------------------------------------------------------------------
  void skip_space() {
    while (pos_ < text_.size() && is_space(text_[pos_])) {
      const char c = text_[pos_++];
      if (c == '\n' || (c == '\r' && (pos_ >= text_.size() || text_[pos_] != '\n'))) new_line();
    }
  }
  void new_line() {
    ++line_;
    line_start_ = pos_;
  }
  long long column() const { return static_cast<long long>(pos_ - line_start_) + 1; }

  Token next_token() {
    skip_space();
    Token t;
    t.line = line_;
    t.column = column();
    if (pos_ >= text_.size()) return t;
    const size_t begin = pos_;
    if (text_[pos_] == '{' || text_[pos_] == '}') {
      ++pos_;
    } else {
      while (pos_ < text_.size() && !is_space(text_[pos_]) && text_[pos_] != '{' && text_[pos_] != '}') ++pos_;
    }
    t.text = text_.substr(begin, pos_ - begin);
    return t;
  }

  struct Mark {
    size_t pos;
    long long line;
    size_t line_start;
  };
  Mark mark() const { return {pos_, line_, line_start_}; }
  void reset(const Mark& m) {
    pos_ = m.pos;
    line_ = m.line;
    line_start_ = m.line_start;
  }

  // ---- messages -------------------------------------------------------------------------
  Status fail(ErrorCode code, std::string message, long long line, long long col = 0,
              std::string joint = {}, long long frame = -1) const {
    ErrorContext ctx;
    ctx.file = path_;
    ctx.line = clamp_int(line);
    ctx.column = clamp_int(col);
    ctx.joint = std::move(joint);
    ctx.frame = frame;
    return Status(code, std::move(message), std::move(ctx));
  }
  Status fail_at(ErrorCode code, std::string message, const Token& t, std::string joint = {}) const {
    return fail(code, std::move(message), t.line, t.column, std::move(joint));
  }
  void warn(long long line, const std::string& message) {
    warnings_.push_back(path_ + ":" + std::to_string(line) + ": warning: " + message);
  }
  std::string current_joint_name() const {
    return open_.empty() ? std::string() : desc_.joints[static_cast<size_t>(open_.back().index)].name;
  }

  // ---- grammar -------------------------------------------------------------------------
  Status parse_hierarchy();
  Status open_joint(const Token& keyword);
  Status parse_offset(Vec3& out, const std::string& joint);
  Status parse_channels(const Token& keyword, int joint_index);
  Status parse_end_site(const Token& keyword, int joint_index);
  Result<double> parse_number_token(const Token& t, const std::string& what, const std::string& joint);
  Result<Token> labeled_value(std::initializer_list<std::string_view> words, const char* label,
                              bool value_on_same_line = false);
  Status parse_motion_header();
  Status parse_rows();
  Status read_one_row(long long frame, long long line, const char*& p, const char* end, double* row,
                      bool& out_got_row) const;
  Status row_error(long long frame, long long line, const char* line_begin, const char* value_begin, int found,
                   const std::string& message, int value_index) const;
  Status translation_error(long long frame, long long line, const char* line_begin, int index) const;
  // Per-task buffers of the row -> frame conversion.
  struct FrameScratch {
    std::vector<double> row;  // [num_values_ + 1], the last one stays 0 (undeclared axes)
    std::vector<double> angles, sines, cosines;  // [3 * rotating joints], plane per declared angle
    std::vector<double> products;                // [4 * rotating joints] (axis_products)
    std::vector<std::uint8_t> animated;          // [J]
  };
  FrameScratch make_scratch() const;
  void store_frame(const double* row, size_t frame, FrameScratch& s);
  Status parse_rows_parallel(const char* begin, const char* end, bool& out_done);

  std::string_view text_;
  const std::string& path_;
  const BvhReadOptions& options_;
  size_t pos_ = 0;
  long long line_ = 1;
  size_t line_start_ = 0;

  struct OpenJoint {
    int index;
    long long line;
    bool has_offset = false;
    bool has_channels = false;
  };
  std::vector<OpenJoint> open_;
  SkeletonDesc desc_;
  std::vector<BvhJointChannels> channels_;
  std::unordered_map<std::string, long long> name_lines_;
  std::vector<std::string> warnings_;
  int num_values_ = 0;  // numbers per row

  // MOTION
  long long num_frames_ = 0;
  double frame_time_ = 0;
  long long data_line_ = 0;  // line of the Frame Time (the last line before the rows)
  std::vector<JointPlan> plans_;
  std::vector<int> value_joint_;  // row index -> joint
  std::vector<int> position_values_;  // row indices of the position channels (magnitude-checked)
  // The per-row plan, precomputed so the hot loop has no per-value branch on channel kinds.
  std::vector<int> angle_source_;    // [3][R] row index of the p-th declared angle of rotating joint r
  std::vector<int> rotating_joint_;  // [R] joint of rotating joint r
  std::vector<EulerAxes> rotating_axes_;  // [R]
  std::vector<double> rotating_parity_;   // [R] detail::axes_parity
  std::vector<int> still_joint_;          // joints without rotation channels (identity)
  std::vector<int> positioned_joint_;     // the root, then non-root joints with a position slot
  std::vector<Vec3> offsets_;      // [J]
  std::vector<int> parent_index_;  // [J] file order, -1 for the root
  double translation_tol_ = 0;     // options_.translation_tolerance x the rest pose's size
  int num_position_slots_ = 0;
  Motion motion_;
  std::vector<Vec3> slot_translations_;  // [F * num_position_slots_]
  std::vector<std::uint8_t> animated_;
  long long frames_read_ = 0;
  // options_.hash_sha256: the serial row loop feeds hash_ every eight numbers (through
  // in_step_hash_, null for the parallel path's tasks); a parallel parse hashes beside it.
  std::optional<detail::Sha256Stream> hash_;
  detail::Sha256Stream* in_step_hash_ = nullptr;
  std::string sha256_;
};

Result<double> BvhParser::parse_number_token(const Token& t, const std::string& what, const std::string& joint) {
  if (t.eof()) return fail_at(ErrorCode::kParse, what + ": expected a number, found the end of the file", t, joint);
  double v = 0;
  switch (parse_number(t.text.data(), t.text.data() + t.text.size(), v)) {
    case NumberStatus::kOk: return v;
    case NumberStatus::kNotFinite:
      return fail_at(ErrorCode::kNumeric, what + ": value " + quoted(t.text) + " is not finite", t, joint);
    case NumberStatus::kOutOfRange:
      return fail_at(ErrorCode::kNumeric, what + ": value " + quoted(t.text) + " is out of range", t, joint);
    case NumberStatus::kNotANumber: break;
  }
  return fail_at(ErrorCode::kParse, what + ": expected a number, found " + quoted(t.text), t, joint);
}

Status BvhParser::open_joint(const Token& keyword) {
  // The name is the rest of the line (names may hold inner spaces; padding is trimmed).
  while (pos_ < text_.size() && is_line_blank(text_[pos_])) ++pos_;
  const long long name_col = column();
  const size_t begin = pos_;
  while (pos_ < text_.size() && text_[pos_] != '\n' && text_[pos_] != '\r' && text_[pos_] != '{') ++pos_;
  size_t stop = pos_;
  while (stop > begin && is_line_blank(text_[stop - 1])) --stop;
  const std::string name(text_.substr(begin, stop - begin));
  const std::string kind(keyword.text);
  if (name.empty())
    return fail(ErrorCode::kParse, "expected a joint name after " + kind, keyword.line, name_col);
  if (static_cast<long long>(desc_.joints.size()) >= options_.max_joints)
    return fail(ErrorCode::kNumeric,
                "more than " + std::to_string(options_.max_joints) + " joints (BvhReadOptions::max_joints)",
                keyword.line, keyword.column, name);
  const auto [it, inserted] = name_lines_.emplace(name, keyword.line);
  if (!inserted)
    return fail(ErrorCode::kBadStructure,
                "duplicate joint name (first declared at line " + std::to_string(it->second) + ")",
                keyword.line, name_col, name);
  JointDesc jd;
  jd.name = name;
  if (!open_.empty()) jd.parent = desc_.joints[static_cast<size_t>(open_.back().index)].name;
  parent_index_.push_back(open_.empty() ? -1 : open_.back().index);
  desc_.joints.push_back(std::move(jd));
  channels_.emplace_back();
  const Token brace = next_token();
  if (brace.text != "{")
    return fail_at(ErrorCode::kParse,
                   "expected '{' after " + kind + " " + name + ", found " +
                       (brace.eof() ? std::string("the end of the file") : quoted(brace.text)),
                   brace, name);
  open_.push_back({static_cast<int>(desc_.joints.size()) - 1, keyword.line});
  return {};
}

Status BvhParser::parse_offset(Vec3& out, const std::string& joint) {
  for (int k = 0; k < 3; ++k) {
    const Token t = next_token();
    MOTIONMILL_ASSIGN_OR_RETURN(const double v, parse_number_token(t, "OFFSET", joint));
    if (std::abs(v) > options_.max_abs_translation)
      return fail_at(ErrorCode::kNumeric,
                     "OFFSET: value " + quoted(t.text) + " is out of range (|value| > " +
                         short_number(options_.max_abs_translation) +
                         " file units, BvhReadOptions::max_abs_translation)",
                     t, joint);
    out[k] = v;
  }
  return {};
}

bool is_structure_keyword(std::string_view t) {
  return t.empty() || t == "{" || t == "}" || equals_nocase(t, "OFFSET") || equals_nocase(t, "CHANNELS") ||
         equals_nocase(t, "JOINT") || equals_nocase(t, "End") || equals_nocase(t, "ROOT") ||
         equals_nocase(t, "MOTION");
}

Status BvhParser::parse_channels(const Token& keyword, int joint_index) {
  const std::string& joint = desc_.joints[static_cast<size_t>(joint_index)].name;
  const Token count_token = next_token();
  int count = -1;
  {
    const char* b = count_token.text.data();
    const char* e = b + count_token.text.size();
    const auto r = std::from_chars(b, e, count);
    if (count_token.eof() || r.ec != std::errc() || r.ptr != e)
      return fail_at(ErrorCode::kParse, "CHANNELS: expected a channel count, found " +
                                            (count_token.eof() ? std::string("the end of the file")
                                                               : quoted(count_token.text)),
                     count_token, joint);
  }
  if (count < 0 || count > 6)
    return fail_at(ErrorCode::kParse, "CHANNELS count must be 0 to 6, found " + std::to_string(count),
                   count_token, joint);
  BvhJointChannels& jc = channels_[static_cast<size_t>(joint_index)];
  bool seen[6] = {};
  int rotation_axes[3];
  int num_rotations = 0;
  for (int i = 0; i < count; ++i) {
    const Mark before = mark();
    const Token t = next_token();
    const std::optional<BvhChannel> ch = bvh_channel_from_string(t.text);
    if (!ch) {
      double as_number = 0;
      if (is_structure_keyword(t.text) ||
          parse_number(t.text.data(), t.text.data() + t.text.size(), as_number) != NumberStatus::kNotANumber) {
        reset(before);
        return fail(ErrorCode::kParse,
                    "CHANNELS says " + std::to_string(count) + ", found " + std::to_string(i) + " channel names",
                    keyword.line, keyword.column, joint);
      }
      return fail_at(ErrorCode::kParse,
                     "unknown channel " + quoted(t.text) +
                         " (expected Xposition, Yposition, Zposition, Xrotation, Yrotation or Zrotation)",
                     t, joint);
    }
    const auto c = static_cast<size_t>(*ch);
    if (seen[c])
      return fail_at(ErrorCode::kParse, std::string("channel ") + bvh_channel_name(*ch) + " declared twice", t,
                     joint);
    seen[c] = true;
    jc.channels.push_back(*ch);
    if (!is_position_channel(*ch)) rotation_axes[num_rotations++] = channel_axis(*ch);
  }
  {
    const Mark after = mark();
    const Token t = next_token();
    if (bvh_channel_from_string(t.text))
      return fail(ErrorCode::kParse,
                  "CHANNELS says " + std::to_string(count) + ", but more channel names follow (" + quoted(t.text) +
                      ")",
                  keyword.line, keyword.column, joint);
    reset(after);
  }
  // Complete the order with the undeclared axes (their angle is zero: any place works).
  for (int axis = 0; axis < 3 && num_rotations < 3; ++axis) {
    if (std::find(rotation_axes, rotation_axes + num_rotations, axis) == rotation_axes + num_rotations)
      rotation_axes[num_rotations++] = axis;
  }
  jc.rotation_order = jc.has_rotation()
                          ? euler_order_from_axes(rotation_axes[0], rotation_axes[1], rotation_axes[2]).value()
                          : EulerOrder::kZXY;
  num_values_ += count;
  return {};
}

Status BvhParser::parse_end_site(const Token& keyword, int joint_index) {
  const std::string joint = desc_.joints[static_cast<size_t>(joint_index)].name;
  const Token site = next_token();
  if (!equals_nocase(site.text, "Site"))
    return fail_at(ErrorCode::kParse, "expected \"End Site\", found \"End\" followed by " +
                                          (site.eof() ? std::string("the end of the file") : quoted(site.text)),
                   site, joint);
  const Token open = next_token();
  if (open.text != "{")
    return fail_at(ErrorCode::kParse, "expected '{' after End Site", open, joint);
  const Token offset = next_token();
  if (!equals_nocase(offset.text, "OFFSET"))
    return fail_at(ErrorCode::kParse, "End Site: expected OFFSET, found " +
                                          (offset.eof() ? std::string("the end of the file") : quoted(offset.text)),
                   offset, joint);
  Vec3 v;
  MOTIONMILL_RETURN_IF_ERROR(parse_offset(v, joint));
  const Token close = next_token();
  if (close.text != "}")
    return fail_at(ErrorCode::kParse,
                   "End Site: expected '}' after its OFFSET, found " +
                       (close.eof() ? std::string("the end of the file (unbalanced braces)") : quoted(close.text)),
                   close, joint);
  JointDesc& jd = desc_.joints[static_cast<size_t>(joint_index)];
  if (jd.end_site) {
    warn(keyword.line, "joint \"" + joint + "\": second End Site ignored (one per joint is kept)");
  } else {
    jd.end_site = v;
  }
  return {};
}

Status BvhParser::parse_hierarchy() {
  if (text_.substr(0, 3) == "\xEF\xBB\xBF") pos_ = line_start_ = 3;  // UTF-8 BOM
  const Token head = next_token();
  if (!equals_nocase(head.text, "HIERARCHY"))
    return fail_at(ErrorCode::kParse,
                   "expected HIERARCHY at the start of the file, found " +
                       (head.eof() ? std::string("the end of the file") : quoted(head.text)),
                   head);
  const Token root = next_token();
  if (!equals_nocase(root.text, "ROOT"))
    return fail_at(ErrorCode::kParse,
                   "expected ROOT after HIERARCHY, found " +
                       (root.eof() ? std::string("the end of the file") : quoted(root.text)),
                   root);
  MOTIONMILL_RETURN_IF_ERROR(open_joint(root));
  while (!open_.empty()) {
    const Token t = next_token();
    OpenJoint& cur = open_.back();
    const std::string& name = desc_.joints[static_cast<size_t>(cur.index)].name;
    if (t.eof())
      return fail_at(ErrorCode::kParse,
                     "unbalanced braces: the file ends inside joint \"" + name + "\" (opened at line " +
                         std::to_string(cur.line) + ")",
                     t, name);
    if (equals_nocase(t.text, "OFFSET")) {
      if (cur.has_offset) return fail_at(ErrorCode::kParse, "second OFFSET in one joint", t, name);
      cur.has_offset = true;
      Vec3 v;
      MOTIONMILL_RETURN_IF_ERROR(parse_offset(v, name));
      desc_.joints[static_cast<size_t>(cur.index)].offset = v;
    } else if (equals_nocase(t.text, "CHANNELS")) {
      if (cur.has_channels) return fail_at(ErrorCode::kParse, "second CHANNELS in one joint", t, name);
      cur.has_channels = true;
      MOTIONMILL_RETURN_IF_ERROR(parse_channels(t, cur.index));
    } else if (equals_nocase(t.text, "JOINT")) {
      MOTIONMILL_RETURN_IF_ERROR(open_joint(t));
    } else if (equals_nocase(t.text, "End")) {
      MOTIONMILL_RETURN_IF_ERROR(parse_end_site(t, cur.index));
    } else if (t.text == "}") {
      if (!cur.has_offset)
        return fail(ErrorCode::kParse, "joint has no OFFSET", cur.line, 0, name);
      open_.pop_back();
    } else {
      return fail_at(ErrorCode::kParse,
                     "unexpected " + quoted(t.text) + ": expected OFFSET, CHANNELS, JOINT, End Site or '}'", t, name);
    }
  }
  return {};
}

Result<Token> BvhParser::labeled_value(std::initializer_list<std::string_view> words, const char* label,
                                       bool value_on_same_line) {
  size_t i = 0;
  for (std::string_view word : words) {
    const bool last = ++i == words.size();
    Token t = next_token();
    if (!starts_with_nocase(t.text, word) || (!last && t.text.size() != word.size()))
      return fail_at(ErrorCode::kParse,
                     std::string("expected \"") + label + "\", found " +
                         (t.eof() ? std::string("the end of the file") : quoted(t.text)),
                     t);
    if (!last) continue;
    std::string_view rest = t.text.substr(word.size());
    long long col = t.column + static_cast<long long>(word.size());
    if (rest.empty()) {
      t = next_token();
      rest = t.text;
      col = t.column;
    }
    if (rest.empty() || rest[0] != ':')
      return fail(ErrorCode::kParse, std::string("expected ':' after \"") + label + "\"", t.line, col);
    rest.remove_prefix(1);
    if (rest.empty()) {
      if (value_on_same_line) {
        // The next line would be the first MOTION row: never take its first number.
        while (pos_ < text_.size() && is_line_blank(text_[pos_])) ++pos_;
        if (pos_ >= text_.size() || text_[pos_] == '\n' || text_[pos_] == '\r')
          return fail(ErrorCode::kParse,
                      std::string("expected a value after \"") + label + "\" on the same line, found the end of " +
                          (pos_ >= text_.size() ? "the file" : "the line"),
                      line_, column());
      }
      return next_token();
    }
    Token v;
    v.text = rest;
    v.line = t.line;
    v.column = col + 1;
    return v;
  }
  return fail(ErrorCode::kInternal, "labeled_value without words", line_);
}

Status BvhParser::parse_motion_header() {
  const Token motion = next_token();
  if (motion.text == "}")
    return fail_at(ErrorCode::kParse, "unbalanced braces: '}' without a matching '{'", motion);
  if (equals_nocase(motion.text, "ROOT"))
    return fail_at(ErrorCode::kUnsupported, "a second ROOT: only one skeleton per file is supported", motion);
  if (!equals_nocase(motion.text, "MOTION"))
    return fail_at(ErrorCode::kParse,
                   "expected MOTION after the hierarchy, found " +
                       (motion.eof() ? std::string("the end of the file (missing MOTION section)")
                                     : quoted(motion.text)),
                   motion);

  MOTIONMILL_ASSIGN_OR_RETURN(const Token frames, labeled_value({"Frames"}, "Frames:"));
  if (frames.eof()) return fail_at(ErrorCode::kParse, "Frames: expected a frame count, found the end of the file", frames);
  {
    const char* b = frames.text.data();
    const char* e = b + frames.text.size();
    long long n = 0;
    const auto r = std::from_chars(b, e, n);
    if (r.ec != std::errc() || r.ptr != e) {
      // "1e12" and the like: a number, but say what is wrong with it.
      double d = 0;
      if (parse_number(b, e, d) != NumberStatus::kOk)
        return fail_at(ErrorCode::kParse, "Frames: expected a frame count, found " + quoted(frames.text), frames);
      if (d != std::floor(d)) return fail_at(ErrorCode::kParse, "Frames: " + quoted(frames.text) + " is not an integer", frames);
      n = d >= 9.0e18 ? LLONG_MAX : static_cast<long long>(d);
    }
    if (n < 0) return fail_at(ErrorCode::kParse, "Frames: negative frame count " + quoted(frames.text), frames);
    if (n > options_.max_frames)
      return fail_at(ErrorCode::kNumeric,
                     "Frames: " + std::string(frames.text) + " exceeds the limit of " +
                         std::to_string(options_.max_frames) + " frames (BvhReadOptions::max_frames)",
                     frames);
    const long long num_joints = static_cast<long long>(desc_.joints.size());
    if (num_joints > 0 && n > options_.max_frame_joints / num_joints)
      return fail_at(ErrorCode::kNumeric,
                     "Frames: " + std::to_string(n) + " frames x " + std::to_string(num_joints) +
                         " joints exceeds the limit of " + std::to_string(options_.max_frame_joints) +
                         " (BvhReadOptions::max_frame_joints)",
                     frames);
    num_frames_ = n;
  }
  MOTIONMILL_ASSIGN_OR_RETURN(const Token time, labeled_value({"Frame", "Time"}, "Frame Time:", true));
  MOTIONMILL_ASSIGN_OR_RETURN(const double ft, parse_number_token(time, "Frame Time", {}));
  if (!(ft > 0.0)) return fail_at(ErrorCode::kNumeric, "Frame Time must be positive, found " + quoted(time.text), time);
  if (!std::isfinite(1.0 / ft))
    return fail_at(ErrorCode::kNumeric, "Frame Time " + quoted(time.text) + " is too small (infinite frame rate)", time);
  frame_time_ = ft;
  // The rows start on the next line.
  while (pos_ < text_.size() && is_line_blank(text_[pos_])) ++pos_;
  if (pos_ < text_.size() && text_[pos_] != '\n' && text_[pos_] != '\r')
    return fail(ErrorCode::kParse, "unexpected text after the Frame Time (rows start on the next line)", line_,
                column());
  data_line_ = line_;
  if (pos_ < text_.size()) {
    if (text_[pos_] == '\r') ++pos_;
    if (pos_ < text_.size() && text_[pos_] == '\n') ++pos_;
    new_line();
  }
  return {};
}

Status BvhParser::row_error(long long frame, long long line, const char* line_begin, const char* value_begin, int found,
                            const std::string& message, int value_index) const {
  ErrorContext ctx;
  ctx.file = path_;
  ctx.line = clamp_int(line);
  ctx.column = value_begin ? clamp_int(value_begin - line_begin + 1) : 0;
  ctx.frame = frame;
  std::string text = message;
  if (value_index >= 0 && value_index < num_values_) {
    const int j = value_joint_[static_cast<size_t>(value_index)];
    ctx.joint = desc_.joints[static_cast<size_t>(j)].name;
  }
  (void)found;
  return Status(ErrorCode::kParse, std::move(text), std::move(ctx));
}

// Reads the numbers of one line into row_. `out_got_row` is false for a skipped blank line.
Status BvhParser::read_one_row(long long frame, long long line, const char*& p, const char* end, double* row,
                               bool& out_got_row) const {
  const char* const line_begin = p;
  const int expected = num_values_;
  int k = 0;
  for (;;) {
    while (p != end && is_line_blank(*p)) ++p;
    if (p == end || *p == '\n' || *p == '\r') break;
    const char* const value_begin = p;
    if (k == expected) {
      // Count the rest of the line for the message.
      int found = k;
      while (p != end && *p != '\n' && *p != '\r') {
        while (p != end && is_line_blank(*p)) ++p;
        if (p == end || *p == '\n' || *p == '\r') break;
        ++found;
        while (p != end && !is_space(*p)) ++p;
      }
      return row_error(frame, line, line_begin, value_begin, found,
                       "expected " + std::to_string(expected) + " values on this row, found " + std::to_string(found),
                       -1);
    }
    double v;
    if (const char* stop = detail::parse_decimal_fast(p, end, v)) {
      p = stop;
    } else if (const auto r = std::from_chars(p, end, v);
               r.ec == std::errc() && (r.ptr == end || is_space(*r.ptr)) && std::isfinite(v)) {
      p = r.ptr;
    } else {
      const char* tok_end = p;
      while (tok_end != end && !is_space(*tok_end)) ++tok_end;
      const NumberStatus s = parse_number(p, tok_end, v);
      if (s != NumberStatus::kOk) {
        const int j = value_joint_[static_cast<size_t>(k)];
        const BvhJointChannels& jc = channels_[static_cast<size_t>(j)];
        // Which channel of the joint this value is.
        int first = k;
        while (first > 0 && value_joint_[static_cast<size_t>(first - 1)] == j) --first;
        const std::string channel = bvh_channel_name(jc.channels[static_cast<size_t>(k - first)]);
        const std::string token = quoted(std::string_view(p, static_cast<size_t>(tok_end - p)));
        std::string what = s == NumberStatus::kNotFinite   ? channel + ": value " + token + " is not finite"
                           : s == NumberStatus::kOutOfRange ? channel + ": value " + token + " is out of range"
                                                            : channel + ": expected a number, found " + token;
        Status st = row_error(frame, line, line_begin, value_begin, k, what, k);
        if (s != NumberStatus::kNotANumber) return Status(ErrorCode::kNumeric, st.message(), st.context());
        return st;
      }
      p = tok_end;
    }
    row[k++] = v;
    if ((k & 7) == 0 && in_step_hash_ != nullptr) in_step_hash_->advance_to(p);
  }
  if (k == 0 && expected > 0) {
    out_got_row = false;
    return {};
  }
  if (k < expected)
    return row_error(frame, line, line_begin, nullptr, k,
                     "expected " + std::to_string(expected) + " values on this row, found " + std::to_string(k) +
                         (p == end ? " (the data is truncated)" : ""),
                     -1);
  // Translations beyond the bound (they would overflow the float32 archive or leave no bone
  // length): checked after the row so that the number loop above stays as it is.
  const double bound = options_.max_abs_translation;
  for (const int i : position_values_) {
    if (!(std::abs(row[i]) <= bound)) return translation_error(frame, line, line_begin, i);
  }
  out_got_row = true;
  return {};
}

// Value `index` of the row starting at `line_begin` is beyond max_abs_translation: find its
// token again for the column and the text (error path only).
Status BvhParser::translation_error(long long frame, long long line, const char* line_begin, int index) const {
  const char* p = line_begin;
  const char* const end = text_.data() + text_.size();
  const char* tok = p;
  const char* tok_end = p;
  for (int k = 0; k <= index; ++k) {
    while (p != end && is_line_blank(*p)) ++p;
    tok = p;
    while (p != end && !is_space(*p)) ++p;
    tok_end = p;
  }
  const int j = value_joint_[static_cast<size_t>(index)];
  int first = index;
  while (first > 0 && value_joint_[static_cast<size_t>(first - 1)] == j) --first;
  const BvhJointChannels& jc = channels_[static_cast<size_t>(j)];
  const std::string channel = bvh_channel_name(jc.channels[static_cast<size_t>(index - first)]);
  Status st = row_error(frame, line, line_begin, tok, index,
                        channel + ": value " + quoted(std::string_view(tok, static_cast<size_t>(tok_end - tok))) +
                            " is out of range (|value| > " + short_number(options_.max_abs_translation) +
                            " file units, BvhReadOptions::max_abs_translation)",
                        index);
  return Status(ErrorCode::kNumeric, st.message(), st.context());
}

BvhParser::FrameScratch BvhParser::make_scratch() const {
  FrameScratch s;
  s.row.assign(static_cast<size_t>(num_values_) + 1, 0.0);
  const size_t stride = detail::plane_stride(rotating_joint_.size());
  s.angles.assign(3 * stride, 0.0);  // the padding stays 0: finite, and never read back
  s.sines.resize(3 * stride);
  s.cosines.resize(3 * stride);
  s.products.resize(4 * stride);
  s.animated.assign(desc_.joints.size(), 0);
  return s;
}

// One row's numbers -> frame `frame` of the preallocated arrays. Pure in (row, plans): the
// same bits whichever task calls it.
void BvhParser::store_frame(const double* row, size_t frame, FrameScratch& s) {
  const size_t nj = plans_.size();
  const auto slots = static_cast<size_t>(num_position_slots_);
  const size_t num_rotating = rotating_joint_.size();
  const size_t stride = detail::plane_stride(num_rotating);
  const int* src = angle_source_.data();
  double* angles = s.angles.data();
  for (size_t p = 0; p < 3; ++p)
    for (size_t r = 0; r < num_rotating; ++r) angles[p * stride + r] = row[src[p * num_rotating + r]];
  detail::half_angle_sincos_deg(angles, s.sines.data(), s.cosines.data(), 3 * stride);
  detail::axis_products(s.sines.data(), s.cosines.data(), rotating_parity_.data(), num_rotating, stride,
                        s.products.data());
  Quat* rotations = motion_.local_rotations.data() + frame * nj;
  for (size_t r = 0; r < num_rotating; ++r)
    detail::store_quat_from_products(rotating_axes_[r], s.products.data(), stride, r, rotations[rotating_joint_[r]]);
  for (const int j : still_joint_) rotations[j] = Quat::Identity();
  Vec3* slot_out = slot_translations_.data() + frame * slots;
  for (const int j : positioned_joint_) {
    const JointPlan& plan = plans_[static_cast<size_t>(j)];
    Vec3 t = offsets_[static_cast<size_t>(j)];
    for (int a = 0; a < 3; ++a) {
      if (plan.position_value[a] >= 0) t[a] = row[plan.position_value[a]];
    }
    if (j == 0) {
      motion_.root_translations[frame] = t;
    } else {
      if ((t - offsets_[static_cast<size_t>(j)]).cwiseAbs().maxCoeff() > translation_tol_)
        s.animated[static_cast<size_t>(j)] = 1;
      slot_out[plan.position_slot] = t;
    }
  }
}

// Large MOTION blocks: split into line-aligned chunks, count lines and rows per chunk (so every
// row knows its frame and its line), then parse the chunks in parallel into the arrays sized
// once to the exact row count. Errors: the chunk with the lowest line wins, so the message is
// the serial one whatever the split. Lone '\r' line ends (old Mac files) are left to the serial
// path (`out_done` false): the chunk split looks for '\n' only.
Status BvhParser::parse_rows_parallel(const char* const begin, const char* const end, bool& out_done) {
  out_done = false;
  const auto bytes = static_cast<size_t>(end - begin);
  constexpr size_t kChunkBytes = size_t{1} << 18;
  const size_t wanted = std::clamp<size_t>(bytes / kChunkBytes, 1, 4096);
  struct Chunk {
    const char* begin = nullptr;
    const char* end = nullptr;
    long long lines = 0;  // line ends inside
    long long rows = 0;   // non-blank lines
    bool lone_cr = false;
    long long first_line = 0;
    long long first_frame = 0;
    // Pass 2 results.
    Status error;
    bool failed = false;
    long long last_row_line = 0;
    long long extra_line = 0;  // line of row number num_frames_ when this chunk holds it
    std::vector<std::uint8_t> animated;
  };
  std::vector<Chunk> chunks;
  chunks.reserve(wanted);
  const char* at = begin;
  for (size_t i = 1; i <= wanted && at < end; ++i) {
    const char* stop = i == wanted ? end : begin + bytes / wanted * i;
    if (stop < at) stop = at;
    if (stop < end) {
      const void* nl = std::memchr(stop, '\n', static_cast<size_t>(end - stop));
      stop = nl ? static_cast<const char*>(nl) + 1 : end;
    }
    Chunk c;
    c.begin = at;
    c.end = stop;
    chunks.push_back(std::move(c));
    at = stop;
  }
  const auto num_chunks = static_cast<long long>(chunks.size());
  try {
    tbb::parallel_for(tbb::blocked_range<long long>(0, num_chunks, 1), [&](const tbb::blocked_range<long long>& r) {
      for (long long ci = r.begin(); ci != r.end(); ++ci) {
        Chunk& c = chunks[static_cast<size_t>(ci)];
        const char* q = c.begin;
        while (q < c.end) {
          const void* nl = std::memchr(q, '\n', static_cast<size_t>(c.end - q));
          const char* line_end = nl ? static_cast<const char*>(nl) : c.end;
          const char* e = line_end;
          if (e > q && e[-1] == '\r') --e;
          if (e > q && std::memchr(q, '\r', static_cast<size_t>(e - q)) != nullptr) c.lone_cr = true;
          const char* b = q;
          while (b < e && is_line_blank(*b)) ++b;
          if (b < e) ++c.rows;
          if (nl) ++c.lines;
          q = nl ? line_end + 1 : c.end;
        }
      }
    });
  } catch (...) {
    return fail(ErrorCode::kInternal, "parallel BVH row scan failed (out of memory?)", 0);
  }
  long long line = line_;
  long long rows = 0;
  for (Chunk& c : chunks) {
    if (c.lone_cr) return {};  // serial path
    c.first_line = line;
    c.first_frame = rows;
    line += c.lines;
    rows += c.rows;
  }
  out_done = true;
  const long long frames = std::min(rows, num_frames_);
  const auto nj = plans_.size();
  const auto slots = static_cast<size_t>(num_position_slots_);
  // Exact sizes (the rows exist in the bytes); each page is first touched by the task that fills it.
  motion_.root_translations.resize(static_cast<size_t>(frames));
  motion_.local_rotations.resize(static_cast<size_t>(frames) * nj);
  slot_translations_.resize(static_cast<size_t>(frames) * slots);
  try {
    tbb::parallel_for(tbb::blocked_range<long long>(0, num_chunks, 1), [&](const tbb::blocked_range<long long>& r) {
      FrameScratch s = make_scratch();
      for (long long ci = r.begin(); ci != r.end(); ++ci) {
        Chunk& c = chunks[static_cast<size_t>(ci)];
        if (c.first_frame > num_frames_) continue;
        std::fill(s.animated.begin(), s.animated.end(), std::uint8_t{0});
        const char* p = c.begin;
        long long row_line = c.first_line;
        long long frame = c.first_frame;
        while (p < c.end) {
          if (frame >= num_frames_) {
            // Only the line of the first extra row is needed (for the warning).
            const char* b = p;
            while (b < c.end && is_line_blank(*b)) ++b;
            if (b < c.end && *b != '\n' && *b != '\r') {
              c.extra_line = row_line;
              break;
            }
          } else {
            bool got = false;
            Status st = read_one_row(frame, row_line, p, c.end, s.row.data(), got);
            if (!st.ok()) {
              c.error = std::move(st);
              c.failed = true;
              break;
            }
            if (got) {
              store_frame(s.row.data(), static_cast<size_t>(frame), s);
              c.last_row_line = row_line;
              ++frame;
            }
          }
          const void* nl = std::memchr(p, '\n', static_cast<size_t>(c.end - p));
          if (!nl) break;
          p = static_cast<const char*>(nl) + 1;
          ++row_line;
        }
        c.animated = s.animated;
      }
    });
  } catch (...) {
    return fail(ErrorCode::kInternal, "parallel BVH row parse failed (out of memory?)", 0);
  }
  long long last_row_line = data_line_;
  long long extra_line = 0;
  for (const Chunk& c : chunks) {
    if (c.failed) return c.error;  // lowest line: chunks are in line order
    if (c.last_row_line > 0) last_row_line = c.last_row_line;
    if (c.extra_line > 0 && extra_line == 0) extra_line = c.extra_line;
    for (size_t j = 0; j < c.animated.size(); ++j) animated_[j] |= c.animated[j];
  }
  frames_read_ = frames;
  if (rows < num_frames_) {
    ErrorContext ctx;
    ctx.file = path_;
    ctx.line = clamp_int(last_row_line);
    return Status(ErrorCode::kParse,
                  "truncated MOTION data: Frames says " + std::to_string(num_frames_) + ", but the data ends after " +
                      std::to_string(rows) + " frames",
                  std::move(ctx));
  }
  if (rows > num_frames_)
    warn(extra_line, "Frames says " + std::to_string(num_frames_) + ", but the data has " +
                         std::to_string(rows - num_frames_) + " more row(s) from this line on; read the first " +
                         std::to_string(num_frames_) + " frames");
  return {};
}

Status BvhParser::parse_rows() {
  const auto num_joints = static_cast<int>(desc_.joints.size());
  // Per-joint plans and the row index -> joint map.
  plans_.resize(static_cast<size_t>(num_joints));
  value_joint_.reserve(static_cast<size_t>(num_values_));
  int value = 0;
  for (int j = 0; j < num_joints; ++j) {
    const BvhJointChannels& jc = channels_[static_cast<size_t>(j)];
    JointPlan& plan = plans_[static_cast<size_t>(j)];
    plan.order = jc.rotation_order;
    plan.has_rotation = jc.has_rotation();
    const EulerAxes axes = euler_axes(jc.rotation_order);
    plan.axes = axes;
    const int axis_slot[3] = {axes.first == 0 ? 0 : axes.second == 0 ? 1 : 2,
                              axes.first == 1 ? 0 : axes.second == 1 ? 1 : 2,
                              axes.first == 2 ? 0 : axes.second == 2 ? 1 : 2};
    bool uses_position = false;
    for (BvhChannel c : jc.channels) {
      value_joint_.push_back(j);
      if (is_position_channel(c)) {
        position_values_.push_back(value);
        plan.position_value[channel_axis(c)] = value;
        uses_position = true;
      } else {
        plan.rotation_value[axis_slot[channel_axis(c)]] = value;
      }
      ++value;
    }
    // Undeclared rotation axes read the zero slot at the end of the row.
    for (int& v : plan.rotation_value) v = v < 0 ? num_values_ : v;
    if (j > 0 && uses_position) {
      if (options_.ignore_non_root_positions) {
        plan.position_value[0] = plan.position_value[1] = plan.position_value[2] = -1;
      } else {
        plan.position_slot = num_position_slots_++;
      }
    }
  }
  // Rotation angles of a row gathered into three planes (first, second, third declared angle
  // of every rotating joint), so that sines, cosines and axis products come from vectorised loops.
  for (int j = 0; j < num_joints; ++j) {
    const JointPlan& plan = plans_[static_cast<size_t>(j)];
    if (plan.has_rotation) {
      rotating_joint_.push_back(j);
      rotating_axes_.push_back(plan.axes);
      rotating_parity_.push_back(detail::axes_parity(plan.axes));
    } else {
      still_joint_.push_back(j);
    }
    if (j == 0 || plan.position_slot >= 0) positioned_joint_.push_back(j);
  }
  for (int a = 0; a < 3; ++a) {
    for (const int j : rotating_joint_) angle_source_.push_back(plans_[static_cast<size_t>(j)].rotation_value[a]);
  }
  animated_.assign(static_cast<size_t>(num_joints), 0);
  for (const JointDesc& jd : desc_.joints) offsets_.push_back(jd.offset);
  {
    // The rest pose's size: the largest extent of the box around its joints.
    std::vector<Vec3> rest(static_cast<size_t>(num_joints));
    Vec3 lo = Vec3::Zero(), hi = Vec3::Zero();
    for (int j = 0; j < num_joints; ++j) {
      const auto ju = static_cast<size_t>(j);
      const int p = parent_index_[ju];
      rest[ju] = p < 0 ? offsets_[ju] : rest[static_cast<size_t>(p)] + offsets_[ju];
      if (j == 0) lo = hi = rest[ju];
      lo = lo.cwiseMin(rest[ju]);
      hi = hi.cwiseMax(rest[ju]);
    }
    const double size = num_joints > 0 ? (hi - lo).maxCoeff() : 0.0;
    translation_tol_ = std::isfinite(size) ? options_.translation_tolerance * size : 0.0;
  }

  const char* p = text_.data() + pos_;
  const char* const end = text_.data() + text_.size();
  const auto remaining = static_cast<long long>(end - p);
  if (num_values_ > 0 && num_frames_ > 0 && remaining >= options_.parallel_min_bytes) {
    // The hash cannot be parallel (a fifth of a 200k-frame clip's read stage at 2 threads):
    // it runs as a task beside the parallel parse (at one thread, after it).
    tbb::task_group hashing;
    if (options_.hash_sha256) hashing.run([&] { sha256_ = detail::Sha256Stream(text_).finish(); });
    bool done = false;
    Status st = parse_rows_parallel(p, end, done);
    hashing.wait();
    MOTIONMILL_RETURN_IF_ERROR(std::move(st));
    if (done) return {};
  }
  if (options_.hash_sha256 && sha256_.empty()) {
    hash_.emplace(text_);
    hash_->catch_up_to(p);  // the header
    in_step_hash_ = &*hash_;
  }
  FrameScratch scratch = make_scratch();
  // Never reserve more frames than the remaining bytes can hold (>= 2 bytes per value, >= 1 per line).
  const long long capacity =
      std::min(num_frames_, num_values_ > 0 ? remaining / (2LL * num_values_) + 1 : remaining + 1);
  // Sized once (Eigen types are not initialised by resize), trimmed to the frames read at the end.
  const auto nj = static_cast<size_t>(num_joints);
  const auto slots = static_cast<size_t>(num_position_slots_);
  size_t frame_capacity = static_cast<size_t>(capacity);
  motion_.root_translations.resize(frame_capacity);
  motion_.local_rotations.resize(frame_capacity * nj);
  slot_translations_.resize(frame_capacity * slots);

  long long last_row_line = data_line_;
  while (frames_read_ < num_frames_) {
    if (p == end) {
      ErrorContext ctx;
      ctx.file = path_;
      ctx.line = clamp_int(last_row_line);
      return Status(ErrorCode::kParse,
                    "truncated MOTION data: Frames says " + std::to_string(num_frames_) + ", but the data ends after " +
                        std::to_string(frames_read_) + " frames",
                    std::move(ctx));
    }
    bool got = false;
    MOTIONMILL_RETURN_IF_ERROR(read_one_row(frames_read_, line_, p, end, scratch.row.data(), got));
    if (got) {
      last_row_line = line_;
      const auto frame = static_cast<size_t>(frames_read_);
      if (frame == frame_capacity) {  // cannot happen with the bound above; stay safe anyway
        frame_capacity = frame_capacity * 2 + 1;
        motion_.root_translations.resize(frame_capacity);
        motion_.local_rotations.resize(frame_capacity * nj);
        slot_translations_.resize(frame_capacity * slots);
      }
      store_frame(scratch.row.data(), frame, scratch);
      ++frames_read_;
    }
    // End of this line.
    bool line_ended = false;
    if (p != end && *p == '\r') {
      ++p;
      line_ended = true;
    }
    if (p != end && *p == '\n') {
      ++p;
      line_ended = true;
    }
    if (line_ended) new_line();
  }
  animated_ = scratch.animated;
  motion_.root_translations.resize(static_cast<size_t>(frames_read_));
  motion_.local_rotations.resize(static_cast<size_t>(frames_read_) * nj);
  slot_translations_.resize(static_cast<size_t>(frames_read_) * slots);
  // More data than Frames says: keep Frames rows (a lenient reader's choice) and say so.
  const char* q = p;
  long long extra_rows = 0;
  long long first_extra_line = 0;
  long long line = line_;
  while (q != end) {
    const char* line_begin = q;
    bool blank = true;
    while (q != end && *q != '\n' && *q != '\r') {
      if (!is_line_blank(*q)) blank = false;
      ++q;
    }
    (void)line_begin;
    if (!blank) {
      ++extra_rows;
      if (first_extra_line == 0) first_extra_line = line;
    }
    if (q != end && *q == '\r') ++q;
    if (q != end && *q == '\n') ++q;
    ++line;
  }
  if (extra_rows > 0)
    warn(first_extra_line, "Frames says " + std::to_string(num_frames_) + ", but the data has " +
                               std::to_string(extra_rows) + " more row(s) from this line on; read the first " +
                               std::to_string(num_frames_) + " frames");
  return {};
}

Result<BvhData> BvhParser::run() {
  {
    const std::filesystem::path p(path_);
    desc_.name = p.stem().string();
  }
  MOTIONMILL_RETURN_IF_ERROR(parse_hierarchy());
  MOTIONMILL_RETURN_IF_ERROR(parse_motion_header());

  // Build once to validate, then again with the up axis that the motion shows.
  Result<Skeleton> first = build_skeleton(desc_);
  if (!first.ok()) return std::move(first).take_status().with_file(path_);

  MOTIONMILL_RETURN_IF_ERROR(parse_rows());
  if (hash_) sha256_ = hash_->finish();

  BvhData out;
  out.sha256 = std::move(sha256_);
  out.frame_time = frame_time_;
  out.channels = std::move(channels_);
  out.warnings = std::move(warnings_);
  motion_.fps = 1.0 / frame_time_;
  motion_.num_joints = first->num_joints();
  const auto num_joints = static_cast<size_t>(motion_.num_joints);
  if (std::find(animated_.begin(), animated_.end(), std::uint8_t{1}) != animated_.end()) {
    const auto frames = static_cast<size_t>(frames_read_);
    const auto slots = static_cast<size_t>(num_position_slots_);
    motion_.joint_translations.resize(frames * num_joints);
    for (size_t f = 0; f < frames; ++f) {
      Vec3* dst = motion_.joint_translations.data() + f * num_joints;
      dst[0] = motion_.root_translations[f];
      for (size_t j = 1; j < num_joints; ++j) {
        const int slot = plans_[j].position_slot;
        dst[j] = slot >= 0 && animated_[j] ? slot_translations_[f * slots + static_cast<size_t>(slot)]
                                           : first->offset(static_cast<JointIndex>(j));
      }
    }
    motion_.translation_animated = std::move(animated_);
  }
  out.up = guess_clip_up_axis(*first, motion_);
  desc_.up_axis = out.up.axis;
  Result<Skeleton> skeleton = build_skeleton(desc_);
  if (!skeleton.ok()) return std::move(skeleton).take_status().with_file(path_);
  out.skeleton = std::move(skeleton).value();
  out.motion = std::move(motion_);
  return out;
}

}  // namespace

Result<BvhData> parse_bvh(std::string_view text, const std::string& path_for_messages, const BvhReadOptions& options) {
  BvhParser parser(text, path_for_messages, options);
  return parser.run();
}

Result<BvhData> read_bvh(const std::string& path, const BvhReadOptions& options) {
  MOTIONMILL_ASSIGN_OR_RETURN(const LargeVector<char> text, read_file_bytes(path));
  return parse_bvh(std::string_view(text.data(), text.size()), path, options);
}

}  // namespace motionmill::io
