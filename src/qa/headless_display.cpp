#include "qa/headless_display.h"

#include <X11/Xlib.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <sstream>
#include <vector>

#include <fmt/format.h>

namespace ivorybill::qa {
namespace {

constexpr const char* kHowToRunHeadless =
    "To render QA images without a screen, install xvfb (apt-get install xvfb) or run the command under "
    "xvfb-run -a";

struct DisplayState {
  std::mutex mutex;
  std::string display;  // established display, empty until then
  pid_t xvfb_pid = -1;  // our private server, if we started one
  Display* connection = nullptr;  // shared by all render windows (shared_display_connection)
};

DisplayState& state() {
  static DisplayState s;
  return s;
}

// atexit: the private Xvfb must not outlive the process (a stale server keeps its lock file and display
// number). SIGTERM lets Xvfb remove /tmp/.X<N>-lock itself.
void stop_private_xvfb() {
  DisplayState& s = state();
  if (s.xvfb_pid <= 0) return;
  ::kill(s.xvfb_pid, SIGTERM);
  for (int i = 0; i < 100; ++i) {  // up to ~1 s, then force
    int status = 0;
    if (::waitpid(s.xvfb_pid, &status, WNOHANG) == s.xvfb_pid) {
      s.xvfb_pid = -1;
      return;
    }
    ::usleep(10000);
  }
  ::kill(s.xvfb_pid, SIGKILL);
  ::waitpid(s.xvfb_pid, nullptr, 0);
  s.xvfb_pid = -1;
}

// Opening and closing a connection is the only reliable test that a display answers (a socket file can
// be left over from a dead server).
bool display_answers(const std::string& name) {
  if (name.empty()) return false;
  Display* d = XOpenDisplay(name.c_str());
  if (!d) return false;
  XCloseDisplay(d);
  return true;
}

// The executable for `command`: itself when it contains a slash, else the first match in PATH.
std::string find_executable(const std::string& command) {
  if (command.find('/') != std::string::npos) return ::access(command.c_str(), X_OK) == 0 ? command : std::string();
  const char* path = std::getenv("PATH");
  std::stringstream dirs(path ? path : "");
  for (std::string dir; std::getline(dirs, dir, ':');) {
    // An empty PATH entry means the current folder (POSIX).
    const std::filesystem::path candidate = std::filesystem::path(dir.empty() ? std::string(".") : dir) / command;
    std::error_code ec;
    if (::access(candidate.c_str(), X_OK) == 0 && !std::filesystem::is_directory(candidate, ec))
      return candidate.string();
  }
  return {};
}

std::string read_tail(const std::filesystem::path& file, std::size_t max_chars) {
  std::error_code ec;
  auto size = std::filesystem::file_size(file, ec);
  if (ec || size == 0) return {};
  int fd = ::open(file.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return {};
  std::size_t take = std::min<std::size_t>(size, max_chars);
  std::string text(take, '\0');
  ssize_t got = ::pread(fd, text.data(), take, static_cast<off_t>(size - take));
  ::close(fd);
  text.resize(got > 0 ? static_cast<std::size_t>(got) : 0);
  return text;
}

// Starts Xvfb with -displayfd: the server chooses a free display number itself and writes it to the pipe
// only once it accepts connections, so there is no race with other processes picking numbers and no
// polling of lock files.
std::string start_private_xvfb(const std::string& executable, const DisplayOptions& options) {
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0)
    throw DisplayUnavailableError(fmt::format("cannot create a pipe for Xvfb: {}", std::strerror(errno)));
  // The server's log, for the error message if it does not come up; in the temp folder ($TMPDIR honoured).
  std::string log_template = (std::filesystem::temp_directory_path() / "ivorybill-xvfb-XXXXXX.log").string();
  int log_fd = ::mkstemps(log_template.data(), 4);
  std::string log_path = log_fd >= 0 ? log_template : "";

  // Everything the child needs is prepared before fork: after fork in a threaded process only
  // async-signal-safe calls are allowed.
  std::string fd_text = std::to_string(fds[1]);
  std::vector<std::string> args = {executable, "-displayfd",   fd_text,     "-screen",
                                   "0",        options.screen, "-nolisten", "tcp"};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  // PR_SET_PDEATHSIG fires when the *thread* that forked exits, so it is only safe from the main thread;
  // from a worker thread the atexit handler alone stops the server.
  const bool from_main_thread = ::syscall(SYS_gettid) == ::getpid();
  const pid_t parent = ::getpid();

  pid_t pid = ::fork();
  if (pid < 0) {
    ::close(fds[0]);
    ::close(fds[1]);
    if (log_fd >= 0) ::close(log_fd);
    throw DisplayUnavailableError(fmt::format("cannot start Xvfb: fork failed: {}", std::strerror(errno)));
  }
  if (pid == 0) {
    if (from_main_thread) {
      ::prctl(PR_SET_PDEATHSIG, SIGTERM);
      if (::getppid() != parent) ::_exit(127);
    }
    ::setpgid(0, 0);  // own process group: a terminal's Ctrl-C reaches us, and we stop Xvfb ourselves
    int null_fd = ::open("/dev/null", O_RDWR);
    if (null_fd >= 0) {
      ::dup2(null_fd, 0);
      ::dup2(null_fd, 1);
    }
    ::dup2(log_fd >= 0 ? log_fd : null_fd, 2);
    // The write end must survive exec: clear close-on-exec on it alone.
    ::fcntl(fds[1], F_SETFD, 0);
    ::execv(executable.c_str(), argv.data());
    ::_exit(127);
  }
  ::close(fds[1]);
  if (log_fd >= 0) ::close(log_fd);

  std::string number;
  bool ended = false;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(options.start_timeout_s);
  while (!ended) {
    auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now()).count();
    if (left <= 0) break;
    pollfd p{fds[0], POLLIN, 0};
    int r = ::poll(&p, 1, static_cast<int>(std::min<long long>(left, 200)));
    if (r < 0 && errno == EINTR) continue;
    if (r > 0) {
      char buf[32];
      ssize_t n = ::read(fds[0], buf, sizeof buf);
      if (n <= 0) {
        ended = true;  // the server exited (or closed the fd) without a number
      } else {
        number.append(buf, static_cast<std::size_t>(n));
        if (number.find('\n') != std::string::npos) break;
      }
    }
  }
  ::close(fds[0]);

