// argonaut: ears and a tonal voice for mobile robots. See README.md and `argonaut --help`.
#include <algorithm>
#include <cstdio>
#include <exception>

#include "command.hpp"

namespace argonaut::tools {
std::vector<Command>& registry() {
  static std::vector<Command> commands;
  return commands;
}
}  // namespace argonaut::tools

int main(int argc, char** argv) {
  using namespace argonaut::tools;
  CLI::App app{
      "argonaut: ears and a tonal voice for mobile robots.\n"
      "Robots talk in frequency-coded artificial phonemes, find the bearing of sounds and of\n"
      "speaking robots, carry the events over their sensor network and drive to the source.\n\n"
      "Example: argonaut say --out hello.wav \"hello robot\" && argonaut listen hello.wav",
      "argonaut"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "argonaut 0.1.0");
  int exit_code = kOk;
  auto& commands = registry();
  std::sort(commands.begin(), commands.end(),
            [](const Command& a, const Command& b) { return a.order < b.order; });
  for (auto& command : commands) command.setup(app, exit_code);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? kOk : kUsageError;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "argonaut: %s\n", e.what());
    return kInputError;
  }
  return exit_code;
}
