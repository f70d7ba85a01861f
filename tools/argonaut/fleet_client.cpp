#include "fleet_client.hpp"

#include <dlfcn.h>
#include <unistd.h>

#include <array>
#include <climits>
#include <cstdlib>
#include <mutex>
#include <vector>

#include "command.hpp"
#include "fleet_abi.h"

namespace argonaut::tools {

struct FleetClient::Api {
  int (*abi_version)();
  argonaut_fleet* (*open)(const char*, const char*, argonaut_fleet_command_fn, void*, char*,
                          size_t);
  int (*publish)(argonaut_fleet*, const char*);
  size_t (*counters)(const argonaut_fleet*, char*, size_t);
  void (*close)(argonaut_fleet*, double);
  void (*stop)(argonaut_fleet*, double);
  std::string path;
};

namespace {

std::string exe_dir() {
  std::array<char, PATH_MAX> buf{};
  const ssize_t n = ::readlink("/proc/self/exe", buf.data(), buf.size() - 1);
  if (n <= 0) return ".";
  std::string p(buf.data(), static_cast<std::size_t>(n));
  const auto slash = p.rfind('/');
  return slash == std::string::npos ? "." : p.substr(0, slash);
}

template <class F>
F symbol(void* h, const char* name, const std::string& path) {
  void* s = ::dlsym(h, name);
  if (!s) throw InputError("fleet: " + path + " has no " + name + " (not an argonaut fleet plugin)");
  return reinterpret_cast<F>(s);
}

/// Loaded once per process and never unloaded (its bridges' threads and statics live until
/// exit).
const FleetClient::Api& load_api() {
  static std::mutex mutex;
  static std::unique_ptr<FleetClient::Api> api;
  static std::string failure;
  const std::lock_guard lock(mutex);
  if (api) return *api;
  if (!failure.empty()) throw InputError(failure);
  std::vector<std::string> candidates;
  if (const char* env = std::getenv("ARGONAUT_FLEET_PLUGIN"); env && *env)
    candidates.emplace_back(env);
  else {
    const std::string dir = exe_dir();
    candidates.push_back(dir + "/libargonaut_fleet.so");
    candidates.push_back(dir + "/../" ARGONAUT_FLEET_INSTALL_LIBDIR "/argonaut/libargonaut_fleet.so");
  }
  std::string tried;
  for (const std::string& path : candidates) {
    void* h = ::dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!h) {
      const char* why = ::dlerror();
      tried += "\n  " + path + ": " + (why ? why : "cannot load");
      continue;
    }
    auto a = std::make_unique<FleetClient::Api>();
    a->abi_version = symbol<int (*)()>(h, "argonaut_fleet_abi_version", path);
    if (a->abi_version() != ARGONAUT_FLEET_ABI_VERSION)
      throw InputError("fleet: " + path + " speaks fleet ABI " +
                       std::to_string(a->abi_version()) + ", this argonaut " +
                       std::to_string(ARGONAUT_FLEET_ABI_VERSION) + " (a plugin of another build)");
    a->open = symbol<decltype(a->open)>(h, "argonaut_fleet_open", path);
    a->publish = symbol<decltype(a->publish)>(h, "argonaut_fleet_publish", path);
    a->counters = symbol<decltype(a->counters)>(h, "argonaut_fleet_counters", path);
    a->close = symbol<decltype(a->close)>(h, "argonaut_fleet_close", path);
    a->stop = symbol<decltype(a->stop)>(h, "argonaut_fleet_stop", path);
    a->path = path;
    api = std::move(a);
    return *api;
  }
  failure = "fleet: cannot load the fleet plugin (libargonaut_fleet.so; set ARGONAUT_FLEET_PLUGIN "
            "to its path):" + tried;
  throw InputError(failure);
}

}  // namespace

std::unique_ptr<FleetClient> FleetClient::open(const std::string& fleet_json,
                                               const std::string& robot, OnCommand on_command) {
  const Api& api = load_api();
  std::unique_ptr<FleetClient> c(new FleetClient());
  c->api_ = &api;
  c->path_ = api.path;
  c->on_command_ = std::move(on_command);
  std::array<char, 1024> err{};
  c->fleet_ = api.open(fleet_json.c_str(), robot.c_str(), &FleetClient::trampoline, c.get(),
                       err.data(), err.size());
  if (!c->fleet_) throw InputError(std::string(err.data()));
  return c;
}

void FleetClient::trampoline(void* user, const char* command_json) {
  auto* self = static_cast<FleetClient*>(user);
  if (!self->on_command_ || !command_json) return;
  try {  // nothing may unwind into the plugin
    const nlohmann::json j = nlohmann::json::parse(command_json, nullptr, false);
    if (!j.is_discarded()) self->on_command_(j);
  } catch (...) {
  }
}

FleetClient::~FleetClient() { close(1.0); }

bool FleetClient::publish(const nlohmann::json& event) {
  if (!fleet_) return false;
  const std::string s = event.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  return api_->publish(fleet_, s.c_str()) >= 0;
}

nlohmann::json FleetClient::counters() const {
  if (!fleet_) return final_;
  std::string buf(4096, '\0');
  std::size_t n = api_->counters(fleet_, buf.data(), buf.size());
  if (n >= buf.size()) {
    buf.assign(n + 1, '\0');
    n = api_->counters(fleet_, buf.data(), buf.size());
  }
  buf.resize(std::min(n, buf.size() - 1));
  const auto j = nlohmann::json::parse(buf, nullptr, false);
  return j.is_discarded() ? nlohmann::json::object() : j;
}

void FleetClient::close(double linger_s) {
  if (!fleet_) return;
  // Stopped first, so that counters() after close() still says what the flush delivered.
  api_->stop(fleet_, linger_s);
  final_ = counters();
  api_->close(fleet_, 0);
  fleet_ = nullptr;
}

}  // namespace argonaut::tools
