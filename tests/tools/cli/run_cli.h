#pragma once
// Runs the motionmill CLI (MOTIONMILL_CLI_PATH) as a child process for end-to-end tests:
// arguments, optional environment changes and working directory in; exit code, stdout and
// stderr out, with a timeout (the child is killed with SIGKILL when it runs over, and the
// result says so). Also a fresh temporary directory per test and small file helpers.
//
// Launcher variables (SLURM_*, OMPI_*, PMI_*) are removed from the child's environment
// unless the test sets them, so a suite run under mpirun or Slurm still tests unsharded
// runs. Header-only: every tests/tools/<module>/ executable includes it.

#include <fcntl.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

extern char** environ;

namespace motionmill::test {

struct CliResult {
  int exit_code = -1;     // the child's exit status; -1 when it died from a signal
  int signal = 0;         // the signal that ended it, or 0
  bool timed_out = false;
  std::string out, err;
  double seconds = 0;
  double cpu_seconds = 0;  // user + system CPU time of the child (> seconds: several cores busy)
};

// How to run the child.
struct CliOptions {
  std::map<std::string, std::optional<std::string>> env;  // value: set; nullopt: unset
  std::string cwd;                                        // "" = the test's own
  double timeout_seconds = 120;
};

inline std::string read_text(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), {});
}

inline void write_text(const std::string& path, const std::string& text) {
  std::filesystem::create_directories(std::filesystem::path(path).parent_path());
  std::ofstream f(path, std::ios::binary);
  f << text;
}

// A fresh directory under $TMPDIR (or /tmp), removed with its contents at destruction
// (kept when MOTIONMILL_KEEP_TEST_DIRS is set, to look at a failure).
class TempDir {
 public:
  TempDir() {
    const char* base = std::getenv("TMPDIR");
    std::string pattern = std::string(base && *base ? base : "/tmp") + "/motionmill-e2e-XXXXXX";
    std::vector<char> buf(pattern.begin(), pattern.end());
    buf.push_back('\0');
    if (::mkdtemp(buf.data()) == nullptr) {
      ADD_FAILURE() << "mkdtemp failed for " << pattern;
      return;
    }
    path_ = buf.data();
  }
  ~TempDir() {
    if (path_.empty() || std::getenv("MOTIONMILL_KEEP_TEST_DIRS")) return;
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  const std::string& path() const { return path_; }
  std::string operator/(const std::string& relative) const { return path_ + "/" + relative; }

 private:
  std::string path_;
};

// A child that runs while the test does something else (kill -9 tests).
struct CliProcess {
  pid_t pid = -1;
  std::string out_path, err_path;
  std::chrono::steady_clock::time_point start;
};

inline bool is_launcher_variable(const std::string& name) {
  for (const char* prefix : {"SLURM_", "OMPI_", "PMI_", "PMIX_"})
    if (name.rfind(prefix, 0) == 0) return true;
  return false;
}

// Starts `program args...` (program: an absolute path); stdout/stderr go to files in
// `scratch_dir`.
inline CliProcess start_program(const std::string& program, const std::vector<std::string>& args,
                                const CliOptions& options, const std::string& scratch_dir) {
  static int counter = 0;
  CliProcess p;
  const std::string stem = scratch_dir + "/cli-" + std::to_string(::getpid()) + "-" + std::to_string(counter++);
  p.out_path = stem + ".out";
  p.err_path = stem + ".err";

  // Everything the child needs is built before fork (no allocation between fork and exec).
  std::vector<std::string> argv_s;
  argv_s.push_back(program);
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& s : argv_s) argv.push_back(s.data());
  argv.push_back(nullptr);

  std::vector<std::string> env_s;
  for (char** e = environ; *e; ++e) {
    const std::string entry(*e);
    const std::string name = entry.substr(0, entry.find('='));
    if (options.env.count(name) || is_launcher_variable(name)) continue;
    env_s.push_back(entry);
  }
  for (const auto& [name, value] : options.env)
    if (value) env_s.push_back(name + "=" + *value);
  std::vector<char*> envp;
  for (std::string& s : env_s) envp.push_back(s.data());
  envp.push_back(nullptr);

