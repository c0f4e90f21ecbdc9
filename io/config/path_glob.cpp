#include "io/config/path_glob.h"

#include <fnmatch.h>

#include <algorithm>
#include <filesystem>
#include <system_error>

namespace motionmill::io {

namespace fs = std::filesystem;

namespace {

void walk(const fs::path& dir, const std::vector<std::string>& parts, size_t index,
          std::vector<std::string>& out) {
  std::error_code ec;
  if (index == parts.size()) {
    if (fs::is_regular_file(dir, ec)) out.push_back(dir.lexically_normal().string());
    return;
  }
  if (!fs::is_directory(dir, ec)) return;
  const std::string& part = parts[index];
  const bool last = index + 1 == parts.size();
  if (part == "**") {
    walk(dir, parts, index + 1, out);  // zero directories
    fs::recursive_directory_iterator it(dir, fs::directory_options::skip_permission_denied, ec);
    for (; !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
      const std::string name = it->path().filename().string();
      if (!name.empty() && name[0] == '.') {  // hidden, as with `*`
        if (it->is_directory(ec)) it.disable_recursion_pending();
        continue;
      }
      if (last) {
        // A trailing ** matches every file below (bash globstar).
        if (it->is_regular_file(ec)) out.push_back(it->path().lexically_normal().string());
      } else if (it->is_directory(ec) && !it->is_symlink(ec)) {
        walk(it->path(), parts, index + 1, out);
      }
    }
    return;
  }
  if (!has_glob_chars(part)) {
    walk(dir / part, parts, index + 1, out);
    return;
  }
  fs::directory_iterator it(dir, fs::directory_options::skip_permission_denied, ec);
  for (; !ec && it != fs::directory_iterator(); it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (fnmatch(part.c_str(), name.c_str(), FNM_PERIOD) != 0) continue;
    if (last ? it->is_regular_file(ec) : it->is_directory(ec)) walk(it->path(), parts, index + 1, out);
  }
}

}  // namespace

bool has_glob_chars(std::string_view pattern) {
  return pattern.find_first_of("*?[") != std::string_view::npos;
}

std::vector<std::string> expand_glob(const std::string& pattern) {
  const fs::path p = fs::path(pattern).lexically_normal();
  std::vector<std::string> parts;
  for (const fs::path& part : p.relative_path()) {
    if (part.empty()) continue;  // a trailing separator
    parts.push_back(part.string());
  }
  std::vector<std::string> out;
  walk(p.root_path().empty() ? fs::path(".") : p.root_path(), parts, 0, out);
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

}  // namespace motionmill::io
