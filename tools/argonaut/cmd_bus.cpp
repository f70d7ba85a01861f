// `argonaut bus`: run a sensornet node, hub or fault-injecting bridge from a JSON config file.
#include <fcntl.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include <argonaut/sensornet.hpp>
#include <boost/asio/signal_set.hpp>

#include "command.hpp"

namespace argonaut::tools {
namespace {
namespace sn = argonaut::sensornet;
using json = nlohmann::json;

constexpr double kMaxDurationS = 1e7;  ///< --duration limit (about 116 days)

const char* kHelp =
    "Run a sensornet node, hub or bridge from a small JSON config.\n\n"
    "Example (node 2 on a serial line, telemetry on 127.0.0.1:5555):\n"
    "  {\"role\": \"node\", \"address\": \"2\", \"telemetry_port\": 5555,\n"
    "   \"links\": [{\"path\": \"/dev/ttyUSB0\", \"baud\": 115200}]}\n"
    "Hub 1 with an uplink and child 3:  {\"role\": \"hub\", \"address\": \"1\", \"links\": [\n"
    "   {\"path\": \"/dev/ttyS0\", \"uplink\": true}, {\"path\": \"/dev/ttyS1\", \"child\": 3}]}\n"
    "Fault bridge between two pty masters' peers:  {\"role\": \"bridge\", \"a\": \"/tmp/a\", "
    "\"b\": \"/tmp/b\",\n"
    "   \"faults\": {\"drop\": 0.01, \"bit_error_rate\": 1e-3, \"seed\": 1}}\n"
    "  argonaut bus --config node.json --monitor --duration 10";

sn::Address address(const json& j, const char* key) {
  const std::string s = j.value(key, std::string{});
  const auto a = sn::Address::parse(s);
  if (!a || a->is_broadcast())
    throw std::invalid_argument(std::string("bad address '") + s + "' in \"" + key + "\"");
  return *a;
}

void print_counters(const sn::Link& l) {
  const auto& c = l.counters();
  std::printf(
      "  %-12s %s tx %llu rx %llu crc %llu framing %llu timeouts %llu retries %llu dup %llu "
      "overflow %llu reconnects %llu\n",
      l.name().c_str(), l.state() == sn::LinkState::up ? "up  " : "DOWN",
      static_cast<unsigned long long>(c.frames_tx), static_cast<unsigned long long>(c.frames_rx),
      static_cast<unsigned long long>(c.crc_errors),
      static_cast<unsigned long long>(c.framing_errors),
      static_cast<unsigned long long>(c.timeouts), static_cast<unsigned long long>(c.retries),
      static_cast<unsigned long long>(c.duplicates), static_cast<unsigned long long>(c.rx_overflow),
      static_cast<unsigned long long>(c.reconnects));
}

int run(const std::string& path, bool monitor, double duration_s) {
  std::ifstream in(path);
  if (!in) throw std::invalid_argument("cannot read config " + path);
  json cfg;
  try {
    cfg = json::parse(in);
  } catch (const json::parse_error& e) {
    throw std::invalid_argument("config " + path + ": " + e.what());
  }
  boost::asio::io_context io;
  const std::string role = cfg.value("role", std::string{});
  std::vector<std::unique_ptr<sn::StreamLink>> links;
  std::unique_ptr<sn::Node> node;
  std::unique_ptr<sn::Hub> hub;
  std::unique_ptr<sn::TelemetryServer> telemetry;
  std::unique_ptr<sn::LineSim> bridge;
  auto make_link = [&](const json& l, std::size_t i) {
    sn::SerialConfig sc;
    sc.path = l.value("path", std::string{});
    if (sc.path.empty())
      throw std::invalid_argument("links[" + std::to_string(i) + "]: \"path\" is required");
    sc.baud = l.value("baud", 115200u);
    sc.pace_baud = l.value("pace_baud", 0u);
    sc.rs485 = l.value("rs485", false);
    links.push_back(std::make_unique<sn::StreamLink>(io, "link" + std::to_string(i), sc));
    return links.back().get();
  };
  if (role == "node") {
    sn::NodeConfig nc;
    nc.address = address(cfg, "address");
    node = std::make_unique<sn::Node>(io, nc);
    std::size_t i = 0;
    for (const auto& l : cfg.value("links", json::array())) node->add_link(*make_link(l, i++));
    if (cfg.contains("telemetry_port")) {
      telemetry = std::make_unique<sn::TelemetryServer>(io, "127.0.0.1",
                                                        cfg["telemetry_port"].get<std::uint16_t>());
      telemetry->attach(*node);
      std::printf("telemetry on 127.0.0.1:%u\n", telemetry->port());
    }
    if (monitor)
      node->on_frame([](sn::Link& l, const sn::FrameView& f) {
        std::printf("%s kind %u %s -> %s subject %u seq %u age %u us %zu bytes\n", l.name().c_str(),
                    static_cast<unsigned>(f.header.kind), f.header.src.to_string().c_str(),
                    f.header.dst.to_string().c_str(), f.header.subject, f.header.seq,
                    f.header.age_us, f.payload.size());
      });
    node->on_peer([](sn::Address a, bool alive) {
      std::printf("peer %s %s\n", a.to_string().c_str(), alive ? "alive" : "DEAD");
    });
    node->on_delivery_failed([](const sn::DeliveryFailure& f) {
      std::printf("delivery failed to %s subject %u seq %u\n", f.dst.to_string().c_str(), f.subject,
                  f.seq);
    });
    node->start();
  } else if (role == "hub") {
    hub = std::make_unique<sn::Hub>(sn::Hub::Config{address(cfg, "address"), 16});
    std::size_t i = 0;
    for (const auto& l : cfg.value("links", json::array())) {
      sn::Link* link = make_link(l, i++);
      if (l.value("uplink", false))
        hub->add_uplink(*link);
      else if (l.contains("child"))
        hub->add_child(l["child"].get<std::uint8_t>(), *link);
      else
        throw std::invalid_argument("hub links need \"uplink\": true or \"child\": <1..254>");
    }
  } else if (role == "bridge") {
    sn::FaultConfig fc;
    const json f = cfg.value("faults", json::object());
    fc.drop = f.value("drop", 0.0);
    fc.corrupt = f.value("corrupt", 0.0);
    fc.truncate = f.value("truncate", 0.0);
    fc.duplicate = f.value("duplicate", 0.0);
    fc.garbage = f.value("garbage", 0.0);
    fc.bit_error_rate = f.value("bit_error_rate", 0.0);
    fc.seed = f.value("seed", 1u);
    std::vector<int> fds;
    for (const char* k : {"a", "b"}) {
      const std::string p = cfg.value(k, std::string{});
      const int fd = ::open(p.c_str(), O_RDWR | O_NOCTTY | O_CLOEXEC);
      if (fd < 0)
        throw std::invalid_argument(std::string("bridge: cannot open \"") + k + "\" = '" + p + "'");
      fds.push_back(fd);
    }
    bridge = std::make_unique<sn::LineSim>(io, fds, fc);
    bridge->start();
  } else {
    throw std::invalid_argument("config: \"role\" must be node, hub or bridge (got '" + role +
                                "')");
  }
  for (auto& l : links) l->start();
  boost::asio::signal_set signals(io, SIGINT, SIGTERM);
  signals.async_wait([&](const boost::system::error_code&, int) { io.stop(); });
  const auto t0 = std::chrono::steady_clock::now();
  auto next = t0 + std::chrono::seconds(1);
  while (!io.stopped()) {
    io.run_for(std::chrono::milliseconds(50));
    const auto now = std::chrono::steady_clock::now();
    if (duration_s > 0 && now - t0 > std::chrono::duration<double>(duration_s)) break;
    if (monitor && now >= next) {
      next += std::chrono::seconds(1);
      std::printf("counters:\n");
      for (auto& l : links) print_counters(*l);
      if (bridge) {
        const auto& c = bridge->counters();
        std::printf("  bridge frames %llu dropped %llu corrupted %llu bit errors %llu\n",
                    static_cast<unsigned long long>(c.frames),
                    static_cast<unsigned long long>(c.dropped),
                    static_cast<unsigned long long>(c.corrupted),
                    static_cast<unsigned long long>(c.bit_errors));
      }
      std::fflush(stdout);
    }
  }
  return kOk;
}

const Registrar reg{
    Command{"bus", 50, [](CLI::App& app, int& exit_code) {
              auto* cmd = app.add_subcommand("bus", "Run a sensornet node, hub or bridge");
              cmd->footer(kHelp);
              auto config = std::make_shared<std::string>();
              auto monitor = std::make_shared<bool>(false);
              auto duration = std::make_shared<double>(0);
              cmd->add_option("-c,--config", *config, "JSON config file")->required();
              cmd->add_flag("--monitor", *monitor, "print traffic and counters every second");
              cmd->add_option("--duration", *duration,
                              "stop after this many seconds (0 = run until SIGINT)")
                  ->check(finite_range(0, kMaxDurationS, "s"));
              // Every failure after parsing is the config's or the line's: exit 1.
              cmd->callback([=, &exit_code] {
                exit_code = run_guarded("bus", [&] {
                  return reading_input([&] { return run(*config, *monitor, *duration); });
                });
              });
            }}};
}  // namespace
}  // namespace argonaut::tools
