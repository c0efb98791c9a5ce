// The `hoclbf` command-line program: one subcommand per cmd_<name>.cpp file.
#include <algorithm>
#include <exception>
#include <filesystem>
#include <iostream>
#include <new>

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
  } catch (const std::bad_alloc&) {
    std::cerr << "hoclbf: error: out of memory (the input asks for more than can be allocated)\n";
    return 1;
  } catch (const std::filesystem::filesystem_error& e) {
    // what() reads "filesystem error: <operation>: <reason> [path]": the path leads instead.
    std::cerr << "hoclbf: error: " << e.path1().string() << ": " << e.code().message() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "hoclbf: error: " << e.what() << "\n";
    return 1;
  }
  return 1;
}
