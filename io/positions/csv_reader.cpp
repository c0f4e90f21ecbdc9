#include <charconv>
#include <cmath>

#include "io/common/text_file.h"
#include "io/positions/positions.h"

namespace motionmill::io {

namespace {

Status csv_error(const std::string& path, int line, int column, std::string message) {
  ErrorContext ctx;
  ctx.file = path;
  ctx.line = line;
  ctx.column = column;
  return Status(ErrorCode::kParse, std::move(message), std::move(ctx));
}

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r'; }

struct Field {
  std::string_view text;  // trimmed
  int column = 1;         // 1-based column of its first character
};

// Splits one line at commas, trimming blanks around each field.
void split_fields(std::string_view line, std::vector<Field>& out) {
  out.clear();
  size_t start = 0;
  while (true) {
    const size_t comma = line.find(',', start);
    const size_t end = comma == std::string_view::npos ? line.size() : comma;
    size_t b = start, e = end;
    while (b < e && is_space(line[b])) ++b;
    while (e > b && is_space(line[e - 1])) --e;
    out.push_back({line.substr(b, e - b), static_cast<int>(b) + 1});
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
}

// std::from_chars over the whole field; '+' is allowed in front (from_chars rejects it).
bool parse_number(std::string_view s, double& out) {
  if (!s.empty() && s[0] == '+') s.remove_prefix(1);
  if (s.empty()) return false;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), out);
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

std::string excerpt(std::string_view s) {
  constexpr size_t kMax = 40;
  return "\"" + std::string(s.substr(0, kMax)) + (s.size() > kMax ? "...\"" : "\"");
}

// "Hips_x" / "Hips.x" / "Hips:x" -> ("Hips", 0).
bool split_column_name(std::string_view name, std::string_view& base, int& axis) {
  if (name.size() < 3) return false;
  const char sep = name[name.size() - 2];
  const char a = static_cast<char>(name.back() | 0x20);  // lower case
  if ((sep != '_' && sep != '.' && sep != ':') || a < 'x' || a > 'z') return false;
  base = name.substr(0, name.size() - 2);
  axis = a - 'x';
  return true;
}

}  // namespace

Result<PositionsData> parse_csv(std::string_view text, const std::string& path) {
  PositionsData out;
  std::vector<Field> fields;
  size_t expected = 0;  // values per row; 0 = not known yet
  int line_no = 0;
  bool seen_content = false;
  size_t pos = 0;
  while (pos < text.size()) {
    const size_t nl = text.find('\n', pos);
    std::string_view line = text.substr(pos, nl == std::string_view::npos ? std::string_view::npos : nl - pos);
    pos = nl == std::string_view::npos ? text.size() : nl + 1;
    ++line_no;
    size_t first = 0;
    while (first < line.size() && is_space(line[first])) ++first;
    if (first == line.size() || line[first] == '#') continue;
    split_fields(line, fields);

    double probe = 0;
    if (!seen_content && !parse_number(fields[0].text, probe)) {
      // A header row: names x, y, z per joint.
      seen_content = true;
      if (fields.size() % 3 != 0)
        return csv_error(path, line_no, 1, "header has " + std::to_string(fields.size()) +
                                               " columns, expected a multiple of 3 (x, y, z per joint)");
      for (size_t c = 0; c < fields.size(); c += 3) {
        std::string_view joint;
        for (int a = 0; a < 3; ++a) {
          const Field& f = fields[c + static_cast<size_t>(a)];
          std::string_view base;
          int axis = -1;
          if (!split_column_name(f.text, base, axis) || axis != a || (a > 0 && base != joint))
            return csv_error(path, line_no, f.column,
                             "header column " + excerpt(f.text) + ": expected \"" +
                                 (a == 0 ? std::string("Joint") : std::string(joint)) + "_" + "xyz"[a] +
                                 "\" (columns named Joint_x, Joint_y, Joint_z; also Joint.x or Joint:x)");
          if (base.empty()) return csv_error(path, line_no, f.column, "header column " + excerpt(f.text) + ": empty joint name");
          joint = base;
        }
        out.joint_names.emplace_back(joint);
      }
      expected = fields.size();
      continue;
    }
    seen_content = true;
    if (expected == 0) {
      if (fields.size() % 3 != 0)
        return csv_error(path, line_no, 1, "row has " + std::to_string(fields.size()) +
                                               " values, expected a multiple of 3 (x, y, z per joint)");
      expected = fields.size();
    }
    if (fields.size() != expected)
      return csv_error(path, line_no, 1, "row has " + std::to_string(fields.size()) + " values, expected " +
                                             std::to_string(expected));
    for (size_t c = 0; c < fields.size(); c += 3) {
      Vec3 v;
      for (int a = 0; a < 3; ++a) {
        const Field& f = fields[c + static_cast<size_t>(a)];
        double d = 0;
        if (!parse_number(f.text, d)) {
          std::string_view s = f.text;
          if (!s.empty() && s[0] == '+') s.remove_prefix(1);
          const auto r = std::from_chars(s.data(), s.data() + s.size(), d);
          if (r.ec == std::errc::result_out_of_range && r.ptr == s.data() + s.size())
            return csv_error(path, line_no, f.column, "number out of range: " + excerpt(f.text));
          return csv_error(path, line_no, f.column, "expected a number, got " + excerpt(f.text));
        }
        if (!std::isfinite(d))
          return csv_error(path, line_no, f.column, "expected a finite number, got " + excerpt(f.text));
        if (std::abs(d) > kMaxAbsPosition)
          return csv_error(path, line_no, f.column,
                           "value " + excerpt(f.text) + " is out of range (|value| > 1e+09 file units)");
        v[a] = d;
      }
      out.positions.push_back(v);
    }
    ++out.num_frames;
  }
  if (out.num_frames == 0) return csv_error(path, 0, 0, "no data rows (expected one row of x, y, z values per frame)");
  out.num_joints = static_cast<int>(expected / 3);
  return out;
}

Result<PositionsData> read_csv(const std::string& path) {
  MOTIONMILL_ASSIGN_OR_RETURN(const LargeVector<char> text, read_file_bytes(path));
  return parse_csv(std::string_view(text.data(), text.size()), path);
}

}  // namespace motionmill::io
