// An X display for VTK's offscreen rendering. Debian's VTK 9.1 is built for X11/OpenGL only (no EGL, no
// OSMesa), so even offscreen renders need an X server; on a headless machine that is a private Xvfb
// (Mesa llvmpipe does the drawing). See docs/building.md, "VTK 9.1: rendering without a screen".
#pragma once

#include <string>

#include "core/error.h"

namespace ivorybill::qa {

// No usable display and no way to start one. Callers that can live without pictures (the run report)
// catch this one class and mark their output incomplete.
class DisplayUnavailableError : public ResourceError {
 public:
  using ResourceError::ResourceError;
};

struct DisplayOptions {
  // The X server to start when $DISPLAY is unset or does not answer. The environment variable
  // IVORYBILL_XVFB overrides it (a path or a command name looked up in PATH).
  std::string xvfb_command = "Xvfb";
  std::string screen = "1280x1024x24";  // Xvfb -screen 0 WxHxDEPTH; 24-bit so PNGs are exact RGB
  double start_timeout_s = 20.0;        // seconds to wait for Xvfb to accept connections
  bool use_existing_display = true;     // try $DISPLAY first

  // Empty when usable, else what is wrong.
  std::string validate() const;
};

// Makes sure $DISPLAY names an X server that accepts connections: the existing one if it answers, else a
// private Xvfb started on a free display number (Xvfb picks it, -displayfd), kept for the life of the
// process and terminated at exit. Thread-safe and idempotent: once a display is established later calls
// return at once. Throws DisplayUnavailableError with a message saying how to run headless.
void ensure_display(const DisplayOptions& options = {});

// The display ensure_display() settled on (":0", ":91", ...), empty before the first success.
std::string current_display();

// One X connection to that display (an Xlib Display*, typed void* to keep X11 out of headers), opened on
// first use with a few retries and kept for the life of the process; hand it to every render window
// (vtkRenderWindow::SetDisplayId) before the window first renders. VTK opening its own connection calls
// abort() when XOpenDisplay fails, which it did about once in ten parallel test starts on a server that
// had just answered; here a failure is retried and otherwise becomes a DisplayUnavailableError.
// Calls ensure_display() first. Windows must render on one thread at a time (Xlib is not made thread-safe).
void* shared_display_connection();

}  // namespace ivorybill::qa
