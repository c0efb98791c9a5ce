// The `hoclbf` command-line program: one subcommand per cmd_<name>.cpp file.
#include <algorithm>
#include <exception>
#include <iostream>

#include "command_registry.hpp"

namespace hoclbf::app {
std::vector<CommandEntry>& command_registry() {
  static std::vector<CommandEntry> registry;
  return registry;
}
}  // namespace hoclbf::app

int main(int argc, char** argv) {
  using hoclbf::app::command_registry;
  CLI::App app{"hoclbf — high-order control Lyapunov–barrier functions, solved in microseconds"};
  app.require_subcommand(1);
  auto& registry = command_registry();
  std::sort(registry.begin(), registry.end(),
            [](const auto& a, const auto& b) { return a.name < b.name; });
  std::vector<std::pair<CLI::App*, std::function<int()>>> actions;
  for (const auto& entry : registry) {
    CLI::App* sub = app.add_subcommand(entry.name, entry.description);
    actions.emplace_back(sub, entry.factory(*sub));
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    for (auto& [sub, action] : actions) {
      if (sub->parsed()) return action();
    }
  } catch (const std::exception& e) {
    std::cerr << "hoclbf: error: " << e.what() << "\n";
    return 1;
  }
  return 1;
}
