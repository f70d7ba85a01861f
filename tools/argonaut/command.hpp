// Subcommand registry: each cmd_<name>.cpp registers itself with a static Registrar, so modules'
// commands are added without touching main.cpp.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace argonaut::tools {

/// Exit codes shared by every subcommand.
enum Exit : int { kOk = 0, kInputError = 1, kUsageError = 2 };

struct Command {
  std::string name;
  int order = 100;  ///< position in --help
  /// Adds the subcommand to `app` and sets its callback; the callback stores its exit code in
  /// `exit_code`.
  std::function<void(CLI::App& app, int& exit_code)> setup;
};

std::vector<Command>& registry();

struct Registrar {
  explicit Registrar(Command command) { registry().push_back(std::move(command)); }
};

}  // namespace argonaut::tools
