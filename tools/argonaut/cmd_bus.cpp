// `argonaut bus`: run a sensornet node, hub or fault-injecting bridge from a JSON config file.
#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <stdexcept>

#include <argonaut/sensornet.hpp>
#include <boost/asio/signal_set.hpp>

#include "command.hpp"
#include "json_strict.hpp"

namespace argonaut::tools {
namespace {
namespace sn = argonaut::sensornet;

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
    "  argonaut bus --config node.json --monitor --duration 10\n"
    "Every key is checked (unknown keys, types and ranges are errors: exit 2, with the key's "
    "path).\nKeys: role (node|hub|bridge), address (node, hub), telemetry_port (node, 0..65535), "
    "links[]\n(path: must exist; baud: 0 or a standard rate; pace_baud: 0..10000000; rs485; hub: "
    "uplink or\nchild 1..254), a and b (bridge paths), faults (drop, corrupt, truncate, duplicate, "
    "garbage,\nbit_error_rate: 0..1; seed: 0..4294967295).";

constexpr std::size_t kMaxConfigBytes = 1 << 20;  // a bus config is a few hundred bytes

struct LinkSpec {
  sn::SerialConfig serial;
  bool uplink = false;
  int child = 0;  // hub: 1..254, 0 = none
};

/// A bus config, validated before anything is opened (docs/SENSORNET.md "argonaut bus config").
struct BusSpec {
  std::string role;
  sn::Address address{};
  std::optional<std::uint16_t> telemetry_port;
  std::vector<LinkSpec> links;
  std::string a, b;  // bridge
  sn::FaultConfig faults;
};

std::string read_config(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open the config");
  std::string text;
  char buf[4096];
  while (in.read(buf, sizeof buf) || in.gcount() > 0) {
    text.append(buf, static_cast<std::size_t>(in.gcount()));
    if (text.size() > kMaxConfigBytes)
      throw InputError(path + ": larger than " + std::to_string(kMaxConfigBytes) + " bytes");
  }
  if (in.bad()) throw InputError(path + ": read error");
  return text;
}

sn::Address address_of(StrictObject& o, const std::string& key) {
  const std::string s = o.string(key, true, 64);
  const auto a = sn::Address::parse(s);
  if (!a || a->is_broadcast())
    o.fail_at(o.at(key), "'" + s +
                             "' is not an address (\"root\", or 1..254 per level, up to 4 levels, "
                             "dot-separated: \"2\", \"1.3\")");
  return *a;
}

std::string existing_path(StrictObject& o, const std::string& key) {
  const std::string p = o.string(key, true);
  std::error_code ec;
  if (!std::filesystem::exists(p, ec))
    o.fail_at(o.at(key), "'" + p + "' does not exist (a serial device or pty path)");
  return p;
}

LinkSpec link_spec(StrictObject l, bool hub) {
  LinkSpec spec;
  spec.serial.path = existing_path(l, "path");
  const long long baud = l.integer("baud", 115200, 0, 1'000'000);
  if (baud != 0 && !sn::is_supported_baud(static_cast<std::uint32_t>(baud)))
    l.fail_at(l.at("baud"),
              "must be 0 (leave the port's speed) or a standard rate: 1200, 2400, "
              "4800, 9600, 19200, 38400, 57600, 115200, 230400, 460800, 921600, "
              "1000000 (got " +
                  std::to_string(baud) + ")");
  spec.serial.baud = static_cast<std::uint32_t>(baud);
  spec.serial.pace_baud = static_cast<std::uint32_t>(l.integer("pace_baud", 0, 0, 10'000'000));
  spec.serial.rs485 = l.boolean("rs485", false);
  if (hub) {
    spec.uplink = l.boolean("uplink", false);
    spec.child = static_cast<int>(l.integer("child", 0, 1, 254));
    if (spec.uplink == (spec.child != 0))
      l.fail("a hub link needs exactly one of \"uplink\": true or \"child\": <1..254>");
  }
  l.done();
  return spec;
}

BusSpec parse_bus_config(const std::string& text, const std::string& file) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw ConfigError(file + ": not JSON: " + e.what());
  }
  StrictObject top(j, "", file);
  BusSpec spec;
  const nlohmann::json& role = top.need("role");
  if (!role.is_string() || (role != "node" && role != "hub" && role != "bridge"))
    top.fail_at("role", "must be one of node, hub, bridge (got " + role.dump() + ")");
  spec.role = role.get<std::string>();
  if (spec.role == "node" || spec.role == "hub") {
    spec.address = address_of(top, "address");
    const bool hub = spec.role == "hub";
    if (hub && spec.address.depth() >= sn::Address::kMaxDepth)
      top.fail_at("address", "a hub's address must leave a level for its children (<= 3 levels)");
    if (!hub && top.has("telemetry_port"))
      spec.telemetry_port = static_cast<std::uint16_t>(top.integer("telemetry_port", 0, 0, 65535));
    const auto& links = top.array("links");
    std::set<int> children;
    for (std::size_t i = 0; i < links.size(); ++i) {
      spec.links.push_back(
          link_spec(StrictObject(links[i], "links[" + std::to_string(i) + "]", file), hub));
      const int c = spec.links.back().child;
      if (c && !children.insert(c).second)
        top.fail_at("links[" + std::to_string(i) + "].child",
                    "child " + std::to_string(c) + " is given twice");
    }
  } else {
    spec.a = existing_path(top, "a");
    spec.b = existing_path(top, "b");
    StrictObject f = top.object("faults");
    spec.faults.drop = f.number("drop", 0, 0, 1);
    spec.faults.corrupt = f.number("corrupt", 0, 0, 1);
    spec.faults.truncate = f.number("truncate", 0, 0, 1);
    spec.faults.duplicate = f.number("duplicate", 0, 0, 1);
    spec.faults.garbage = f.number("garbage", 0, 0, 1);
    spec.faults.bit_error_rate = f.number("bit_error_rate", 0, 0, 1);
    spec.faults.seed = static_cast<std::uint32_t>(f.integer("seed", 1, 0, 0xFFFFFFFFll));
    f.done();
  }
  top.done();
  return spec;
}

