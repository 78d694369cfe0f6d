// `ivorybill`: the command-line front of the workbench. Thin by design: it parses flags, calls the
// library, and turns exceptions into one clear message and an exit code
// (0 success, 1 the run failed on its data, 2 usage or configuration error).
#include <cstdio>
#include <map>
#include <string>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "cli/commands.h"
#include "cli/progress_display.h"
#include "core/error.h"

int main(int argc, char** argv) {
  using namespace ivorybill;
  std::string command_line;
  for (int i = 0; i < argc; ++i) command_line += (i ? " " : "") + std::string(argv[i]);

  CLI::App app{"ivorybill: CT of a bird specimen to skin and skeleton surfaces, a fitted wing rig, wingbeat\n"
               "kinematics and a FEM-ready patagium, with visual QA of every step.",
               "ivorybill"};
  app.require_subcommand(1, 1);
  app.set_version_flag("--version", std::string(IVORYBILL_VERSION));
  cli::Command pipeline_command = cli::add_pipeline_commands(app, command_line);
  cli::Command phantom_command = cli::add_phantom_command(app);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }

  cli::install_interrupt_handler();
  try {
    if (app.got_subcommand("phantom")) return phantom_command();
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
