#include "fem/forked_child.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <thread>

#include <fmt/format.h>

#include "core/error.h"

namespace ivorybill::fem::detail {
namespace {

double now_s() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

std::string errno_text(int e) { return fmt::format("{} (errno {})", std::strerror(e), e); }

// A pipe large enough that a child writing a large mesh is not woken for every 64 kB (best effort: the
// system's limit for unprivileged processes is 1 MiB by default).
constexpr int kPipeBytes = 1 << 20;

class Fd {
 public:
  explicit Fd(int fd = -1) : fd_(fd) {}
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  ~Fd() { reset(); }
  int get() const { return fd_; }
  void reset() {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
  }

 private:
  int fd_;
};

// Reaps the child, waiting until the deadline at the most (a child that has written everything is only
// exiting); false when it had not exited by then.
bool reap_until(pid_t pid, double deadline_s, int& status) {
  for (;;) {
    const pid_t r = ::waitpid(pid, &status, WNOHANG);
    if (r == pid) return true;
    if (r < 0 && errno != EINTR) {
      status = 0;  // reaped elsewhere (a SIGCHLD handler of the caller's): nothing to tell
      return true;
    }
    if (now_s() >= deadline_s) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
}

void kill_and_reap(pid_t pid) {
  ::kill(pid, SIGKILL);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
}

}  // namespace

bool ChildReader::read_exact(void* into, std::size_t bytes) {
  auto* at = static_cast<char*>(into);
  while (bytes > 0) {
    const double left_s = deadline_s_ - now_s();
    if (left_s <= 0.0) {
      timed_out_ = true;
      return false;
    }
    pollfd p{fd_, POLLIN, 0};
    const int ready = ::poll(&p, 1, static_cast<int>(std::min(std::ceil(left_s * 1000.0), 3.6e6)));
    if (ready < 0 && errno != EINTR) return false;
    if (ready <= 0) continue;  // EINTR or the poll's timeout: the loop's head decides
    const ssize_t n = ::read(fd_, at, bytes);
    if (n < 0 && (errno == EINTR || errno == EAGAIN)) continue;
    if (n <= 0) return false;  // end of file: the child closed its end
    at += n;
    bytes -= static_cast<std::size_t>(n);
  }
  return true;
}

bool write_all(int fd, const void* from, std::size_t bytes) {
  const auto* at = static_cast<const char*>(from);
  while (bytes > 0) {
    const ssize_t n = ::write(fd, at, bytes);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    at += n;
    bytes -= static_cast<std::size_t>(n);
  }
  return true;
}

std::string ForkedOutcome::signal_description() const {
#if defined(__GLIBC__) && (__GLIBC__ > 2 || (__GLIBC__ == 2 && __GLIBC_MINOR__ >= 32))
  const char* abbrev = ::sigabbrev_np(signal);
  if (abbrev != nullptr) return fmt::format("signal {} (SIG{}, {})", signal, abbrev, ::strsignal(signal));
#endif
  return fmt::format("signal {} ({})", signal, ::strsignal(signal));
}

ForkedOutcome run_in_forked_child(const std::function<void(int write_fd)>& child_work,
                                  const std::function<bool(ChildReader&)>& read_result, double time_limit_s) {
  const double start_s = now_s();
  const double deadline_s = time_limit_s > 0.0 ? start_s + time_limit_s : 1e300;
  int ends[2];
  // Close-on-exec: a program another thread starts meanwhile must not hold the write end open, or the
  // parent would never see the end of file of a child that died.
  if (::pipe2(ends, O_CLOEXEC) != 0)
    throw ResourceError(fmt::format("forked child: cannot create a pipe: {}", errno_text(errno)));
  Fd read_end(ends[0]), write_end(ends[1]);
  ::fcntl(write_end.get(), F_SETPIPE_SZ, kPipeBytes);
  const pid_t pid = ::fork();
  if (pid < 0) throw ResourceError(fmt::format("forked child: cannot fork a process: {}", errno_text(errno)));
  if (pid == 0) {
    // The child. A parent that stopped reading must make write() fail, not kill the child silently.
    ::signal(SIGPIPE, SIG_IGN);
    ::close(ends[0]);
    int status = 0;
    try {
      child_work(ends[1]);
    } catch (...) {
      status = kChildWorkThrew;
    }
    ::_exit(status);
  }
  write_end.reset();

  ForkedOutcome outcome;
  ChildReader reader(read_end.get(), deadline_s);
  bool read_all = false;
  try {
    read_all = read_result(reader);
  } catch (...) {
    kill_and_reap(pid);
    throw;
  }
  // A child still writing what the parent no longer reads gets EPIPE and ends.
  read_end.reset();
  int status = 0;
  if (reader.timed_out() || !reap_until(pid, deadline_s, status)) {
    kill_and_reap(pid);
    outcome.end = ForkedOutcome::End::timed_out;
  } else if (WIFSIGNALED(status)) {
    outcome.end = ForkedOutcome::End::signalled;
    outcome.signal = WTERMSIG(status);
  } else if (WIFEXITED(status) && WEXITSTATUS(status) != 0) {
    outcome.end = ForkedOutcome::End::exited;
    outcome.exit_status = WEXITSTATUS(status);
  } else if (!read_all) {
    outcome.end = ForkedOutcome::End::exited;
  }
  outcome.seconds = now_s() - start_s;
  return outcome;
}

}  // namespace ivorybill::fem::detail
