#include "engine/core/status.h"

namespace motionmill {

const char* error_code_name(ErrorCode code) {
  switch (code) {
    case ErrorCode::kOk: return "ok";
    case ErrorCode::kInvalidArgument: return "invalid argument";
    case ErrorCode::kParse: return "parse error";
    case ErrorCode::kBadStructure: return "bad structure";
    case ErrorCode::kNumeric: return "numeric error";
    case ErrorCode::kNotFound: return "not found";
    case ErrorCode::kConfig: return "config error";
    case ErrorCode::kIo: return "I/O error";
    case ErrorCode::kHdf5: return "HDF5 error";
    case ErrorCode::kUnsupported: return "unsupported";
    case ErrorCode::kInternal: return "internal error";
  }
  return "unknown error";
}

Status&& Status::with_file(std::string file) && {
  if (context_.file.empty()) context_.file = std::move(file);
  return std::move(*this);
}

Status&& Status::with_clip(std::string clip) && {
  if (context_.clip.empty()) context_.clip = std::move(clip);
  return std::move(*this);
}

std::string Status::to_string() const {
  if (ok()) return "ok";
  std::string out;
  const ErrorContext& c = context_;
  if (!c.file.empty()) {
    out += c.file;
    if (c.line > 0) {
      out += ":" + std::to_string(c.line);
      if (c.column > 0) out += ":" + std::to_string(c.column);
    } else if (!c.dataset.empty()) {
      out += ":" + c.dataset;
    }
    out += ": error: ";
  } else if (!c.clip.empty()) {
    out += c.clip + ": ";
  } else {
    out += "error: ";
  }
  if (!c.file.empty() && !c.clip.empty()) out += "clip \"" + c.clip + "\": ";
  if (c.file.empty() && c.line == 0 && !c.dataset.empty()) out += c.dataset + ": ";
  if (c.frame >= 0) out += "frame " + std::to_string(c.frame) + (c.joint.empty() ? ": " : ", ");
  if (!c.joint.empty()) out += "joint \"" + c.joint + "\": ";
  out += message_;
  return out;
}

}  // namespace motionmill
