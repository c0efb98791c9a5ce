// Subcommands of the `hoclbf` program register themselves here, one file each
// (cmd_<name>.cpp), so adding a command never touches main.cpp.
//
//   static const hoclbf::app::CommandRegistrar reg{"solve", "Solve a conic problem file",
//       [](CLI::App& sub) { ...add options...; return [&]() -> int { ...run...; }; }};
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <string>
#include <vector>

namespace hoclbf::app {

/// Adds options to its subcommand and returns the action to run when it is selected;
/// the action returns the process exit code.
using CommandFactory = std::function<std::function<int()>(CLI::App&)>;

struct CommandEntry {
  std::string name;
  std::string description;
  CommandFactory factory;
};

std::vector<CommandEntry>& command_registry();

struct CommandRegistrar {
  CommandRegistrar(std::string name, std::string description, CommandFactory factory) {
    command_registry().push_back({std::move(name), std::move(description), std::move(factory)});
  }
};

}  // namespace hoclbf::app
