#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstring>

#include "io/common/little_endian.h"
#include "io/common/text_file.h"
#include "io/positions/positions.h"

namespace motionmill::io {

namespace {

Status npy_error(const std::string& path, std::string message, long long frame = -1) {
  ErrorContext ctx;
  ctx.file = path;
  ctx.frame = frame;
  return Status(ErrorCode::kParse, std::move(message), std::move(ctx));
}

// The header is a Python dict literal such as
//   {'descr': '<f8', 'fortran_order': False, 'shape': (4, 5, 3), }
// This is a minimal scanner for exactly that grammar (strings, True/False, int tuples).
class HeaderScanner {
 public:
  explicit HeaderScanner(std::string_view s) : s_(s) {}
  void skip_ws() {
    while (pos_ < s_.size() && (s_[pos_] == ' ' || s_[pos_] == '\t' || s_[pos_] == '\n' || s_[pos_] == '\r')) ++pos_;
  }
  bool eat(char c) {
    skip_ws();
    if (pos_ < s_.size() && s_[pos_] == c) {
      ++pos_;
      return true;
    }
    return false;
  }
  bool peek(char c) {
    skip_ws();
    return pos_ < s_.size() && s_[pos_] == c;
  }
  bool string(std::string& out) {
    skip_ws();
    if (pos_ >= s_.size() || (s_[pos_] != '\'' && s_[pos_] != '"')) return false;
    const char q = s_[pos_++];
    const size_t end = s_.find(q, pos_);
    if (end == std::string_view::npos) return false;
    out.assign(s_.substr(pos_, end - pos_));
    pos_ = end + 1;
    return true;
  }
  bool word(std::string& out) {
    skip_ws();
    const size_t b = pos_;
    while (pos_ < s_.size() && std::isalpha(static_cast<unsigned char>(s_[pos_]))) ++pos_;
    out.assign(s_.substr(b, pos_ - b));
    return !out.empty();
  }
  bool integer(unsigned long long& out) {
    skip_ws();
    const size_t b = pos_;
    unsigned long long v = 0;
    while (pos_ < s_.size() && s_[pos_] >= '0' && s_[pos_] <= '9') {
      if (v > (~0ull - 9) / 10) return false;  // absurd dimension: overflow
      v = v * 10 + static_cast<unsigned>(s_[pos_] - '0');
      ++pos_;
    }
    // NumPy writes Python ints; an 'L' suffix appears in files from Python 2.
    if (pos_ < s_.size() && s_[pos_] == 'L') ++pos_;
    out = v;
    return pos_ > b;
  }

