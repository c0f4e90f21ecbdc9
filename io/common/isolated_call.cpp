#include "io/common/isolated_call.h"

#include <poll.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstring>

namespace motionmill::io {

namespace {

bool write_all(int fd, const std::string& bytes) {
  size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    done += static_cast<size_t>(n);
  }
  return true;
}

// Everything the child writes until it closes the pipe, or false if that takes longer
// than `seconds` (a child stuck on a lock some other thread held at the fork).
bool read_all(int fd, int seconds, std::string& out) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(seconds);
  char buffer[4096];
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) return false;
    pollfd p{fd, POLLIN, 0};
    const int ready = ::poll(&p, 1, static_cast<int>(std::min<long long>(left.count(), 1000)));
    if (ready < 0 && errno != EINTR) return true;  // cannot wait: take what came
    if (ready <= 0) continue;
    const ssize_t n = ::read(fd, buffer, sizeof buffer);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return true;
    out.append(buffer, static_cast<size_t>(n));
  }
}

// The child's reply: 'V' and the value, or 'E', the error code as one byte, the message.
std::string encode(const Result<std::string>& r) {
  if (r.ok()) return "V" + *r;
  std::string out = "E";
  out.push_back(static_cast<char>(static_cast<std::uint8_t>(r.status().code())));
  return out + r.status().message();
}

}  // namespace

Result<std::string> call_isolated(const std::function<Result<std::string>()>& fn, int timeout_seconds) {
  int fds[2];
  if (::pipe(fds) != 0) return fn();
  std::fflush(nullptr);  // what stdio holds is not written twice (by the child as well)
  const pid_t pid = ::fork();
  if (pid < 0) {
    ::close(fds[0]);
    ::close(fds[1]);
    return fn();
  }
  if (pid == 0) {
    ::close(fds[0]);
    std::string reply;
    try {
      reply = encode(fn());
    } catch (const std::exception& e) {
      reply = encode(error(ErrorCode::kInternal, std::string("exception: ") + e.what()));
    } catch (...) {
      reply = encode(error(ErrorCode::kInternal, "unknown exception"));
    }
    ::_exit(write_all(fds[1], reply) ? 0 : 1);
  }
  ::close(fds[1]);
  std::string reply;
  const bool finished = read_all(fds[0], timeout_seconds, reply);
  ::close(fds[0]);
  if (!finished) ::kill(pid, SIGKILL);
  int status = 0;
  bool reaped = true;
  while (::waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) {
      reaped = false;  // SIGCHLD ignored by the program: no status, the reply decides
      break;
    }
  }
  if (!finished)
    return error(ErrorCode::kInternal, "gave no answer in " + std::to_string(timeout_seconds) + " s (stopped)");
  if (!reaped) status = 0;
  if (WIFSIGNALED(status)) {
    const int sig = WTERMSIG(status);
    const char* name = ::strsignal(sig);
    return error(ErrorCode::kInternal,
                 "crashed (signal " + std::to_string(sig) + (name ? std::string(": ") + name : "") + ")");
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0 || reply.empty())
    return error(ErrorCode::kInternal, "the isolated call's process failed without an answer");
  if (reply[0] == 'V') return reply.substr(1);
  if (reply[0] == 'E' && reply.size() >= 2)
    return error(static_cast<ErrorCode>(static_cast<std::uint8_t>(reply[1])), reply.substr(2));
  return error(ErrorCode::kInternal, "the isolated call's process gave a malformed answer");
}

}  // namespace motionmill::io
