#pragma once
// Job configs and fixture lists for the end-to-end tests: the valid BVH fixtures in
// tests/data/bvh (invalid/ excluded), a TOML job writer, and a BVH "stretcher" that makes
// long clips by repeating a fixture's MOTION rows.

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "tests/common/test_util.h"
#include "tests/tools/cli/run_cli.h"

namespace motionmill::test {

// Every .bvh directly in tests/data/bvh (not invalid/), sorted by file name.
inline std::vector<std::string> valid_bvh_fixtures() {
  std::vector<std::string> out;
  for (const auto& e : std::filesystem::directory_iterator(data_path("bvh")))
    if (e.is_regular_file() && e.path().extension() == ".bvh") out.push_back(e.path().string());
  std::sort(out.begin(), out.end());
  return out;
}

inline std::string toml_quote(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

// A job config: [source] files (absolute or relative to the config), [output] archive, then
// `tables` verbatim (e.g. "[target.scale]\ndefault = 1.1\n").
inline std::string job_toml(const std::vector<std::string>& files, const std::string& archive,
                            const std::string& tables, const std::string& source_extra = "") {
  std::ostringstream s;
  s << "[source]\nfiles = [";
  for (size_t i = 0; i < files.size(); ++i) s << (i ? ",\n  " : "") << toml_quote(files[i]);
  s << "]\n" << source_extra << "\n" << tables << "\n[output]\narchive = " << toml_quote(archive) << "\n";
  return s.str();
}

// Writes `path` as a copy of `fixture` whose MOTION holds `frames` rows, cycling through the
// fixture's rows (a repeated clip: real data, any length). Returns false when the fixture
// has no "Frames:" line.
inline bool write_stretched_bvh(const std::string& fixture, const std::string& path, long long frames) {
  const std::string text = read_text(fixture);
  const size_t frames_at = text.find("Frames:");
  if (frames_at == std::string::npos) return false;
  const size_t frames_eol = text.find('\n', frames_at);
  const size_t time_eol = text.find('\n', frames_eol + 1);
  if (frames_eol == std::string::npos || time_eol == std::string::npos) return false;
  std::vector<std::string> rows;
  std::istringstream body(text.substr(time_eol + 1));
  for (std::string line; std::getline(body, line);) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find_first_not_of(" \t") != std::string::npos) rows.push_back(line);
  }
  if (rows.empty()) return false;
  std::ofstream out(path, std::ios::binary);
  out << text.substr(0, frames_at) << "Frames: " << frames << "\n"
      << text.substr(frames_eol + 1, time_eol - frames_eol);
  for (long long f = 0; f < frames; ++f) out << rows[static_cast<size_t>(f) % rows.size()] << "\n";
  return static_cast<bool>(out);
}

}  // namespace motionmill::test
