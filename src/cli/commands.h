// The subcommands of `ivorybill`, one file each. Each adds itself to the app and returns the function
// that runs it once the command line has been parsed; that function returns the exit code.
#pragma once

#include <functional>
#include <string>

#include <CLI/CLI.hpp>

namespace ivorybill::cli {

using Command = std::function<int()>;

// run, plan and validate share the pipeline flags.
Command add_pipeline_commands(CLI::App& app, const std::string& command_line);
Command add_phantom_command(CLI::App& app);
Command add_view_command(CLI::App& app);
Command add_report_command(CLI::App& app);
Command add_sweep_command(CLI::App& app, const std::string& command_line);

}  // namespace ivorybill::cli
