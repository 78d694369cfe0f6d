// Running other programs: argv only (never a shell command line), stdout/stderr captured through pipes or
// sent to files, a timeout after which the child's whole process group is stopped (SIGTERM, then SIGKILL),
// and the exit status. Used by the Slurm executor (sbatch, squeue, scancel, scontrol) and the local executor.
//
// Each child runs in a process group of its own, so a timeout or terminate() also stops what the child
// started (a shell script's children). Descriptors are created close-on-exec, so children started at the
// same time from other threads do not inherit each other's pipes. Standard input is /dev/null.
#pragma once

#include <sys/types.h>

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace ivorybill {

struct SubprocessOptions {
  std::vector<std::string> argv;      // argv[0] is looked up on PATH unless it contains a '/'
  std::filesystem::path working_dir;  // empty: the caller's
  // Set (or override) in the child's environment, which is otherwise the caller's.
  std::vector<std::pair<std::string, std::string>> environment;
  double timeout_seconds = 60.0;    // s; <= 0: no limit
  double kill_grace_seconds = 2.0;  // s between SIGTERM and SIGKILL after a timeout or terminate()
  // Empty: the stream is captured into SubprocessResult; otherwise it is written to this file (truncated).
  std::filesystem::path stdout_file;
  std::filesystem::path stderr_file;
  std::size_t max_captured_bytes = 16u << 20;  // per stream; beyond it output is read and dropped
};

struct SubprocessResult {
  int exit_code = -1;       // the exit status when the child exited; -1 when a signal ended it
  int signal = 0;           // the signal that ended it, 0 when it exited
  bool timed_out = false;   // stopped by us after timeout_seconds
  std::string stdout_text;  // captured output (empty when sent to a file)
  std::string stderr_text;
  double seconds = 0.0;  // wall time from start to exit
  bool ok() const { return exit_code == 0 && !timed_out; }
  // "exit status 3", "killed by signal 9 (Killed)", "timed out after 5 s".
  std::string describe() const;
};

// The full path of an executable found on PATH (or `name` itself when it contains a '/' and is
// executable); nullopt when there is none.
std::optional<std::filesystem::path> find_executable(std::string_view name);

// A running child. Not copyable; movable. The destructor of a still-running child kills its process group
// (SIGKILL) and reaps it, so no child outlives its owner by accident; call wait() to get the result.
class Subprocess {
 public:
  // Throws ResourceError when the program cannot be found or started (the message names it and PATH).
  explicit Subprocess(const SubprocessOptions& options);
  Subprocess(Subprocess&& other) noexcept;
  Subprocess& operator=(Subprocess&& other) noexcept;
  Subprocess(const Subprocess&) = delete;
  Subprocess& operator=(const Subprocess&) = delete;
  ~Subprocess();

  pid_t pid() const { return pid_; }
  bool running() const { return pid_ > 0 && !finished_; }

  // Non-blocking: reads what the pipes hold and reaps the child if it has exited; true once it has.
  bool poll();
  // Blocks until the child exits or its timeout (counted from the start) runs out, then returns the result.
  SubprocessResult wait();
  // Asks the process group to stop (SIGTERM, SIGKILL after the grace time); then wait() returns.
  void terminate();

 private:
  void pump(int timeout_ms);
  void reap(bool block);
  void kill_group(int signal) const;
  void release() noexcept;

  SubprocessOptions options_;
  pid_t pid_ = -1;
  int out_fd_ = -1;
  int err_fd_ = -1;
  int pid_fd_ = -1;  // pidfd of the child when the kernel has them, to sleep until it exits
  bool finished_ = false;
  double start_ = 0.0;  // steady clock, s
  SubprocessResult result_;
};

// Starts argv, waits for it and returns the result (never throws for a non-zero exit or a timeout:
// inspect the result). Throws ResourceError when the program cannot be started.
SubprocessResult run_subprocess(const SubprocessOptions& options);
SubprocessResult run_subprocess(const std::vector<std::string>& argv, double timeout_seconds = 60.0);

// POSIX shell single-quoting: the result is one word for sh/bash whatever the text holds.
std::string shell_quote(std::string_view text);

}  // namespace ivorybill