 private:
  std::string_view s_;
  size_t pos_ = 0;
};

double load_value(const unsigned char* p, size_t item_size) {
  if (item_size == 4) {
    const auto bits = static_cast<std::uint32_t>(load_le(p, 4));
    float f;
    std::memcpy(&f, &bits, 4);
    return f;
  }
  const std::uint64_t bits = load_le(p, 8);
  double d;
  std::memcpy(&d, &bits, 8);
  return d;
}

}  // namespace

Result<PositionsData> parse_npy(std::string_view bytes, const std::string& path) {
  const auto* u = reinterpret_cast<const unsigned char*>(bytes.data());
  static constexpr char kMagic[] = "\x93NUMPY";
  if (bytes.size() < 10 || std::memcmp(bytes.data(), kMagic, 6) != 0)
    return npy_error(path, "not a NumPy .npy file (missing the \\x93NUMPY magic)");
  const int major = u[6];
  size_t header_len = 0, header_start = 0;
  if (major == 1) {
    header_len = static_cast<size_t>(load_le(u + 8, 2));
    header_start = 10;
  } else if (major == 2 || major == 3) {
    if (bytes.size() < 12) return npy_error(path, "truncated .npy header");
    header_len = static_cast<size_t>(load_le(u + 8, 4));
    header_start = 12;
  } else {
    return npy_error(path, ".npy format version " + std::to_string(major) + "." + std::to_string(u[7]) +
                               " is not supported (expected 1.0, 2.0 or 3.0)");
  }
  if (header_len > bytes.size() - header_start)
    return npy_error(path, ".npy header says " + std::to_string(header_len) + " bytes, the file has only " +
                               std::to_string(bytes.size() - header_start) + " after the preamble");
  const std::string_view header = bytes.substr(header_start, header_len);
  const size_t data_start = header_start + header_len;

  std::string descr;
  bool have_descr = false, have_order = false, have_shape = false, fortran = false;
  std::vector<unsigned long long> shape;
  HeaderScanner sc(header);
  const auto bad_header = [&](const std::string& what) {
    return npy_error(path, ".npy header: " + what + " (header: " + std::string(header.substr(0, 200)) + ")");
  };
  if (!sc.eat('{')) return bad_header("expected a dict");
  while (!sc.eat('}')) {
    std::string key;
    if (!sc.string(key) || !sc.eat(':')) return bad_header("expected 'key': value");
    if (key == "descr") {
      if (!sc.string(descr)) return bad_header("descr: expected a string such as '<f8'");
      have_descr = true;
    } else if (key == "fortran_order") {
      std::string w;
      if (!sc.word(w) || (w != "True" && w != "False")) return bad_header("fortran_order: expected True or False");
      fortran = w == "True";
      have_order = true;
    } else if (key == "shape") {
      if (!sc.eat('(')) return bad_header("shape: expected a tuple");
      while (!sc.eat(')')) {
        unsigned long long d = 0;
        if (!sc.integer(d)) return bad_header("shape: expected non-negative integers");
        shape.push_back(d);
        if (!sc.eat(',') && !sc.peek(')')) return bad_header("shape: expected ',' or ')'");
      }
      have_shape = true;
    } else {
      return bad_header("unexpected key '" + key + "'");
    }
    if (!sc.eat(',') && !sc.peek('}')) return bad_header("expected ',' or '}'");
  }
  if (!have_descr || !have_order || !have_shape) return bad_header("needs descr, fortran_order and shape");

  size_t item_size = 0;
  if (descr == "<f4") item_size = 4;
  else if (descr == "<f8") item_size = 8;
  else if (descr == ">f4" || descr == ">f8")
    return npy_error(path, "dtype '" + descr + "' is big-endian; expected '<f4' or '<f8' (little-endian float32/float64)");
  else
    return npy_error(path, "dtype '" + descr + "': expected '<f4' or '<f8' (float32 or float64)");
  if (fortran) return npy_error(path, "fortran_order is True; expected C order (np.ascontiguousarray)");

  std::string shape_text = "(";
  for (size_t i = 0; i < shape.size(); ++i) shape_text += (i ? ", " : "") + std::to_string(shape[i]);
  shape_text += shape.size() == 1 ? ",)" : ")";
  unsigned long long frames = 0, joints = 0;
  if (shape.size() == 3) {
    if (shape[2] != 3) return npy_error(path, "shape " + shape_text + ": expected [frames, joints, 3]");
    frames = shape[0];
    joints = shape[1];
  } else if (shape.size() == 2) {
    if (shape[1] % 3 != 0)
      return npy_error(path, "shape " + shape_text + ": expected [frames, joints*3] (a multiple of 3 columns)");
    frames = shape[0];
    joints = shape[1] / 3;
  } else {
    return npy_error(path, "shape " + shape_text + ": expected [frames, joints, 3] or [frames, joints*3]");
  }
  if (frames == 0) return npy_error(path, "shape " + shape_text + ": zero frames");
  if (joints == 0) return npy_error(path, "shape " + shape_text + ": zero joints");
  if (joints > 1'000'000) return npy_error(path, "shape " + shape_text + ": more than 1000000 joints");

  // Check the shape against the bytes present before allocating anything.
  const size_t data_bytes = bytes.size() - data_start;
  const unsigned long long frame_bytes = joints * 3 * item_size;
  if (frames > data_bytes / frame_bytes || frames * frame_bytes != data_bytes)
    return npy_error(path, "shape " + shape_text + " needs " +
                               (frames > data_bytes / frame_bytes ? std::string("more than ") + std::to_string(data_bytes)
                                                                  : std::to_string(frames * frame_bytes)) +
                               " bytes of data, the file has " + std::to_string(data_bytes));

  PositionsData out;
  out.num_frames = static_cast<long long>(frames);
  out.num_joints = static_cast<int>(joints);
  out.positions.resize(static_cast<size_t>(frames * joints));
  const unsigned char* p = u + data_start;
  static constexpr char kAxis[] = "xyz";
  for (size_t i = 0; i < out.positions.size(); ++i) {
    for (int a = 0; a < 3; ++a, p += item_size) {
      const double v = load_value(p, item_size);
      if (!std::isfinite(v)) {
        const long long frame = static_cast<long long>(i / joints);
        return npy_error(path, "joint " + std::to_string(i % joints) + " " + kAxis[a] + " is " +
                                   (std::isnan(v) ? "NaN" : "Inf") + ": expected a finite number", frame);
      }
      if (std::abs(v) > kMaxAbsPosition) {
        const long long frame = static_cast<long long>(i / joints);
        return npy_error(path, "joint " + std::to_string(i % joints) + " " + kAxis[a] + " is " + std::to_string(v) +
                                   ": out of range (|value| > 1e+09 file units)", frame);
      }
      out.positions[i][a] = v;
    }
  }
  return out;
}

Result<PositionsData> read_npy(const std::string& path) {
  MOTIONMILL_ASSIGN_OR_RETURN(const LargeVector<char> bytes, read_file_bytes(path));
  return parse_npy(std::string_view(bytes.data(), bytes.size()), path);
}

}  // namespace motionmill::io