void print_counters(const sn::Link& l) {
  const auto& c = l.counters();
  auto u = [](std::uint64_t v) { return static_cast<unsigned long long>(v); };
  std::printf(
      "  %-12s %s tx %llu rx %llu bytes_tx %llu bytes_rx %llu crc %llu framing %llu version %llu "
      "oversize %llu would_block %llu tx_dropped %llu overflow %llu cut %llu timeouts %llu "
      "retries %llu dup %llu failed %llu disconnects %llu reconnects %llu\n",
      l.name().c_str(), l.state() == sn::LinkState::up ? "up  " : "DOWN", u(c.frames_tx),
      u(c.frames_rx), u(c.bytes_tx), u(c.bytes_rx), u(c.crc_errors), u(c.framing_errors),
      u(c.version_errors), u(c.oversize), u(c.tx_would_block), u(c.tx_dropped), u(c.rx_overflow),
      u(c.cut_frames), u(c.timeouts), u(c.retries), u(c.duplicates), u(c.delivery_failed),
      u(c.disconnects), u(c.reconnects));
}

void print_node(const sn::Node& n) {
  const auto& c = n.counters();
  auto u = [](std::uint64_t v) { return static_cast<unsigned long long>(v); };
  std::printf(
      "  node %s published %llu delivered %llu duplicates %llu acks_tx %llu acks_rx %llu "
      "retries %llu failed %llu cut_notices %llu not_for_us %llu bad_frames %llu stale %llu "
      "pending_full %llu no_subscriber %llu restarts %llu sources_full %llu evictions %llu "
      "stale_acks %llu\n",
      n.address().to_string().c_str(), u(c.published), u(c.delivered), u(c.duplicates),
      u(c.acks_tx), u(c.acks_rx), u(c.retries), u(c.delivery_failed), u(c.cut_notices),
      u(c.not_for_us), u(c.bad_frames), u(c.stale), u(c.pending_full), u(c.no_subscriber),
      u(c.restarts), u(c.sources_full), u(c.source_evictions), u(c.stale_acks));
}

