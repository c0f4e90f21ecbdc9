#pragma once
// Status: the outcome of an operation that can fail on bad input or on the environment.
// A Status carries a code, a message and an ErrorContext (file, line, column, dataset,
// clip, joint, frame) and prints in the one form users see, e.g.
//   walk_01.bvh:132:7: error: joint "LeftForeArm": CHANNELS says 3, found 2 values
//   lib.h5:/clips/walk_01/rotations: error: shape [240,52,4], expected [240,53,4]
//   walk_01: frame 88, joint "Spine2": rotation not unit length (|q| = 1.37)
// Programmer errors (broken invariants) are asserts, not Statuses.

#include <string>
#include <utility>

namespace motionmill {

enum class ErrorCode {
  kOk = 0,
  kInvalidArgument,  // a caller-supplied value is out of its documented range
  kParse,            // a file's text does not follow its format
  kBadStructure,     // a skeleton, mapping or archive layout that cannot be used
  kNumeric,          // NaN/Inf, non-unit quaternion, absurd sizes
  kNotFound,         // a file, joint, clip or key that does not exist
  kConfig,           // a job/rig/skeleton config error
  kIo,               // the operating system said no
  kHdf5,             // the HDF5 library said no
  kUnsupported,      // valid input this version does not handle
  kInternal,         // a bug: please report
};

const char* error_code_name(ErrorCode code);

struct ErrorContext {
  std::string file;     // path as given by the user
  int line = 0;         // 1-based; 0 = none
  int column = 0;       // 1-based; 0 = none
  std::string dataset;  // HDF5 object path or config key path
  std::string clip;
  std::string joint;
  long long frame = -1;  // -1 = none
};

class [[nodiscard]] Status {
 public:
  Status() = default;  // ok
  Status(ErrorCode code, std::string message, ErrorContext context = {})
      : code_(code), message_(std::move(message)), context_(std::move(context)) {}

  static Status ok_status() { return {}; }

  bool ok() const { return code_ == ErrorCode::kOk; }
  explicit operator bool() const { return ok(); }
  ErrorCode code() const { return code_; }
  const std::string& message() const { return message_; }
  const ErrorContext& context() const { return context_; }
  ErrorContext& context() { return context_; }

  // Adds context that the failing layer did not know (e.g. the file a parser read).
  // Fields already set are kept.
  Status&& with_file(std::string file) &&;
  Status&& with_clip(std::string clip) &&;

  // "file:line:col: error: frame 3, joint "X": message"; "ok" when ok.
  std::string to_string() const;

 private:
  ErrorCode code_ = ErrorCode::kOk;
  std::string message_;
  ErrorContext context_;
};

// Shorthands for the common cases.
inline Status error(ErrorCode code, std::string message, ErrorContext context = {}) {
  return Status(code, std::move(message), std::move(context));
}

}  // namespace motionmill

// Returns early from the enclosing function when `expr` is not ok.
#define MOTIONMILL_RETURN_IF_ERROR(expr)               \
  do {                                                 \
    ::motionmill::Status motionmill_status_ = (expr);  \
    if (!motionmill_status_.ok()) return motionmill_status_; \
  } while (false)
