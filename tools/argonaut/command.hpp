// Subcommand registry: each cmd_<name>.cpp registers itself with a static Registrar, so modules'
// commands are added without touching main.cpp. Also the one place where exit codes are decided
// (run_guarded) and the option checks every command shares (finite_range).
#pragma once

#include <cmath>
#include <cstdio>
#include <functional>
#include <new>
#include <sstream>
#include <stdexcept>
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

/// A bad option value found after parsing (an unknown profile, alphabet or estimator): exit 2.
class UsageError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// An input that cannot be read or used (a file, a config), or a failed run: exit 1.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Runs `step` (reading an input file: audio, an array or bus config), so that whatever it
/// throws, std::invalid_argument included, counts as an input error (exit 1), not a usage error.
template <class Step>
auto reading_input(Step&& step) -> decltype(step()) {
  try {
    return step();
  } catch (const InputError&) {
    throw;
  } catch (const std::bad_alloc&) {
    throw;
  } catch (const std::exception& e) {
    throw InputError(e.what());
  }
}

/// Runs a command's body and maps what it throws to the exit codes every command shares:
/// UsageError and std::invalid_argument (a bad option value the libraries refused) -> 2;
/// InputError and any other exception (unreadable input, failed run, out of memory) -> 1.
/// The message goes to standard error as "argonaut <command>: <reason>".
inline int run_guarded(const char* command, const std::function<int()>& body) noexcept {
  try {
    return body();
  } catch (const InputError& e) {
    std::fprintf(stderr, "argonaut %s: %s\n", command, e.what());
    return kInputError;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "argonaut %s: %s\n", command, e.what());
    return kUsageError;
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "argonaut %s: out of memory\n", command);
    return kInputError;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "argonaut %s: %s\n", command, e.what());
    return kInputError;
  }
}

/// CLI11 check for a number option: finite (no NaN, no infinity) and within [lo, hi] (CLI::Range
/// lets NaN through). A value outside is a usage error (exit 2) with the range in the message.
inline CLI::Validator finite_range(double lo, double hi, const std::string& unit = "") {
  std::ostringstream range;
  range << '[' << lo << ", " << hi << ']' << (unit.empty() ? "" : " ") << unit;
  const std::string text = range.str();
  return CLI::Validator(
      [lo, hi, text](std::string& input) -> std::string {
        double v = 0;
        if (!CLI::detail::lexical_cast(input, v)) return "'" + input + "' is not a number";
        if (!std::isfinite(v)) return "'" + input + "' is not a finite number (allowed: " + text + ")";
        if (v < lo || v > hi) return input + " is outside " + text;
        return {};
      },
      "in " + text);
}

/// --estimator of locate and listen --array: the names direction::make_estimator() accepts,
/// checked when parsing so that a misspelt name is a usage error (exit 2).
inline const CLI::IsMember kEstimatorNames{
    std::vector<std::string>{"SRP-PHAT", "SRP", "srp", "GCC-PHAT", "GCC", "gcc", "MUSIC", "music",
                             "NormMUSIC", "normmusic"}};

}  // namespace argonaut::tools
