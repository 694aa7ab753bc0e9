// The `unstack` executable: global options, the registered subcommands, errors to exit codes.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <iostream>

#include "cli/command.hpp"
#include "unstack/core/allocator.hpp"
#include "unstack/core/error.hpp"

namespace unstack::cli {

std::vector<Command>& command_registry() {
  static std::vector<Command> commands;
  return commands;
}

bool register_command(Command command) {
  command_registry().push_back(std::move(command));
  return true;
}

bool stderr_is_terminal() { return isatty(STDERR_FILENO) == 1; }

}  // namespace unstack::cli

namespace {

constexpr const char* kExitCodes =
    "Exit codes: 0 ok, 1 internal error, 2 usage, 3 bad input (file or recording), 4 bad config or "
    "calibration, 5 device (no Kinect or stalled), 130 interrupted.";

}  // namespace

int main(int argc, char** argv) {
  using unstack::ExitCode;
  // Frame-sized buffers reuse the process's pages instead of fresh ones every frame
  // (unstack/core/allocator.hpp; UNSTACK_KEEP_HEAP=0 keeps glibc's defaults).
  unstack::keep_heap_pages();
  CLI::App app{"unstack: plans the order in which to unstack clutter seen by a Kinect"};
  app.footer(kExitCodes);
  app.require_subcommand(1);
  app.set_version_flag("--version", "unstack 0.1.0");

  auto& commands = unstack::cli::command_registry();
  std::sort(commands.begin(), commands.end(),
            [](const auto& a, const auto& b) { return a.name < b.name; });
  std::vector<std::pair<CLI::App*, unstack::cli::CommandRun>> runs;
  for (const auto& command : commands) {
    CLI::App* sub = app.add_subcommand(command.name, command.description);
    sub->footer(kExitCodes);
    runs.emplace_back(sub, command.setup(*sub));
  }

  try {
    app.parse(argc, argv);
  } catch (const CLI::Success& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return static_cast<int>(ExitCode::kUsage);
  }

  try {
    for (auto& [sub, run] : runs) {
      if (sub->parsed()) return run();
    }
  } catch (const unstack::Error& e) {
    std::cerr << "unstack: error: " << e.what() << "\n";
    return static_cast<int>(e.exit_code());
  } catch (const std::exception& e) {
    std::cerr << "unstack: internal error: " << e.what() << "\n";
    return static_cast<int>(ExitCode::kInternal);
  }
  return static_cast<int>(ExitCode::kUsage);
}
