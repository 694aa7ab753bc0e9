// The `unstack` subcommands register themselves here: one file src/cli/cmd_<name>.cpp each, with
//
//   UNSTACK_COMMAND(info, "Describe a recording", [](CLI::App& app) {
//     auto opts = std::make_shared<InfoOptions>();
//     app.add_option("source", opts->source, "...")->required();
//     return [opts] { return run_info(*opts); };   // returns an exit code
//   });
//
// The sources are compiled straight into the executable (src/cli/CMakeLists.txt globs cmd_*.cpp),
// so static registration is never dropped by the linker. Errors derived from unstack::Error thrown
// by a command are printed as one line and mapped to their exit code by main().
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <string>
#include <vector>

namespace unstack::cli {

using CommandRun = std::function<int()>;
using CommandSetup = std::function<CommandRun(CLI::App&)>;

struct Command {
  std::string name;
  std::string description;
  CommandSetup setup;
};

std::vector<Command>& command_registry();
bool register_command(Command command);

/// Whether stderr is a terminal (progress bars) or a log (one line per stage).
bool stderr_is_terminal();

}  // namespace unstack::cli

#define UNSTACK_COMMAND(name, description, setup) \
  static const bool unstack_command_registered_##name = \
      ::unstack::cli::register_command({#name, description, setup})