int run(const BusSpec& spec, bool monitor, double duration_s) {
  boost::asio::io_context io;
  std::vector<std::unique_ptr<sn::StreamLink>> links;
  std::unique_ptr<sn::Node> node;
  std::unique_ptr<sn::Hub> hub;
  std::unique_ptr<sn::TelemetryServer> telemetry;
  std::unique_ptr<sn::LineSim> bridge;
  for (std::size_t i = 0; i < spec.links.size(); ++i)
    links.push_back(
        std::make_unique<sn::StreamLink>(io, "link" + std::to_string(i), spec.links[i].serial));
  if (spec.role == "node") {
    sn::NodeConfig nc;
    nc.address = spec.address;
    node = std::make_unique<sn::Node>(io, nc);
    for (auto& l : links) node->add_link(*l);
    if (spec.telemetry_port) {
      telemetry = std::make_unique<sn::TelemetryServer>(io, "127.0.0.1", *spec.telemetry_port);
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
  } else if (spec.role == "hub") {
    hub = std::make_unique<sn::Hub>(sn::Hub::Config{spec.address, 16});
    for (std::size_t i = 0; i < spec.links.size(); ++i) {
      if (spec.links[i].uplink)
        hub->add_uplink(*links[i]);
      else
        hub->add_child(static_cast<std::uint8_t>(spec.links[i].child), *links[i]);
    }
  } else {
    std::vector<int> fds;
    for (const std::string* p : {&spec.a, &spec.b}) {
      const int fd = ::open(p->c_str(), O_RDWR | O_NOCTTY | O_CLOEXEC);
      if (fd < 0) throw InputError("bridge: cannot open '" + *p + "': " + std::strerror(errno));
      fds.push_back(fd);
    }
    bridge = std::make_unique<sn::LineSim>(io, fds, spec.faults);
    bridge->start();
  }
  for (auto& l : links) l->start();
  boost::asio::signal_set signals(io, SIGINT, SIGTERM);
  signals.async_wait([&](const boost::system::error_code&, int) { io.stop(); });
  const auto t0 = std::chrono::steady_clock::now();
  auto next = t0 + std::chrono::seconds(1);
  auto u = [](std::uint64_t v) { return static_cast<unsigned long long>(v); };
  while (!io.stopped()) {
    io.run_for(std::chrono::milliseconds(50));
    const auto now = std::chrono::steady_clock::now();
    if (duration_s > 0 && now - t0 > std::chrono::duration<double>(duration_s)) break;
    if (monitor && now >= next) {
      next += std::chrono::seconds(1);
      std::printf("counters:\n");
      for (auto& l : links) print_counters(*l);
      if (node) print_node(*node);
      if (hub) {
        const auto& c = hub->counters();
        std::printf(
            "  hub %s forwarded %llu broadcast %llu local %llu cut %llu broadcast_dropped %llu "
            "notices_lost %llu hop_limit %llu bad_frames %llu\n",
            hub->address().to_string().c_str(), u(c.forwarded), u(c.broadcast), u(c.local),
            u(c.cut), u(c.broadcast_dropped), u(c.notices_lost), u(c.hop_limit), u(c.bad_frames));
      }
      if (telemetry) {
        const auto c = telemetry->counters();
        std::printf(
            "  telemetry clients %zu accepted %llu rejected %llu disconnects %llu forwarded %llu "
            "dropped %llu bad_requests %llu garbage %llu too_large %llu\n",
            telemetry->clients(), u(c.accepted), u(c.rejected), u(c.disconnects), u(c.forwarded),
            u(c.dropped), u(c.bad_requests), u(c.garbage_frames), u(c.too_large));
      }
      if (bridge) {
        const auto& c = bridge->counters();
        std::printf("  bridge frames %llu dropped %llu corrupted %llu bit errors %llu\n",
                    u(c.frames), u(c.dropped), u(c.corrupted), u(c.bit_errors));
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
              // A config that is not valid is a usage error (exit 2, the key's path in the
              // message); an unreadable config or a failure of the line is exit 1.
              cmd->callback([=, &exit_code] {
                exit_code = run_guarded("bus", [&] {
                  const BusSpec spec = parse_bus_config(read_config(*config), *config);
                  return reading_input([&] { return run(spec, *monitor, *duration); });
                });
              });
            }}};
}  // namespace
}  // namespace argonaut::tools
