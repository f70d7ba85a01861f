// argonaut: ears and a tonal voice for mobile robots. See README.md and `argonaut --help`.
#include <algorithm>
#include <cstdio>
#include <exception>
#include <string_view>

#include <fftw3.h>

#include "command.hpp"
#include "fftw_wisdom.inc"

namespace argonaut::tools {
std::vector<Command>& registry() {
  static std::vector<Command> commands;
  return commands;
}
}  // namespace argonaut::tools

int main(int argc, char** argv) {
  using namespace argonaut::tools;
  // The receivers' FFT plans from build-time wisdom (fftw_wisdom_gen.cpp): start-up. Wisdom
  // that does not apply is ignored and FFTW plans as without it. Importing costs about 3 M
  // instructions (FFTW sets up its planner), so only the commands that hear pay for it.
  if (argc > 1) {
    const std::string_view command = argv[1];
    for (const std::string_view hears : {"listen", "locate", "demo", "seek", "robot"})
      if (command == hears) fftwf_import_wisdom_from_string(kFftwWisdom);
  }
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
