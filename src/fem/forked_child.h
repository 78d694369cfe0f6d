// Running a piece of this program's own code in a forked child process, for library code that cannot be
// interrupted or may crash (TetGen): the parent reads what the child writes into a pipe under a deadline, kills
// the child (SIGKILL) when the deadline passes, and tells a child that finished from one a signal ended.
//
// The child is a fork of the caller, not a new program: it sees the caller's memory as it was (copy-on-write)
// and only the calling thread. It should do nothing but compute and write: locks other threads held at the fork
// stay held in the child (glibc's allocator is made safe across fork; other libraries' locks are not), so a
// child that would block on one runs into the deadline and is killed like a slow one.
#pragma once

#include <cstddef>
#include <functional>
#include <string>

namespace ivorybill::fem::detail {

// The parent's end of the pipe: every read waits at most until the deadline.
class ChildReader {
 public:
  ChildReader(int fd, double deadline_s) : fd_(fd), deadline_s_(deadline_s) {}
  // Fills `bytes` bytes at `into`; false when the child closed its end first (it exited or died) or the
  // deadline passed (timed_out() then says so).
  bool read_exact(void* into, std::size_t bytes);
  bool timed_out() const { return timed_out_; }

 private:
  int fd_;
  double deadline_s_;  // on the steady clock, seconds
  bool timed_out_ = false;
};

struct ForkedOutcome {
  enum class End {
    completed,  // the parent read all it wanted and the child exited with status 0
    timed_out,  // the deadline passed first; the child was killed
    signalled,  // a signal the parent did not send ended the child (a crash, or the out-of-memory killer)
    exited,     // the child exited with a non-zero status or before the parent read all it wanted
  };
  End end = End::completed;
  int signal = 0;       // End::signalled: the signal
  int exit_status = 0;  // End::exited: the exit status (kChildWorkThrew when child_work threw)
  double seconds = 0.0;
  // "signal 11 (SIGSEGV, Segmentation fault)"
  std::string signal_description() const;
};

// The child's exit status when child_work threw an exception.
inline constexpr int kChildWorkThrew = 121;

// Forks; the child runs child_work(write_fd) and exits (_exit: no destructors, no atexit handlers of the parent's
// state run twice); the parent runs read_result(reader) on the pipe's other end (it returns whether it read all it
// wanted), then closes the pipe and reaps the child, killing it (SIGKILL) when the deadline passes first.
// time_limit_s > 0 bounds the whole call. ResourceError when no pipe or process can be created (errno's words);
// an exception from read_result is passed on after the child is killed and reaped.
ForkedOutcome run_in_forked_child(const std::function<void(int write_fd)>& child_work,
                                  const std::function<bool(ChildReader&)>& read_result, double time_limit_s);

// Writes all `bytes` to `fd` from the child (EINTR retried); false when the parent has closed its end.
bool write_all(int fd, const void* from, std::size_t bytes);

}  // namespace ivorybill::fem::detail
