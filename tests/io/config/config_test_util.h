#pragma once
// Helpers for the config tests: a scratch folder per test and error assertions that check
// the code, file, line and message together.

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "engine/core/status.h"

namespace motionmill::test {

// A fresh folder under the system temp dir, removed when the object dies.
class ScratchDir {
 public:
  ScratchDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = std::filesystem::temp_directory_path() /
            ("motionmill_" + std::string(info ? info->test_suite_name() : "t") + "_" +
             std::string(info ? info->name() : "t") + "_" + std::to_string(::getpid()));
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~ScratchDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;

  const std::filesystem::path& path() const { return path_; }
  std::string str(const std::string& relative = "") const {
    return relative.empty() ? path_.string() : (path_ / relative).lexically_normal().string();
  }
  // Writes `contents` to `relative`, creating folders.
  std::string write(const std::string& relative, const std::string& contents) const {
    const std::filesystem::path p = path_ / relative;
    std::filesystem::create_directories(p.parent_path());
    std::ofstream(p, std::ios::binary) << contents;
    return p.lexically_normal().string();
  }

 private:
  std::filesystem::path path_;
};

// The Status failed with kConfig-like `code`, at `line` (0 = do not check) in `file`, and
// its printed form contains `fragment`.
inline ::testing::AssertionResult failed_at(const Status& s, ErrorCode code, const std::string& file, int line,
                                            const std::string& fragment) {
  if (s.ok()) return ::testing::AssertionFailure() << "expected an error containing \"" << fragment << "\", got ok";
  const std::string text = s.to_string();
  if (s.code() != code)
    return ::testing::AssertionFailure() << "code " << error_code_name(s.code()) << ", expected "
                                         << error_code_name(code) << ": " << text;
  if (s.context().file != file)
    return ::testing::AssertionFailure() << "file \"" << s.context().file << "\", expected \"" << file << "\": " << text;
  if (line > 0 && s.context().line != line)
    return ::testing::AssertionFailure() << "line " << s.context().line << ", expected " << line << ": " << text;
  if (text.find(fragment) == std::string::npos)
    return ::testing::AssertionFailure() << "message lacks \"" << fragment << "\": " << text;
  return ::testing::AssertionSuccess() << text;
}

}  // namespace motionmill::test
