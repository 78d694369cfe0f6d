// `ivorybill`: the command-line front of the workbench. Thin by design: it parses flags, calls the
// library, and turns exceptions into one clear message and an exit code
// (0 success, 1 the run failed on its data, 2 usage or configuration error).
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <string>

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <glog/logging.h>

#include "cli/commands.h"
#include "cli/progress_display.h"
#include "core/error.h"

namespace {

// CT volumes are hundreds of MB to GB; with 4 KiB pages, first touching them costs one page fault per 4 KiB
// (about 1.5 s per GB here). glibc backs large allocations with transparent huge pages when the tunable
// glibc.malloc.hugetlb=1 is set, which this machine's kernel grants on request (THP "madvise" mode). It
// can only be set before the process starts, so the command re-executes itself once with it. Measured on
// the thesis-size phantom: the reconstruct pipeline takes 9.2 s instead of 15.9 s, at the same peak RSS.
void reexec_with_huge_pages(char** argv) {
  const char* tunables = std::getenv("GLIBC_TUNABLES");
  if (tunables && std::strstr(tunables, "glibc.malloc.hugetlb")) return;  // already set (or set by the user)
  std::string value = tunables && *tunables ? std::string(tunables) + ":glibc.malloc.hugetlb=1" : "glibc.malloc.hugetlb=1";
  ::setenv("GLIBC_TUNABLES", value.c_str(), 1);
  ::execv("/proc/self/exe", argv);  // returns only on failure: then run as we are
}

}  // namespace

int main(int argc, char** argv) {
  using namespace ivorybill;
  reexec_with_huge_pages(argv);
  // Ceres logs through glog; every failure it logs (a rank-deficient covariance, a solve that did not
  // converge) is also returned to the fitting code, which reports it in the run's own words (the joint, the
  // bone and the reason in joints.json). Only fatal messages go to the terminal.
  FLAGS_minloglevel = google::GLOG_FATAL;
  std::string command_line;
  for (int i = 0; i < argc; ++i) command_line += (i ? " " : "") + std::string(argv[i]);

  CLI::App app{"ivorybill: CT of a bird specimen to skin and skeleton surfaces, a fitted wing rig, wingbeat\n"
               "kinematics and a FEM-ready patagium, with visual QA of every step.",
               "ivorybill"};
  app.require_subcommand(1, 1);
  app.set_version_flag("--version", std::string(IVORYBILL_VERSION));
  cli::Command pipeline_command = cli::add_pipeline_commands(app, command_line);
  cli::Command phantom_command = cli::add_phantom_command(app);
  cli::Command view_command = cli::add_view_command(app);
  cli::Command report_command = cli::add_report_command(app);
  cli::Command sweep_command = cli::add_sweep_command(app, command_line);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }

  cli::install_interrupt_handler();
  try {
    if (app.got_subcommand("phantom")) return phantom_command();
    if (app.got_subcommand("view")) return view_command();
    if (app.got_subcommand("report")) return report_command();
    if (app.got_subcommand("sweep")) return sweep_command();
    return pipeline_command();
  } catch (const ConfigError& e) {
    std::fprintf(stderr, "\nivorybill: %s\n", e.what());
    return 2;
  } catch (const Error& e) {
    std::fprintf(stderr, "\nivorybill: %s\n", e.what());
    return 1;
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "\nivorybill: out of memory; see `ivorybill plan` for the estimate\n");
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "\nivorybill: internal error: %s\n", e.what());
    return 1;
  }
}