  const int out_fd = ::open(p.out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  const int err_fd = ::open(p.err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  const int null_fd = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
  if (out_fd < 0 || err_fd < 0 || null_fd < 0) {
    ADD_FAILURE() << "cannot create " << stem << ".out/.err";
    return p;
  }
  p.start = std::chrono::steady_clock::now();
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::dup2(null_fd, STDIN_FILENO);
    ::dup2(out_fd, STDOUT_FILENO);
    ::dup2(err_fd, STDERR_FILENO);
    if (!options.cwd.empty() && ::chdir(options.cwd.c_str()) != 0) ::_exit(126);
    ::execve(argv[0], argv.data(), envp.data());
    ::_exit(127);
  }
  ::close(out_fd);
  ::close(err_fd);
  ::close(null_fd);
  if (pid < 0) ADD_FAILURE() << "fork failed";
  p.pid = pid;
  return p;
}

// Starts `motionmill args...`.
inline CliProcess start_cli(const std::vector<std::string>& args, const CliOptions& options,
                            const std::string& scratch_dir) {
  return start_program(MOTIONMILL_CLI_PATH, args, options, scratch_dir);
}

// Waits for the child (killing it with SIGKILL after `timeout_seconds`) and collects it.
inline CliResult finish_cli(CliProcess& p, double timeout_seconds) {
  CliResult r;
  if (p.pid <= 0) return r;
  int status = 0;
  rusage usage{};
  for (;;) {
    const pid_t done = ::wait4(p.pid, &status, WNOHANG, &usage);
    if (done == p.pid) break;
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - p.start).count();
    if (elapsed > timeout_seconds) {
      ::kill(p.pid, SIGKILL);
      ::wait4(p.pid, &status, 0, &usage);
      r.timed_out = true;
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  p.pid = -1;
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - p.start).count();
  const auto tv = [](const timeval& t) { return static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_usec); };
  r.cpu_seconds = tv(usage.ru_utime) + tv(usage.ru_stime);
  if (WIFEXITED(status)) r.exit_code = WEXITSTATUS(status);
  if (WIFSIGNALED(status)) r.signal = WTERMSIG(status);
  r.out = read_text(p.out_path);
  r.err = read_text(p.err_path);
  std::error_code ec;
  std::filesystem::remove(p.out_path, ec);
  std::filesystem::remove(p.err_path, ec);
  return r;
}

// Runs `motionmill args...` to completion. Scratch files go to $TMPDIR (or /tmp).
inline CliResult run_cli(const std::vector<std::string>& args, const CliOptions& options = {}) {
  const char* base = std::getenv("TMPDIR");
  CliProcess p = start_cli(args, options, base && *base ? base : "/tmp");
  return finish_cli(p, options.timeout_seconds);
}

// Runs another program to completion (e.g. mpirun).
inline CliResult run_program(const std::string& program, const std::vector<std::string>& args,
                             const CliOptions& options = {}) {
  const char* base = std::getenv("TMPDIR");
  CliProcess p = start_program(program, args, options, base && *base ? base : "/tmp");
  return finish_cli(p, options.timeout_seconds);
}

// The absolute path of `name` on PATH, or "".
inline std::string find_on_path(const std::string& name) {
  const char* path = std::getenv("PATH");
  std::istringstream dirs(path ? path : "");
  for (std::string dir; std::getline(dirs, dir, ':');) {
    const std::string candidate = dir + "/" + name;
    if (!dir.empty() && ::access(candidate.c_str(), X_OK) == 0) return candidate;
  }
  return "";
}

// For failure messages: the command and what it printed.
inline std::string describe(const std::vector<std::string>& args, const CliResult& r) {
  std::ostringstream s;
  s << "motionmill";
  for (const std::string& a : args) s << " " << a;
  s << "\n  exit " << r.exit_code << (r.signal ? " signal " + std::to_string(r.signal) : "")
    << (r.timed_out ? " (timed out)" : "") << "\n  stdout:\n" << r.out << "\n  stderr:\n" << r.err;
  return s.str();
}

}  // namespace motionmill::test
