#include "pipeline/subprocess.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fmt/format.h>
#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>

#include "core/error.h"

extern char** environ;

namespace ivorybill {
namespace {

double now_seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

bool is_executable_file(const std::filesystem::path& p) {
  struct stat st {};
  return ::stat(p.c_str(), &st) == 0 && S_ISREG(st.st_mode) && ::access(p.c_str(), X_OK) == 0;
}

void close_fd(int& fd) {
  if (fd >= 0) ::close(fd);
  fd = -1;
}

// Reads what fd holds now into text (up to cap bytes kept); closes fd at end of file.
void drain(int& fd, std::string& text, std::size_t cap) {
  char buffer[65536];
  while (fd >= 0) {
    ssize_t n = ::read(fd, buffer, sizeof buffer);
    if (n > 0) {
      std::size_t keep = std::min<std::size_t>(static_cast<std::size_t>(n), cap > text.size() ? cap - text.size() : 0);
      text.append(buffer, keep);
    } else if (n == 0) {
      close_fd(fd);
    } else if (errno == EINTR) {
      continue;
    } else {
      if (errno != EAGAIN && errno != EWOULDBLOCK) close_fd(fd);
      return;
    }
  }
}

int open_pidfd(pid_t pid) {
#ifdef SYS_pidfd_open
  long fd = ::syscall(SYS_pidfd_open, pid, 0);
  if (fd >= 0) {
    ::fcntl(static_cast<int>(fd), F_SETFD, FD_CLOEXEC);
    return static_cast<int>(fd);
  }
#else
  (void)pid;
#endif
  return -1;
}

// Owns the posix_spawn structures and the child's ends of the pipes until the spawn is done.
struct SpawnSetup {
  posix_spawn_file_actions_t actions{};
  posix_spawnattr_t attr{};
  std::vector<int> child_fds;
  SpawnSetup() {
    posix_spawn_file_actions_init(&actions);
    posix_spawnattr_init(&attr);
  }
  ~SpawnSetup() {
    posix_spawn_file_actions_destroy(&actions);
    posix_spawnattr_destroy(&attr);
    for (int& fd : child_fds) close_fd(fd);
  }
};

}  // namespace

std::string SubprocessResult::describe() const {
  if (timed_out) return fmt::format("timed out after {:.3g} s", seconds);
  if (signal != 0) return fmt::format("killed by signal {} ({})", signal, ::strsignal(signal));
  return fmt::format("exit status {}", exit_code);
}

std::optional<std::filesystem::path> find_executable(std::string_view name) {
  if (name.empty()) return std::nullopt;
  if (name.find('/') != std::string_view::npos) {
    std::filesystem::path p(name);
    if (is_executable_file(p)) return p;
    return std::nullopt;
  }
  const char* env = std::getenv("PATH");
  std::string path = env ? env : "/usr/local/bin:/usr/bin:/bin";
  std::size_t begin = 0;
  while (begin <= path.size()) {
    std::size_t end = path.find(':', begin);
    if (end == std::string::npos) end = path.size();
    std::string dir = path.substr(begin, end - begin);
    std::filesystem::path candidate = std::filesystem::path(dir.empty() ? "." : dir) / std::string(name);
    if (is_executable_file(candidate)) return candidate;
    begin = end + 1;
  }
  return std::nullopt;
}

std::string shell_quote(std::string_view text) {
  std::string out = "'";
  for (char c : text) {
    if (c == '\'')
      out += "'\\''";
    else
      out += c;
  }
  out += "'";
  return out;
}

Subprocess::Subprocess(const SubprocessOptions& options) : options_(options) {
  if (options_.argv.empty() || options_.argv[0].empty()) throw ConfigError("subprocess: empty command (argv)");
  const std::string& program = options_.argv[0];
  auto path = find_executable(program);
  if (!path) {
    const char* env_path = std::getenv("PATH");
    throw ResourceError(fmt::format("cannot run '{}': no such executable {}", program,
                                    program.find('/') != std::string::npos
                                        ? std::string("file")
                                        : fmt::format("on PATH ({})", env_path ? env_path : "PATH unset")));
  }

  SpawnSetup setup;
  auto fail = [&](const std::string& what, int err) {
    close_fd(out_fd_);
    close_fd(err_fd_);
    throw ResourceError(fmt::format("cannot run '{}': {}: {}", program, what, std::strerror(err)));
  };
  // One output stream: a pipe we read, or a file the child writes.
  auto route = [&](const std::filesystem::path& file, int target, int& parent_fd) {
    int child_fd = -1;
    if (file.empty()) {
      int fds[2];
      if (::pipe2(fds, O_CLOEXEC) != 0) fail("pipe", errno);
      parent_fd = fds[0];
      child_fd = fds[1];
      ::fcntl(parent_fd, F_SETFL, ::fcntl(parent_fd, F_GETFL) | O_NONBLOCK);
    } else {
      child_fd = ::open(file.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
      if (child_fd < 0) fail("cannot open " + file.string(), errno);
    }
    setup.child_fds.push_back(child_fd);
    posix_spawn_file_actions_adddup2(&setup.actions, child_fd, target);
  };
  route(options_.stdout_file, STDOUT_FILENO, out_fd_);
  route(options_.stderr_file, STDERR_FILENO, err_fd_);
  posix_spawn_file_actions_addopen(&setup.actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  if (!options_.working_dir.empty()) {
    posix_spawn_file_actions_addchdir_np(&setup.actions, options_.working_dir.c_str());
  }

  // Own process group (so a timeout stops the child's children too); default signal handling and an
  // empty mask, whatever the caller ignores or blocks (a caller ignoring SIGPIPE must not pass it on).
  sigset_t defaults, empty;
  sigemptyset(&empty);
  sigemptyset(&defaults);
  for (int s : {SIGPIPE, SIGINT, SIGTERM, SIGHUP, SIGQUIT, SIGCHLD, SIGUSR1, SIGUSR2}) sigaddset(&defaults, s);
  posix_spawnattr_setflags(&setup.attr, POSIX_SPAWN_SETPGROUP | POSIX_SPAWN_SETSIGMASK | POSIX_SPAWN_SETSIGDEF);
  posix_spawnattr_setpgroup(&setup.attr, 0);
  posix_spawnattr_setsigmask(&setup.attr, &empty);
  posix_spawnattr_setsigdefault(&setup.attr, &defaults);

  std::vector<std::string> env_strings;
  for (char** e = environ; e && *e; ++e) {
    std::string_view entry(*e);
    std::string_view key = entry.substr(0, entry.find('='));
    bool overridden = std::any_of(options_.environment.begin(), options_.environment.end(),
                                  [&](const auto& kv) { return kv.first == key; });
    if (!overridden) env_strings.emplace_back(entry);
  }
  for (const auto& [k, v] : options_.environment) env_strings.push_back(k + "=" + v);
  std::vector<char*> envp;
  for (auto& s : env_strings) envp.push_back(s.data());
  envp.push_back(nullptr);
  std::vector<char*> argv;
  for (auto& a : options_.argv) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);

  start_ = now_seconds();
  int rc = ::posix_spawn(&pid_, path->c_str(), &setup.actions, &setup.attr, argv.data(), envp.data());
  if (rc != 0) {
    pid_ = -1;
    fail("spawn " + path->string() + (options_.working_dir.empty() ? "" : " in " + options_.working_dir.string()), rc);
  }
  pid_fd_ = open_pidfd(pid_);
}

Subprocess::Subprocess(Subprocess&& other) noexcept { *this = std::move(other); }

Subprocess& Subprocess::operator=(Subprocess&& other) noexcept {
  if (this != &other) {
    release();
    options_ = std::move(other.options_);
    pid_ = std::exchange(other.pid_, -1);
    out_fd_ = std::exchange(other.out_fd_, -1);
    err_fd_ = std::exchange(other.err_fd_, -1);
    pid_fd_ = std::exchange(other.pid_fd_, -1);
    finished_ = other.finished_;
    start_ = other.start_;
    result_ = std::move(other.result_);
  }
  return *this;
}

Subprocess::~Subprocess() { release(); }

void Subprocess::release() noexcept {
  if (running()) {
    kill_group(SIGKILL);
    int status = 0;
    while (::waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
    }
    finished_ = true;
  }
  close_fd(out_fd_);
  close_fd(err_fd_);
  close_fd(pid_fd_);
  pid_ = -1;
}

void Subprocess::kill_group(int signal) const {
  if (pid_ > 0) ::kill(-pid_, signal);
}

void Subprocess::pump(int timeout_ms) {
  pollfd fds[3];
  nfds_t n = 0;
  for (int fd : {out_fd_, err_fd_, pid_fd_}) {
    if (fd >= 0) fds[n++] = pollfd{fd, POLLIN, 0};
  }
  // Without a pidfd the child's exit wakes no poll: sleep in short steps.
  if (pid_fd_ < 0) timeout_ms = std::min(timeout_ms, 20);
  if (n > 0)
    ::poll(fds, n, timeout_ms);
  else if (timeout_ms > 0)
    ::usleep(static_cast<useconds_t>(timeout_ms) * 1000u);
  drain(out_fd_, result_.stdout_text, options_.max_captured_bytes);
  drain(err_fd_, result_.stderr_text, options_.max_captured_bytes);
}

void Subprocess::reap(bool block) {
  if (!running()) return;
  int status = 0;
  pid_t r;
  do {
    r = ::waitpid(pid_, &status, block ? 0 : WNOHANG);
  } while (r < 0 && errno == EINTR);
  if (r == 0) return;
  finished_ = true;
  result_.seconds = now_seconds() - start_;
  if (r > 0 && WIFEXITED(status)) {
    result_.exit_code = WEXITSTATUS(status);
  } else if (r > 0 && WIFSIGNALED(status)) {
    result_.signal = WTERMSIG(status);
  }
  // What the child wrote before it exited is in the pipes now; a grandchild still holding them open does
  // not keep us waiting.
  drain(out_fd_, result_.stdout_text, options_.max_captured_bytes);
  drain(err_fd_, result_.stderr_text, options_.max_captured_bytes);
  close_fd(out_fd_);
  close_fd(err_fd_);
  close_fd(pid_fd_);
}

bool Subprocess::poll() {
  if (!running()) return true;
  pump(0);
  reap(false);
  return finished_;
}

SubprocessResult Subprocess::wait() {
  const bool limited = options_.timeout_seconds > 0;
  const double deadline = start_ + options_.timeout_seconds;
  double kill_at = 0.0;
  while (running()) {
    double now = now_seconds();
    if (limited && !result_.timed_out && now >= deadline) {
      result_.timed_out = true;
      kill_group(SIGTERM);
      kill_at = now + options_.kill_grace_seconds;
    }
    if (result_.timed_out && now >= kill_at) {
      kill_group(SIGKILL);
      reap(true);
      break;
    }
    double until = result_.timed_out ? kill_at : (limited ? deadline : now + 1.0);
    int ms = static_cast<int>(std::clamp(std::ceil((until - now) * 1000.0), 1.0, 1000.0));
    pump(ms);
    reap(false);
  }
  return result_;
}

void Subprocess::terminate() {
  if (!running()) return;
  kill_group(SIGTERM);
  const double kill_at = now_seconds() + options_.kill_grace_seconds;
  while (running() && now_seconds() < kill_at) {
    pump(20);
    reap(false);
  }
  if (running()) {
    kill_group(SIGKILL);
    reap(true);
  }
}

SubprocessResult run_subprocess(const SubprocessOptions& options) {
  Subprocess child(options);
  return child.wait();
}

SubprocessResult run_subprocess(const std::vector<std::string>& argv, double timeout_seconds) {
  SubprocessOptions options;
  options.argv = argv;
  options.timeout_seconds = timeout_seconds;
  return run_subprocess(options);
}

}  // namespace ivorybill