  auto fail = [&](const std::string& what) {
    ::kill(pid, SIGKILL);
    ::waitpid(pid, nullptr, 0);
    std::string log = log_path.empty() ? "" : read_tail(log_path, 600);
    if (!log_path.empty()) ::unlink(log_path.c_str());
    throw DisplayUnavailableError(
        fmt::format("{} ({}){}. {}.", what, executable, log.empty() ? "" : ": " + log, kHowToRunHeadless));
  };
  while (!number.empty() && (number.back() == '\n' || number.back() == ' ')) number.pop_back();
  if (number.empty() || number.find_first_not_of("0123456789") != std::string::npos)
    fail(ended ? "Xvfb exited before accepting connections"
               : fmt::format("Xvfb did not accept connections within {} s", options.start_timeout_s));
  if (!log_path.empty()) ::unlink(log_path.c_str());  // Xvfb keeps writing to the unlinked file; harmless

  state().xvfb_pid = pid;
  static bool registered = false;
  if (!registered) {
    std::atexit(stop_private_xvfb);
    registered = true;
  }
  std::string display = ":" + number;
  if (!display_answers(display)) fail(fmt::format("Xvfb reported display {} but it does not answer", display));
  return display;
}

}  // namespace

std::string DisplayOptions::validate() const {
  if (xvfb_command.empty()) return "xvfb_command is empty; give a command name or path such as Xvfb";
  unsigned w = 0, h = 0, depth = 0;
  char x1 = 0, x2 = 0;
  std::istringstream in(screen);
  in >> w >> x1 >> h >> x2 >> depth;
  if (!in || x1 != 'x' || x2 != 'x' || w < 64 || h < 64 || (depth != 24 && depth != 32))
    return fmt::format("screen '{}' is not WIDTHxHEIGHTxDEPTH with sides >= 64 and depth 24 or 32 (e.g. 1280x1024x24)",
                       screen);
  if (!(start_timeout_s > 0.0 && start_timeout_s <= 600.0))
    return fmt::format("start_timeout_s {} is outside (0, 600] s", start_timeout_s);
  return {};
}

void ensure_display(const DisplayOptions& options) {
  if (std::string why = options.validate(); !why.empty()) throw ConfigError("display options: " + why);
  DisplayState& s = state();
  std::lock_guard lock(s.mutex);
  if (!s.display.empty()) return;

  const char* env_display = std::getenv("DISPLAY");
  std::string existing = env_display ? env_display : "";
  if (options.use_existing_display && display_answers(existing)) {
    s.display = existing;
    return;
  }

  const char* override_command = std::getenv("IVORYBILL_XVFB");
  std::string command = override_command && *override_command ? override_command : options.xvfb_command;
  std::string executable = find_executable(command);
  std::string why_not_existing =
      existing.empty() ? "DISPLAY is not set" : fmt::format("DISPLAY={} does not answer", existing);
  if (executable.empty())
    throw DisplayUnavailableError(
        fmt::format("no X display for rendering: {}, and the X virtual framebuffer '{}' is not installed or not "
                    "in PATH. {}.",
                    why_not_existing, command, kHowToRunHeadless));
  std::string display = start_private_xvfb(executable, options);
  // setenv under the lock; VTK reads DISPLAY when a render window first opens, after this returns.
  ::setenv("DISPLAY", display.c_str(), 1);
  s.display = display;
}

void* shared_display_connection() {
  ensure_display();
  DisplayState& s = state();
  std::lock_guard lock(s.mutex);
  if (s.connection) return s.connection;
  for (int attempt = 0; attempt < 40 && !s.connection; ++attempt) {
    if (attempt > 0) ::usleep(50000);
    s.connection = XOpenDisplay(s.display.c_str());
  }
  if (!s.connection)
    throw DisplayUnavailableError(fmt::format("cannot connect to the X display {} (tried for 2 s). {}.", s.display,
                                              kHowToRunHeadless));
  return s.connection;
}

std::string current_display() {
  DisplayState& s = state();
  std::lock_guard lock(s.mutex);
  return s.display;
}

}  // namespace ivorybill::qa
