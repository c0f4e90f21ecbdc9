#include "io/common/isolated_call.h"

#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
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

std::string read_all(int fd) {
  std::string out;
  char buffer[4096];
  for (;;) {
    const ssize_t n = ::read(fd, buffer, sizeof buffer);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return out;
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

Result<std::string> call_isolated(const std::function<Result<std::string>()>& fn) {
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
  const std::string reply = read_all(fds[0]);
  ::close(fds[0]);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return error(ErrorCode::kInternal, std::string("waitpid: ") + std::strerror(errno));
  }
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
