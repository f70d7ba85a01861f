// A fleet plugin for the robot runtime's tests (tools/fleet/fleet_abi.h), chosen with
// ARGONAUT_FLEET_PLUGIN=<this library>: no engine, no network. It writes every event it is given
// to ARGONAUT_FAKE_FLEET_EVENTS, one JSON line each, and injects the commands of
// ARGONAUT_FAKE_FLEET_COMMANDS: one JSON object a line, {"after_s": t, ...command...}, each
// handed to the runtime (with "via": "fake") t seconds after open, on a thread of its own as a
// bridge would. Blank lines and lines starting with '#' are skipped; a line that is not a JSON
// object with a number "after_s" fails open() with its line number.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <mutex>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "fleet_abi.h"

struct argonaut_fleet {
  std::FILE* events = nullptr;
  std::mutex mutex;  // publish may be called while the command thread runs
  std::vector<std::pair<double, std::string>> commands;
  argonaut_fleet_command_fn on_command = nullptr;
  void* user = nullptr;
  std::thread thread;
  std::condition_variable cv;
  bool stop = false;
  std::atomic<unsigned long long> published{0}, injected{0};
};

namespace {

void fail(char* err, size_t len, const std::string& why) {
  if (err && len > 0) std::snprintf(err, len, "fake fleet: %s", why.c_str());
}

void run_commands(argonaut_fleet* f) {
  const auto t0 = std::chrono::steady_clock::now();
  for (const auto& [after_s, text] : f->commands) {
    std::unique_lock lock(f->mutex);
    const auto due = t0 + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                              std::chrono::duration<double>(after_s));
    if (f->cv.wait_until(lock, due, [f] { return f->stop; })) return;
    lock.unlock();
    f->on_command(f->user, text.c_str());
    ++f->injected;
  }
}

}  // namespace

extern "C" {

ARGONAUT_FLEET_EXPORT int argonaut_fleet_abi_version(void) {
  return ARGONAUT_FLEET_ABI_VERSION;
}

ARGONAUT_FLEET_EXPORT argonaut_fleet* argonaut_fleet_open(const char* /*fleet_json*/,
                                                          const char* /*robot*/,
                                                          argonaut_fleet_command_fn on_command,
                                                          void* user, char* err, size_t err_len) {
  auto* f = new argonaut_fleet();
  f->on_command = on_command;
  f->user = user;
  const char* events = std::getenv("ARGONAUT_FAKE_FLEET_EVENTS");
  if (events && *events) {
    f->events = std::fopen(events, "w");
    if (!f->events) {
      fail(err, err_len, std::string("cannot write ") + events);
      delete f;
      return nullptr;
    }
  }
  if (const char* path = std::getenv("ARGONAUT_FAKE_FLEET_COMMANDS"); path && *path) {
    std::ifstream in(path);
    if (!in) {
      fail(err, err_len, std::string("cannot read ") + path);
      if (f->events) std::fclose(f->events);
      delete f;
      return nullptr;
    }
    std::string line;
    int n = 0;
    while (std::getline(in, line)) {
      ++n;
      if (line.empty() || line[0] == '#') continue;
      nlohmann::json j = nlohmann::json::parse(line, nullptr, false);
      if (!j.is_object() || !j.contains("after_s") || !j["after_s"].is_number()) {
        fail(err, err_len,
             std::string(path) + ":" + std::to_string(n) + ": not {\"after_s\": ...}");
        if (f->events) std::fclose(f->events);
        delete f;
        return nullptr;
      }
      const double after = j["after_s"].get<double>();
      j.erase("after_s");
      j["via"] = "fake";
      f->commands.emplace_back(after, j.dump());
    }
  }
  if (f->on_command && !f->commands.empty()) f->thread = std::thread(run_commands, f);
  return f;
}

ARGONAUT_FLEET_EXPORT int argonaut_fleet_publish(argonaut_fleet* f, const char* event_json) {
  if (!f || !event_json) return 0;
  ++f->published;
  const std::lock_guard lock(f->mutex);
  if (f->events) {
    std::fputs(event_json, f->events);
    std::fputc('\n', f->events);
    std::fflush(f->events);
  }
  return 1;
}

ARGONAUT_FLEET_EXPORT size_t argonaut_fleet_counters(const argonaut_fleet* f, char* out,
                                                     size_t out_len) {
  const std::string s = nlohmann::json{{"fake",
                                        {{"published", f ? f->published.load() : 0ULL},
                                         {"injected", f ? f->injected.load() : 0ULL}}}}
                            .dump();
  if (out && out_len > 0) {
    const size_t n = s.size() < out_len - 1 ? s.size() : out_len - 1;
    std::memcpy(out, s.data(), n);
    out[n] = '\0';
  }
  return s.size();
}

ARGONAUT_FLEET_EXPORT void argonaut_fleet_stop(argonaut_fleet* f, double /*linger_s*/) {
  if (!f) return;
  {
    const std::lock_guard lock(f->mutex);
    f->stop = true;
  }
  f->cv.notify_all();
  if (f->thread.joinable()) f->thread.join();
  if (f->events) std::fclose(f->events);
  f->events = nullptr;
}

ARGONAUT_FLEET_EXPORT void argonaut_fleet_close(argonaut_fleet* f, double linger_s) {
  argonaut_fleet_stop(f, linger_s);
  delete f;
}

}  // extern "C"
