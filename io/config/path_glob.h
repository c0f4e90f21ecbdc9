#pragma once
// Filesystem globbing for job configs: `*`, `?` and `[...]` within one path component
// (fnmatch(3) rules; a leading '.' is matched only explicitly, as a shell does) and `**`
// as a whole component for any number of directories (zero included; a trailing `**`
// matches every file below). Symbolic links to
// directories are not followed by `**` (no cycles).

#include <string>
#include <string_view>
#include <vector>

namespace motionmill::io {

// True when the pattern contains a glob character (* ? [).
bool has_glob_chars(std::string_view pattern);

// Every regular file matching `pattern` (an absolute path), absolute and lexically
// normal, sorted by byte order and de-duplicated. Unreadable directories are skipped.
std::vector<std::string> expand_glob(const std::string& pattern);

}  // namespace motionmill::io
