// `argonaut bus`: run a sensornet node, hub or fault-injecting bridge from a JSON config file.
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <stdexcept>

#include <argonaut/motion/wire.hpp>
#include <argonaut/sensornet.hpp>
#include <boost/asio/ip/address.hpp>
#include <boost/asio/signal_set.hpp>

#include "command.hpp"
#include "json_strict.hpp"
#include "robot_motion.hpp"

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
    "Node 3 joining node 2 over TCP (node 2: \"mode\": \"listen\"; the connecting side retries\n"
    "with back-off, either may start first or restart):\n"
    "  {\"role\": \"node\", \"address\": \"3\", \"links\": [{\"tcp\": \"127.0.0.1:7000\", "
    "\"mode\": \"connect\"}]}\n"
    "  argonaut bus --config node.json --monitor --duration 10\n"
    "  argonaut bus send -c node.json --subject 0x0100 --payload hello\n"
    "  argonaut bus echo -c node.json --json --duration 1\n"
    "  argonaut bus nodes -c node.json --wait 0.5\n"
    "  argonaut bus send -c node.json --estop\n"
    "(`argonaut bus send --help` etc. for each.) --monitor --json prints one JSON object of every\n"
    "counter a second and one per frame (filters: --subject, --source); a link that is down\n"
    "carries its \"reason\".\n"
    "Every key is checked (unknown keys, types and ranges are errors: exit 2, with the key's "
    "path).\nKeys: role (node|hub|bridge|modbus_slave|modbus_master), address (node, hub), "
    "telemetry_port (node, 0..65535), "
    "telemetry_bind\n(a numeric address, default 127.0.0.1; any other than loopback needs "
    "telemetry_token), telemetry_token\n(16..256 characters: clients send it first), "
    "telemetry_require_token (a token even on loopback), links[]\n(exactly one of path: must "
    "exist, or tcp: \"host:port\" with mode connect|listen "
    "and\nreconnect_max_ms 1..60000; serial only: baud: 0 or a standard rate; pace_baud: "
    "0..10000000; rs485;\nrs485_poll: {master, stations: [addresses], poll_timeout_ms, "
    "max_frames_per_poll} for\nhalf-duplex polling; or can: a SocketCAN interface; hub: uplink or "
    "child 1..254), a and b\n(bridge paths), faults (drop, corrupt, truncate, duplicate, garbage, "
    "bit_error_rate: 0..1;\nseed: 0..4294967295). modbus_slave: path, baud, pace_baud, rs485, unit "
    "1..247, registers (a file:\n{\"holding\": [...], \"input\": [...]}); modbus_master: path, "
    "baud, pace_baud, rs485,\nresponse_timeout_ms (then `argonaut bus modbus`).";

constexpr std::size_t kMaxConfigBytes = 1 << 20;  // a bus config is a few hundred bytes

struct LinkSpec {
  sn::SerialConfig serial;
  std::string can;                                  // a SocketCAN interface (instead of serial)
  std::optional<sn::Rs485Link::Config> rs485_poll;  // half-duplex multi-drop with master polling
  bool uplink = false;
  int child = 0;  // hub: 1..254, 0 = none
};

/// A bus config, validated before anything is opened (docs/SENSORNET.md "argonaut bus config").
struct BusSpec {
  std::string role;
  sn::Address address{};
  std::optional<std::uint16_t> telemetry_port;
  std::string telemetry_bind = "127.0.0.1";
  std::string telemetry_token;  // empty: none (loopback only)
  std::vector<LinkSpec> links;
  std::string a, b;  // bridge
  sn::FaultConfig faults;
  // modbus_slave / modbus_master: one RTU port
  sn::ModbusConfig modbus;
  std::vector<std::uint16_t> holding, input;  // modbus_slave: the register map file's values
};

std::string read_config(const std::string& path);

/// A register map file: {"holding": [v0, v1, ...], "input": [...]} (values 0..65535, at most
/// 65536 of each; register n is element n).
void read_register_map(BusSpec& spec, const std::string& path) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(read_config(path));
  } catch (const nlohmann::json::exception& e) {
    throw ConfigError(path + ": not JSON: " + e.what());
  }
  StrictObject m(j, "", path);
  for (const char* key : {"holding", "input"}) {
    if (!m.has(key)) continue;
    const auto& a = m.array(key);
    if (a.size() > 65536) m.fail_at(key, "has more than 65536 registers");
    auto& out = std::string(key) == "holding" ? spec.holding : spec.input;
    for (std::size_t i = 0; i < a.size(); ++i) {
      if (!a[i].is_number_unsigned() || a[i].get<unsigned long long>() > 65535)
        m.fail_at(std::string(key) + "[" + std::to_string(i) + "]",
                  "must be an integer in 0..65535");
      out.push_back(static_cast<std::uint16_t>(a[i].get<unsigned long long>()));
    }
  }
  m.done();
  if (spec.holding.empty() && spec.input.empty())
    throw ConfigError(path + ": (top level): needs \"holding\" or \"input\" registers");
}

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

/// "host:port" (host a name or a numeric address; "[::1]:7000" for IPv6) -> a TCP endpoint.
sn::TcpEndpoint tcp_endpoint(StrictObject& l) {
  const std::string s = l.string("tcp", true, 300);
  const auto colon = s.rfind(':');
  std::string host = colon == std::string::npos ? "" : s.substr(0, colon);
  const std::string port = colon == std::string::npos ? "" : s.substr(colon + 1);
  if (host.size() >= 2 && host.front() == '[' && host.back() == ']')
    host = host.substr(1, host.size() - 2);
  const bool digits = !port.empty() && port.size() <= 5 &&
                      port.find_first_not_of("0123456789") == std::string::npos;
  const long port_n = digits ? std::stol(port) : 0;
  if (host.empty() || port_n < 1 || port_n > 65535)
    l.fail_at(l.at("tcp"), "must be \"host:port\" with port 1..65535 (got '" + s + "')");
  sn::TcpEndpoint t;
  t.host = host;
  t.port = static_cast<std::uint16_t>(port_n);
  const std::string mode = l.string("mode", false, 16);
  if (!mode.empty() && mode != "connect" && mode != "listen")
    l.fail_at(l.at("mode"), "must be \"connect\" or \"listen\" (got '" + mode + "')");
  t.listen = mode == "listen";
  return t;
}

LinkSpec link_spec(StrictObject l, bool hub, sn::Address self) {
  LinkSpec spec;
  if (int{l.has("tcp")} + int{l.has("path")} + int{l.has("can")} != 1)
    l.fail(
        "a link needs exactly one of \"path\" (serial, pty), \"tcp\" (\"host:port\") or "
        "\"can\" (a SocketCAN interface)");
  if (l.has("can")) {
    if (hub) l.fail_at(l.at("can"), "CAN links are for nodes (a hub's ports are byte streams)");
    spec.can = l.string("can", true, 15);  // IFNAMSIZ - 1
    if (self.leaf() == 0 || self.leaf() == 255)
      l.fail_at(l.at("can"), "a CAN node needs an address whose last level is 1..254");
  } else if (l.has("tcp")) {
    spec.serial.tcp = tcp_endpoint(l);
    const long long ms = l.integer("reconnect_max_ms", 1000, 1, 60'000);
    spec.serial.reconnect_max = std::chrono::milliseconds(ms);
    spec.serial.reconnect_period = std::chrono::milliseconds(std::min<long long>(20, ms));
  } else {  // baud, pace_baud and rs485 are serial keys: on a tcp link they are unknown keys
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
    if (l.has("rs485_poll")) {
      if (hub) l.fail_at(l.at("rs485_poll"), "RS-485 polling is for nodes");
      StrictObject p = l.object("rs485_poll");
      sn::Rs485Link::Config rc;
      rc.self = self;
      rc.master = p.boolean("master", false);
      if (p.has("stations")) {
        if (!rc.master) p.fail_at(p.at("stations"), "only the master polls stations");
        const auto& st = p.array("stations");
        for (std::size_t i = 0; i < st.size(); ++i) {
          const std::string key = "stations[" + std::to_string(i) + "]";
          const auto a =
              st[i].is_string() ? sn::Address::parse(st[i].get<std::string>()) : std::nullopt;
          if (!a || a->is_broadcast() || *a == self)
            p.fail_at(p.at(key), "must be another station's address (\"3\", \"1.4\")");
          rc.poll_list.push_back(*a);
        }
      }
      if (rc.master && rc.poll_list.empty())
        p.fail_at(p.at("stations"), "a master needs a non-empty list of stations to poll");
      rc.poll_timeout =
          std::chrono::microseconds(1000 * p.integer("poll_timeout_ms", 20, 1, 10'000));
      rc.max_frames_per_poll = static_cast<std::size_t>(p.integer("max_frames_per_poll", 8, 1, 64));
      p.done();
      spec.rs485_poll = rc;
    }
  }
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
  if (!role.is_string() || (role != "node" && role != "hub" && role != "bridge" &&
                            role != "modbus_slave" && role != "modbus_master"))
    top.fail_at("role", "must be one of node, hub, bridge, modbus_slave, modbus_master (got " +
                            role.dump() + ")");
  spec.role = role.get<std::string>();
  if (spec.role == "modbus_slave" || spec.role == "modbus_master") {
    spec.modbus.path = existing_path(top, "path");
    const long long baud = top.integer("baud", 9600, 1200, 1'000'000);
    if (!sn::is_supported_baud(static_cast<std::uint32_t>(baud)))
      top.fail_at("baud",
                  "must be a standard rate 1200..1000000 (got " + std::to_string(baud) + ")");
    spec.modbus.baud = static_cast<std::uint32_t>(baud);
    spec.modbus.pace_baud = static_cast<std::uint32_t>(top.integer("pace_baud", 0, 0, 10'000'000));
    spec.modbus.rs485 = top.boolean("rs485", false);
    if (spec.role == "modbus_slave") {
      spec.modbus.unit = static_cast<std::uint8_t>(top.integer("unit", 1, 1, 247));
      std::string map = top.string("registers", true);
      std::filesystem::path mp(map);
      if (mp.is_relative()) mp = std::filesystem::path(file).parent_path() / mp;
      std::error_code ec;
      if (!std::filesystem::exists(mp, ec))
        top.fail_at("registers", "'" + map + "' does not exist (a register map file)");
      read_register_map(spec, mp.string());
    } else {
      spec.modbus.response_timeout =
          std::chrono::microseconds(1000 * top.integer("response_timeout_ms", 200, 1, 60'000));
    }
  } else if (spec.role == "node" || spec.role == "hub") {
    spec.address = address_of(top, "address");
    const bool hub = spec.role == "hub";
    if (hub && spec.address.depth() >= sn::Address::kMaxDepth)
      top.fail_at("address", "a hub's address must leave a level for its children (<= 3 levels)");
    if (!hub && top.has("telemetry_port"))
      spec.telemetry_port = static_cast<std::uint16_t>(top.integer("telemetry_port", 0, 0, 65535));
    if (!hub) {
      const std::string bind = top.string("telemetry_bind", false, 64);
      if (!bind.empty()) {
        boost::system::error_code ec;
        const auto a = boost::asio::ip::make_address(bind, ec);
        if (ec)
          top.fail_at("telemetry_bind", "'" + bind + "' is not a numeric IPv4 or IPv6 address");
        spec.telemetry_bind = bind;
        if (!a.is_loopback() && !top.has("telemetry_token"))
          top.fail_at("telemetry_token",
                      "is required when telemetry_bind is not a loopback address (" + bind + ")");
      }
      const bool require = top.boolean("telemetry_require_token", false);
      spec.telemetry_token = top.string("telemetry_token", require, 256);
      if (!spec.telemetry_token.empty() && spec.telemetry_token.size() < 16)
        top.fail_at("telemetry_token",
                    "must be at least 16 characters (a guessable token is no "
                    "protection)");
      if ((top.has("telemetry_bind") || top.has("telemetry_token")) && !spec.telemetry_port)
        top.fail_at("telemetry_port", "is required with telemetry_bind or telemetry_token");
    }
    const auto& links = top.array("links");
    std::set<int> children;
    for (std::size_t i = 0; i < links.size(); ++i) {
      spec.links.push_back(link_spec(
          StrictObject(links[i], "links[" + std::to_string(i) + "]", file), hub, spec.address));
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

/// Why a link is down ("" while up): the last error of its medium.
std::string down_reason(const sn::Link& l) {
  if (l.state() == sn::LinkState::up) return "";
  if (const auto* s = dynamic_cast<const sn::StreamLink*>(&l)) {
    const std::error_code ec = s->last_error();
    if (ec) return ec.message();
  }
  return "not connected";
}

void print_counters(const sn::Link& l) {
  const auto& c = l.counters();
  auto u = [](std::uint64_t v) { return static_cast<unsigned long long>(v); };
  const std::string why = down_reason(l);
  std::printf(
      "  %-12s %s tx %llu rx %llu bytes_tx %llu bytes_rx %llu crc %llu framing %llu version %llu "
      "oversize %llu would_block %llu tx_dropped %llu overflow %llu cut %llu timeouts %llu "
      "retries %llu dup %llu failed %llu disconnects %llu reconnects %llu%s%s\n",
      l.name().c_str(), l.state() == sn::LinkState::up ? "up  " : "DOWN", u(c.frames_tx),
      u(c.frames_rx), u(c.bytes_tx), u(c.bytes_rx), u(c.crc_errors), u(c.framing_errors),
      u(c.version_errors), u(c.oversize), u(c.tx_would_block), u(c.tx_dropped), u(c.rx_overflow),
      u(c.cut_frames), u(c.timeouts), u(c.retries), u(c.duplicates), u(c.delivery_failed),
      u(c.disconnects), u(c.reconnects), why.empty() ? "" : " reason: ", why.c_str());
}

nlohmann::json link_json(const sn::Link& l) {
  const auto& c = l.counters();
  nlohmann::json j = {{"name", l.name()},
                      {"state", l.state() == sn::LinkState::up ? "up" : "down"},
                      {"frames_tx", c.frames_tx},
                      {"frames_rx", c.frames_rx},
                      {"bytes_tx", c.bytes_tx},
                      {"bytes_rx", c.bytes_rx},
                      {"crc_errors", c.crc_errors},
                      {"framing_errors", c.framing_errors},
                      {"version_errors", c.version_errors},
                      {"oversize", c.oversize},
                      {"tx_would_block", c.tx_would_block},
                      {"tx_dropped", c.tx_dropped},
                      {"rx_overflow", c.rx_overflow},
                      {"cut_frames", c.cut_frames},
                      {"timeouts", c.timeouts},
                      {"retries", c.retries},
                      {"duplicates", c.duplicates},
                      {"delivery_failed", c.delivery_failed},
                      {"disconnects", c.disconnects},
                      {"reconnects", c.reconnects},
                      {"error_frames", c.error_frames},
                      {"bus_off", c.bus_off}};
  if (l.state() != sn::LinkState::up) j["reason"] = down_reason(l);
  return j;
}

nlohmann::json node_json(const sn::Node& n) {
  const auto& c = n.counters();
  return {{"address", n.address().to_string()},
          {"boot_id", n.boot_id()},
          {"published", c.published},
          {"delivered", c.delivered},
          {"duplicates", c.duplicates},
          {"acks_tx", c.acks_tx},
          {"acks_rx", c.acks_rx},
          {"retries", c.retries},
          {"delivery_failed", c.delivery_failed},
          {"cut_notices", c.cut_notices},
          {"not_for_us", c.not_for_us},
          {"bad_frames", c.bad_frames},
          {"stale", c.stale},
          {"pending_full", c.pending_full},
          {"no_subscriber", c.no_subscriber},
          {"restarts", c.restarts},
          {"sources_full", c.sources_full},
          {"source_evictions", c.source_evictions},
          {"stale_acks", c.stale_acks}};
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

/// What `argonaut bus` is asked to do besides running the config's role.
struct BusAction {
  enum class Kind { run, send, echo, nodes, modbus } kind = Kind::run;
  bool monitor = false, json = false;
  double duration_s = 0;
  std::optional<std::uint16_t> subject;  // send: the subject; echo, monitor: a filter
  std::optional<sn::Address> source;     // monitor: a filter
  std::vector<std::byte> payload;        // send
  std::optional<sn::Address> to;         // send: unicast destination (needed by --reliable)
  bool reliable = false;
  std::optional<motion::EStopAction> estop;  // send: the robot runtime's e-stop message
  long long count = 0;                       // echo: stop after this many (0: run on)
  // modbus (a modbus_master config): one transaction
  enum class Op { read_holding, read_input, write } op = Op::read_holding;
  std::uint8_t unit = 1;
  std::uint16_t address = 0, quantity = 1;
  std::vector<std::uint16_t> values;
  double wait_s = 3;  // send, nodes: how long to wait for a link / for peers
};

double wall_time_s() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

std::string hex_of(std::span<const std::byte> p) {
  static const char* d = "0123456789abcdef";
  std::string s;
  for (std::byte b : p) {
    s += d[std::to_integer<unsigned>(b) >> 4];
    s += d[std::to_integer<unsigned>(b) & 15];
  }
  return s;
}

bool printable(std::span<const std::byte> p) {
  for (std::byte b : p) {
    const auto c = std::to_integer<unsigned>(b);
    if (c < 0x20 || c > 0x7E) return false;
  }
  return true;
}

void print_json_line(const nlohmann::json& j) {
  std::printf("%s\n", j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace).c_str());
  std::fflush(stdout);
}

struct PeerSeen {
  std::string via;
  std::uint64_t frames = 0, heartbeats = 0;
  std::uint32_t boot = 0;
  double last_s = 0;
};

nlohmann::json modbus_json(const sn::ModbusCounters& c) {
  return {{"frames_rx", c.frames_rx},       {"frames_tx", c.frames_tx},
          {"crc_errors", c.crc_errors},     {"resyncs", c.resyncs},
          {"exceptions", c.exceptions},     {"other_unit", c.other_unit},
          {"timeouts", c.timeouts},         {"bad_responses", c.bad_responses},
          {"disconnects", c.disconnects},   {"reconnects", c.reconnects},
          {"refused_down", c.refused_down}, {"dropped", c.dropped}};
}

/// modbus_slave: serve the register map until --duration / SIGINT (writes are kept in memory
/// and, with --monitor, printed); modbus_master with `bus modbus`: one transaction, printed as
/// one JSON line.
int run_modbus(const BusSpec& spec, const BusAction& act) {
  boost::asio::io_context io;
  if (spec.role == "modbus_master") {
    if (act.kind != BusAction::Kind::modbus)
      throw UsageError("a modbus_master config runs with `argonaut bus modbus` (one request)");
    sn::ModbusRtuMaster master(io, spec.modbus);
    master.start();
    bool done = false;
    std::error_code result;
    std::vector<std::uint16_t> regs;
    auto cb = [&](std::error_code ec, std::span<const std::uint16_t> r) {
      result = ec;
      regs.assign(r.begin(), r.end());
      done = true;
    };
    std::error_code ec;
    using Op = BusAction::Op;
    if (act.op == Op::read_holding)
      ec = master.read_holding(act.unit, act.address, act.quantity, cb);
    else if (act.op == Op::read_input)
      ec = master.read_input(act.unit, act.address, act.quantity, cb);
    else if (act.values.size() == 1)
      ec = master.write_single(act.unit, act.address, act.values[0], cb);
    else
      ec = master.write_multiple(act.unit, act.address, act.values, cb);
    if (ec) throw InputError("modbus: " + ec.message());
    while (!done) io.run_for(std::chrono::milliseconds(5));
    master.stop();
    if (result)
      throw InputError("modbus: unit " + std::to_string(act.unit) + ": " + result.message());
    nlohmann::json j = {{"unit", act.unit}, {"address", act.address}};
    if (act.op == Op::write)
      j["written"] = act.values;
    else
      j["registers"] = regs;
    print_json_line(j);
    return kOk;
  }
  if (act.kind != BusAction::Kind::run)
    throw UsageError("a modbus_slave config runs with `argonaut bus -c` only");
  sn::RegisterBank bank(spec.holding.size(), spec.input.size());
  std::copy(spec.holding.begin(), spec.holding.end(), bank.holding().begin());
  std::copy(spec.input.begin(), spec.input.end(), bank.input().begin());
  bank.on_write = [&](std::uint16_t address, std::uint16_t count) {
    if (!act.monitor) return;
    std::vector<std::uint16_t> v(bank.holding().begin() + address,
                                 bank.holding().begin() + address + count);
    if (act.json)
      print_json_line({{"time", wall_time_s()}, {"write", address}, {"values", v}});
    else
      std::printf("write holding %u: %s\n", address, nlohmann::json(v).dump().c_str());
    std::fflush(stdout);
  };
  sn::ModbusRtuSlave slave(io, spec.modbus, bank);
  slave.start();
  boost::asio::signal_set signals(io, SIGINT, SIGTERM);
  signals.async_wait([&](const boost::system::error_code&, int) { io.stop(); });
  const auto t0 = std::chrono::steady_clock::now();
  auto next = t0 + std::chrono::seconds(1);
  while (!io.stopped()) {
    io.run_for(std::chrono::milliseconds(50));
    const auto now = std::chrono::steady_clock::now();
    if (act.duration_s > 0 && now - t0 > std::chrono::duration<double>(act.duration_s)) break;
    if (act.monitor && now >= next) {
      next += std::chrono::seconds(1);
      nlohmann::json j = {{"time", wall_time_s()},
                          {"state", slave.state() == sn::LinkState::up ? "up" : "down"},
                          {"modbus_slave", modbus_json(slave.counters())}};
      if (slave.state() != sn::LinkState::up) j["reason"] = slave.reopen_error().message();
      if (act.json)
        print_json_line(j);
      else
        std::printf("counters: %s\n", j.dump().c_str());
      std::fflush(stdout);
    }
  }
  slave.stop();
  return kOk;
}

int run(const BusSpec& spec, const BusAction& act) {
  if (spec.role.rfind("modbus_", 0) == 0) return run_modbus(spec, act);
  using K = BusAction::Kind;
  const bool monitor = act.monitor;
  boost::asio::io_context io;
  std::vector<std::unique_ptr<sn::StreamLink>> streams;  // byte media (started and stopped)
  std::vector<std::unique_ptr<sn::Rs485Link>> rs485;
  std::vector<std::unique_ptr<sn::CanMedia>> can_media;
  std::vector<std::unique_ptr<sn::CanLink>> can_links;
  std::vector<sn::Link*> links;  // what the node or hub attaches, in config order
  std::unique_ptr<sn::Node> node;
  std::unique_ptr<sn::Hub> hub;
  std::unique_ptr<sn::TelemetryServer> telemetry;
  std::unique_ptr<sn::LineSim> bridge;
  std::map<std::string, PeerSeen> peers;
  long long echoed = 0;
  for (std::size_t i = 0; i < spec.links.size(); ++i) {
    const LinkSpec& ls = spec.links[i];
    const std::string name = "link" + std::to_string(i);
    if (!ls.can.empty()) {
      try {
        can_media.push_back(std::make_unique<sn::SocketCanMedia>(io, ls.can));
      } catch (const std::exception& e) {
        throw InputError(name + ": " + e.what());
      }
      sn::CanLink::Config cc;
      cc.node = spec.address.leaf();
      can_links.push_back(std::make_unique<sn::CanLink>(io, name, *can_media.back(), cc));
      links.push_back(can_links.back().get());
      continue;
    }
    streams.push_back(
        std::make_unique<sn::StreamLink>(io, ls.rs485_poll ? name + "-line" : name, ls.serial));
    if (ls.rs485_poll) {
      rs485.push_back(std::make_unique<sn::Rs485Link>(io, name, *streams.back(), *ls.rs485_poll));
      links.push_back(rs485.back().get());
    } else {
      links.push_back(streams.back().get());
    }
  }
  auto filtered = [&](std::uint16_t subject, sn::Address src) {
    return (act.subject && *act.subject != subject) || (act.source && !(*act.source == src));
  };
  if (spec.role == "node") {
    sn::NodeConfig nc;
    nc.address = spec.address;
    node = std::make_unique<sn::Node>(io, nc);
    for (auto& l : links) node->add_link(*l);
    if (spec.telemetry_port && act.kind == K::run) {
      sn::TelemetryOptions to;
      to.token = spec.telemetry_token;
      telemetry =
          std::make_unique<sn::TelemetryServer>(io, spec.telemetry_bind, *spec.telemetry_port, to);
      telemetry->attach(*node);
      if (!act.json)
        std::printf("telemetry on %s:%u%s\n", spec.telemetry_bind.c_str(), telemetry->port(),
                    spec.telemetry_token.empty() ? "" : " (token required)");
    }
    node->on_frame([&](sn::Link& l, const sn::FrameView& f) {
      if (f.header.src == node->address()) return;
      PeerSeen& p = peers[f.header.src.to_string()];
      p.via = l.name();
      ++p.frames;
      if (f.header.kind == sn::Kind::heartbeat) ++p.heartbeats;
      if (f.header.boot) p.boot = f.header.boot & 0x7FFFFFFFu;
      p.last_s = wall_time_s();
      if (!monitor || filtered(f.header.subject, f.header.src)) return;
      if (act.json)
        print_json_line({{"time", wall_time_s()},
                         {"link", l.name()},
                         {"kind", static_cast<unsigned>(f.header.kind)},
                         {"source", f.header.src.to_string()},
                         {"destination", f.header.dst.to_string()},
                         {"subject", f.header.subject},
                         {"seq", f.header.seq},
                         {"age_us", f.header.age_us},
                         {"flags", f.header.flags},
                         {"bytes", f.payload.size()}});
      else
        std::printf("%s kind %u %s -> %s subject %u seq %u age %u us %zu bytes\n", l.name().c_str(),
                    static_cast<unsigned>(f.header.kind), f.header.src.to_string().c_str(),
                    f.header.dst.to_string().c_str(), f.header.subject, f.header.seq,
                    f.header.age_us, f.payload.size());
    });
    if (act.kind == K::echo)
      node->subscribe_all([&](const sn::Delivery& d, std::span<const std::byte> p) {
        if (act.subject && *act.subject != d.subject) return;
        ++echoed;
        const std::string hex = hex_of(p);
        if (act.json) {
          nlohmann::json j = {{"time", wall_time_s()},
                              {"source", d.src.to_string()},
                              {"subject", d.subject},
                              {"seq", d.seq},
                              {"age_us", d.age.count()},
                              {"stale", d.stale},
                              {"link", d.via ? d.via->name() : ""},
                              {"payload_hex", hex}};
          if (printable(p))
            j["payload_text"] = std::string(reinterpret_cast<const char*>(p.data()), p.size());
          print_json_line(j);
        } else {
          std::printf("%s subject %u seq %u: %s\n", d.src.to_string().c_str(), d.subject, d.seq,
                      printable(p)
                          ? std::string(reinterpret_cast<const char*>(p.data()), p.size()).c_str()
                          : ("hex " + hex).c_str());
          std::fflush(stdout);
        }
      });
    if (act.kind == K::run) {
      node->on_peer([&](sn::Address a, bool alive) {
        if (act.json)
          print_json_line({{"time", wall_time_s()}, {"peer", a.to_string()}, {"alive", alive}});
        else
          std::printf("peer %s %s\n", a.to_string().c_str(), alive ? "alive" : "DEAD");
      });
      node->on_delivery_failed([&](const sn::DeliveryFailure& f) {
        if (act.json)
          print_json_line({{"time", wall_time_s()},
                           {"delivery_failed", f.dst.to_string()},
                           {"subject", f.subject},
                           {"seq", f.seq}});
        else
          std::printf("delivery failed to %s subject %u seq %u\n", f.dst.to_string().c_str(),
                      f.subject, f.seq);
      });
      node->on_link_state([&](sn::Link& l, sn::LinkState st) {
        if (!monitor) return;
        if (act.json)
          print_json_line({{"time", wall_time_s()},
                           {"link", l.name()},
                           {"state", st == sn::LinkState::up ? "up" : "down"},
                           {"reason", down_reason(l)}});
        else
          std::printf("%s %s%s%s\n", l.name().c_str(), st == sn::LinkState::up ? "up" : "DOWN",
                      st == sn::LinkState::up ? "" : ": ", down_reason(l).c_str());
      });
    }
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
  for (auto& l : streams) l->start();
  for (auto& l : rs485) l->start();
  auto stop_all = [&] {
    if (node) node->stop();
    for (auto& l : rs485) l->stop();
    for (auto& l : streams) l->stop();
    io.run_for(std::chrono::milliseconds(10));
  };
  auto any_up = [&] {
    for (auto& l : links)
      if (l->state() == sn::LinkState::up) return true;
    return false;
  };
  auto reasons = [&] {
    std::string r;
    for (auto& l : links)
      if (l->state() != sn::LinkState::up)
        r += (r.empty() ? "" : "; ") + l->name() + ": " + down_reason(*l);
    return r;
  };
  if (act.kind == K::send) {
    const auto deadline =
        std::chrono::steady_clock::now() + std::chrono::duration<double>(act.wait_s);
    while (!any_up() && std::chrono::steady_clock::now() < deadline)
      io.run_for(std::chrono::milliseconds(10));
    if (!any_up()) {
      const std::string r = reasons();
      stop_all();
      throw InputError("send: no link came up within " + std::to_string(act.wait_s) + " s (" + r +
                       ")");
    }
    // A fresh node announces its boot id on every frame: receivers that heard an earlier
    // `bus send` from this address start its sequence window again (restart detection).
    std::vector<std::byte> payload = act.payload;
    if (act.estop) {
      motion::EStopMsg m;
      m.action = *act.estop;
      m.reason = motion::EStopReason::operator_request;
      m.source = node->address().value;
      std::array<std::byte, motion::kEStopWireSize> b{};
      const std::size_t n = motion::encode(m, b);
      payload.assign(b.begin(), b.begin() + static_cast<std::ptrdiff_t>(n));
    }
    sn::PublishOptions po;
    if (act.to) po.dst = *act.to;
    po.reliable = act.reliable;
    std::error_code ec;
    for (int attempt = 0; attempt < 100; ++attempt) {
      ec = node->publish(*act.subject, payload, po);
      if (ec != sn::errc::would_block) break;
      io.run_for(std::chrono::milliseconds(10));
    }
    if (ec) {
      stop_all();
      throw InputError("send: " + ec.message());
    }
    bool failed = false;
    node->on_delivery_failed([&](const sn::DeliveryFailure&) { failed = true; });
    const auto ack_deadline = std::chrono::steady_clock::now() + std::chrono::seconds(2);
    while (node->pending() > 0 && !failed && std::chrono::steady_clock::now() < ack_deadline)
      io.run_for(std::chrono::milliseconds(5));
    io.run_for(std::chrono::milliseconds(50));  // let the queued bytes leave
    const bool acked = act.reliable && node->pending() == 0 && !failed;
    stop_all();
    if (act.reliable && !acked)
      throw InputError("send: " + act.to->to_string() + " did not acknowledge subject " +
                       std::to_string(*act.subject));
    if (act.json)
      print_json_line({{"sent", true},
                       {"subject", *act.subject},
                       {"bytes", payload.size()},
                       {"reliable", act.reliable},
                       {"acked", acked},
                       {"source", node->address().to_string()}});
    else
      std::printf(
          "sent %s subject %u (%zu bytes) from %s%s\n",
          act.estop ? (*act.estop == motion::EStopAction::engage ? "e-stop" : "reset") : "message",
          *act.subject, payload.size(), node->address().to_string().c_str(),
          acked ? ", acknowledged" : "");
    return kOk;
  }
  boost::asio::signal_set signals(io, SIGINT, SIGTERM);
  signals.async_wait([&](const boost::system::error_code&, int) { io.stop(); });
  const auto t0 = std::chrono::steady_clock::now();
  auto next = t0 + std::chrono::seconds(1);
  auto u = [](std::uint64_t v) { return static_cast<unsigned long long>(v); };
  const double duration_s = act.kind == K::nodes ? act.wait_s : act.duration_s;
  bool announced_ready = false;
  while (!io.stopped()) {
    io.run_for(std::chrono::milliseconds(50));
    const auto now = std::chrono::steady_clock::now();
    // Once every link is up, echo says so on stderr (once): scripts that start a sender after
    // an echo wait for this line instead of sleeping.
    if (act.kind == K::echo && !announced_ready &&
        std::all_of(links.begin(), links.end(),
                    [](const auto& l) { return l->state() == sn::LinkState::up; })) {
      announced_ready = true;
      std::fprintf(stderr, "argonaut bus echo: ready (%zu link(s) up)\n", links.size());
      std::fflush(stderr);
    }
    if (duration_s > 0 && now - t0 > std::chrono::duration<double>(duration_s)) break;
    if (act.kind == K::echo && act.count > 0 && echoed >= act.count) break;
    if (monitor && now >= next) {
      next += std::chrono::seconds(1);
      if (act.json) {
        nlohmann::json j = {{"time", wall_time_s()}, {"links", nlohmann::json::array()}};
        for (auto& l : links) j["links"].push_back(link_json(*l));
        if (node) j["node"] = node_json(*node);
        if (hub) {
          const auto& c = hub->counters();
          j["hub"] = {{"address", hub->address().to_string()},
                      {"forwarded", c.forwarded},
                      {"broadcast", c.broadcast},
                      {"local", c.local},
                      {"cut", c.cut},
                      {"broadcast_dropped", c.broadcast_dropped},
                      {"notices_lost", c.notices_lost},
                      {"hop_limit", c.hop_limit},
                      {"bad_frames", c.bad_frames}};
        }
        if (telemetry) {
          const auto c = telemetry->counters();
          j["telemetry"] = {{"clients", telemetry->clients()}, {"accepted", c.accepted},
                            {"rejected", c.rejected},          {"disconnects", c.disconnects},
                            {"forwarded", c.forwarded},        {"dropped", c.dropped},
                            {"bad_requests", c.bad_requests},  {"garbage_frames", c.garbage_frames},
                            {"too_large", c.too_large},        {"auth_failed", c.auth_failed}};
        }
        if (bridge) {
          const auto& c = bridge->counters();
          j["bridge"] = {{"frames", c.frames},
                         {"dropped", c.dropped},
                         {"corrupted", c.corrupted},
                         {"bit_errors", c.bit_errors}};
        }
        print_json_line(j);
        continue;
      }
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
            "dropped %llu bad_requests %llu garbage %llu too_large %llu auth_failed %llu\n",
            telemetry->clients(), u(c.accepted), u(c.rejected), u(c.disconnects), u(c.forwarded),
            u(c.dropped), u(c.bad_requests), u(c.garbage_frames), u(c.too_large), u(c.auth_failed));
      }
      if (bridge) {
        const auto& c = bridge->counters();
        std::printf("  bridge frames %llu dropped %llu corrupted %llu bit errors %llu\n",
                    u(c.frames), u(c.dropped), u(c.corrupted), u(c.bit_errors));
      }
      std::fflush(stdout);
    }
  }
  if (act.kind == K::nodes) {
    nlohmann::json j = {{"self", node_json(*node)},
                        {"links", nlohmann::json::array()},
                        {"peers", nlohmann::json::array()}};
    for (auto& l : links) j["links"].push_back(link_json(*l));
    const double now_s = wall_time_s();
    for (const auto& [addr, p] : peers) {
      const auto a = sn::Address::parse(addr);
      j["peers"].push_back({{"address", addr},
                            {"alive", a && node->peer_alive(*a)},
                            {"via", p.via},
                            {"boot_id", p.boot},
                            {"frames", p.frames},
                            {"heartbeats", p.heartbeats},
                            {"last_heard_s_ago", now_s - p.last_s}});
    }
    if (act.json) {
      print_json_line(j);
    } else {
      std::printf("self %s boot %u\n", node->address().to_string().c_str(), node->boot_id());
      for (auto& l : links)
        std::printf("link %s %s%s%s\n", l->name().c_str(),
                    l->state() == sn::LinkState::up ? "up" : "DOWN",
                    l->state() == sn::LinkState::up ? "" : ": ", down_reason(*l).c_str());
      for (const auto& p : j["peers"])
        std::printf("peer %s %s via %s frames %llu heartbeats %llu last heard %.2f s ago\n",
                    p["address"].get<std::string>().c_str(),
                    p["alive"].get<bool>() ? "alive" : "DEAD", p["via"].get<std::string>().c_str(),
                    u(p["frames"].get<std::uint64_t>()), u(p["heartbeats"].get<std::uint64_t>()),
                    p["last_heard_s_ago"].get<double>());
      if (peers.empty()) std::printf("no peers heard in %.1f s\n", act.wait_s);
    }
  }
  stop_all();
  return kOk;
}

std::uint16_t parse_subject(const std::string& s) {
  std::size_t used = 0;
  unsigned long v = 0;
  try {
    v = std::stoul(s, &used, 0);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != s.size() || s.empty() || s[0] == '-' || v > 0xFFFF)
    throw UsageError("--subject: '" + s + "' is not 0..65535 (decimal or 0x hex)");
  return static_cast<std::uint16_t>(v);
}

sn::Address parse_address(const std::string& opt, const std::string& s) {
  const auto a = sn::Address::parse(s);
  if (!a || a->is_broadcast())
    throw UsageError(opt + ": '" + s + "' is not an address (\"root\", \"2\", \"1.3\")");
  return *a;
}

std::vector<std::byte> parse_hex(const std::string& s) {
  if (s.size() % 2 != 0 || s.find_first_not_of("0123456789abcdefABCDEF") != std::string::npos)
    throw UsageError("--hex: '" + s + "' is not an even number of hex digits");
  std::vector<std::byte> out;
  for (std::size_t i = 0; i < s.size(); i += 2)
    out.push_back(static_cast<std::byte>(std::stoul(s.substr(i, 2), nullptr, 16)));
  return out;
}

const char* kSendHelp =
    "Publish one message from the shell through a node of the config (its links; a fresh boot\n"
    "id, so receivers that heard an earlier send from the same address take it as new).\n"
    "  argonaut bus send -c node.json --subject 0x0100 --payload hello\n"
    "  argonaut bus send -c node.json --subject 7 --hex 0a0b0c --to 3 --reliable\n"
    "  argonaut bus send -c node.json --estop     (the robot runtime's e-stop; --reset undoes)\n"
    "Exit 0 sent (and, with --reliable, acknowledged), 1 no link came up / not acknowledged,\n"
    "2 bad options or config.";
const char* kEchoHelp =
    "Print what arrives (every subject, or one), as text or JSON lines with --json:\n"
    "  {\"time\", \"source\", \"subject\", \"seq\", \"age_us\", \"stale\", \"link\", "
    "\"payload_hex\", \"payload_text\" (printable only)}\n"
    "  argonaut bus echo -c node.json --subject 0x0100 --json --count 1";
const char* kNodesHelp =
    "List who is alive (heard within --wait seconds: heartbeats and data), with the link each\n"
    "was heard on, its boot id and counters, and this node's links (state, reason when down).\n"
    "  argonaut bus nodes -c node.json --wait 1 --json";

const Registrar reg{Command{
    "bus", 50, [](CLI::App& app, int& exit_code) {
      auto* cmd = app.add_subcommand("bus", "Run a sensornet node, hub or bridge");
      cmd->footer(kHelp);
      auto config = std::make_shared<std::string>();
      auto act = std::make_shared<BusAction>();
      auto subject = std::make_shared<std::string>();
      auto source = std::make_shared<std::string>();
      cmd->add_option("-c,--config", *config, "JSON config file");
      cmd->add_flag("--monitor", act->monitor, "print traffic and counters every second");
      cmd->add_flag("--json", act->json, "--monitor: JSON lines");
      cmd->add_option("--subject", *subject, "--monitor: only this subject");
      cmd->add_option("--source", *source, "--monitor: only frames from this address");
      cmd->add_option("--duration", act->duration_s,
                      "stop after this many seconds (0 = run until SIGINT)")
          ->check(finite_range(0, kMaxDurationS, "s"));
      cmd->require_subcommand(0, 1);

      auto* send = cmd->add_subcommand("send", "Publish one message");
      send->footer(kSendHelp);
      auto s_config = std::make_shared<std::string>();
      auto s_subject = std::make_shared<std::string>();
      auto s_text = std::make_shared<std::string>();
      auto s_hex = std::make_shared<std::string>();
      auto s_to = std::make_shared<std::string>();
      auto s_estop = std::make_shared<bool>(false);
      auto s_reset = std::make_shared<bool>(false);
      auto s_reliable = std::make_shared<bool>(false);
      auto s_json = std::make_shared<bool>(false);
      auto s_wait = std::make_shared<double>(3);
      send->add_option("-c,--config", *s_config, "JSON config file (a node)")->required();
      send->add_option("--subject", *s_subject, "subject 0..65535 (decimal or 0x hex)");
      auto* o_text = send->add_option("--payload", *s_text, "payload text");
      auto* o_hex = send->add_option("--hex", *s_hex, "payload as hex digits");
      auto* o_estop = send->add_flag("--estop", *s_estop, "the robot runtime's e-stop");
      auto* o_reset = send->add_flag("--reset", *s_reset, "the robot runtime's e-stop reset");
      o_text->excludes(o_hex)->excludes(o_estop)->excludes(o_reset);
      o_hex->excludes(o_estop)->excludes(o_reset);
      o_estop->excludes(o_reset);
      send->add_option("--to", *s_to, "unicast destination address (default broadcast)");
      send->add_flag("--reliable", *s_reliable, "acknowledged delivery (needs --to)");
      send->add_flag("--json", *s_json, "print the result as one JSON line");
      send->add_option("--wait", *s_wait, "seconds to wait for a link to come up")
          ->check(finite_range(0, 600, "s"));

      auto* echo = cmd->add_subcommand("echo", "Print what arrives on the bus");
      echo->footer(kEchoHelp);
      auto e_config = std::make_shared<std::string>();
      auto e_subject = std::make_shared<std::string>();
      auto e_json = std::make_shared<bool>(false);
      auto e_count = std::make_shared<long long>(0);
      auto e_duration = std::make_shared<double>(0);
      echo->add_option("-c,--config", *e_config, "JSON config file (a node)")->required();
      echo->add_option("--subject", *e_subject, "only this subject");
      echo->add_flag("--json", *e_json, "JSON lines");
      echo->add_option("--count", *e_count, "stop after this many messages (0: run on)")
          ->check(CLI::Range(0LL, 1'000'000'000LL));
      echo->add_option("--duration", *e_duration, "stop after this many seconds (0: run on)")
          ->check(finite_range(0, kMaxDurationS, "s"));

      auto* nodes = cmd->add_subcommand("nodes", "List the nodes heard on the bus");
      nodes->footer(kNodesHelp);
      auto n_config = std::make_shared<std::string>();
      auto n_json = std::make_shared<bool>(false);
      auto n_wait = std::make_shared<double>(1.5);
      nodes->add_option("-c,--config", *n_config, "JSON config file (a node)")->required();
      nodes->add_flag("--json", *n_json, "one JSON object");
      nodes->add_option("--wait", *n_wait, "seconds to listen (heartbeats every 0.1 s)")
          ->check(finite_range(0.2, 600, "s"));

      auto* mb = cmd->add_subcommand("modbus", "One Modbus RTU request (a modbus_master config)");
      mb->footer(
          "Read or write a slave's registers through the port of a modbus_master config:\n"
          "  {\"role\": \"modbus_master\", \"path\": \"/dev/ttyUSB0\", \"baud\": 9600}\n"
          "  argonaut bus modbus -c master.json --unit 1 --read-holding 0 --count 4\n"
          "  argonaut bus modbus -c master.json --unit 1 --write 10=7,8,9\n"
          "Prints one JSON line ({\"unit\", \"address\", \"registers\"} or \"written\"). "
          "Exit 1 on a\ntimeout, an exception reply or a bad reply; 2 on bad options.");
      auto m_config = std::make_shared<std::string>();
      auto m_unit = std::make_shared<int>(1);
      auto m_rh = std::make_shared<int>(-1);
      auto m_ri = std::make_shared<int>(-1);
      auto m_count = std::make_shared<int>(1);
      auto m_write = std::make_shared<std::string>();
      mb->add_option("-c,--config", *m_config, "JSON config file (a modbus_master)")->required();
      mb->add_option("--unit", *m_unit, "slave unit id")->check(CLI::Range(1, 247));
      auto* o_rh = mb->add_option("--read-holding", *m_rh, "read holding registers from")
                       ->check(CLI::Range(0, 65535));
      auto* o_ri = mb->add_option("--read-input", *m_ri, "read input registers from")
                       ->check(CLI::Range(0, 65535));
      auto* o_w = mb->add_option("--write", *m_write, "ADDRESS=V[,V...]: write holding registers");
      o_rh->excludes(o_ri)->excludes(o_w);
      o_ri->excludes(o_w);
      mb->add_option("--count", *m_count, "registers to read")->check(CLI::Range(1, 125));

      // A config that is not valid is a usage error (exit 2, the key's path in the
      // message); an unreadable config or a failure of the line is exit 1.
      cmd->callback([=, &exit_code] {
        exit_code = run_guarded("bus", [&] {
          BusAction a = *act;
          std::string file = *config;
          if (send->parsed()) {
            file = *s_config;
            a.kind = BusAction::Kind::send;
            a.json = *s_json;
            a.wait_s = *s_wait;
            a.reliable = *s_reliable;
            if (*s_estop || *s_reset) {
              if (!s_subject->empty())
                throw UsageError(
                    "--estop/--reset use the robot's e-stop subject: no "
                    "--subject");
              a.estop = *s_estop ? motion::EStopAction::engage : motion::EStopAction::reset;
              a.subject = kSubjectEStop;
            } else {
              if (s_subject->empty())
                throw UsageError("send: --subject is required (or --estop / --reset)");
              if (o_text->count() == 0 && o_hex->count() == 0)
                throw UsageError("send: give --payload TEXT or --hex HEX");
              a.subject = parse_subject(*s_subject);
              if (o_hex->count())
                a.payload = parse_hex(*s_hex);
              else
                for (char c : *s_text) a.payload.push_back(static_cast<std::byte>(c));
            }
            if (a.payload.size() > sn::kMaxPayloadBytes)
              throw UsageError("send: the payload is " + std::to_string(a.payload.size()) +
                               " bytes, more than " + std::to_string(sn::kMaxPayloadBytes));
            if (!s_to->empty()) a.to = parse_address("--to", *s_to);
            if (a.reliable && !a.to)
              throw UsageError("send: --reliable needs --to ADDRESS (acks are unicast)");
          } else if (echo->parsed()) {
            file = *e_config;
            a.kind = BusAction::Kind::echo;
            a.json = *e_json;
            a.count = *e_count;
            a.duration_s = *e_duration;
            if (!e_subject->empty()) a.subject = parse_subject(*e_subject);
          } else if (mb->parsed()) {
            file = *m_config;
            a.kind = BusAction::Kind::modbus;
            a.unit = static_cast<std::uint8_t>(*m_unit);
            a.quantity = static_cast<std::uint16_t>(*m_count);
            if (o_rh->count()) {
              a.op = BusAction::Op::read_holding;
              a.address = static_cast<std::uint16_t>(*m_rh);
            } else if (o_ri->count()) {
              a.op = BusAction::Op::read_input;
              a.address = static_cast<std::uint16_t>(*m_ri);
            } else if (o_w->count()) {
              a.op = BusAction::Op::write;
              const auto eq = m_write->find('=');
              auto num = [&](const std::string& t) -> std::uint16_t {
                std::size_t used = 0;
                unsigned long v = 0;
                try {
                  v = std::stoul(t, &used, 0);
                } catch (const std::exception&) {
                  used = 0;
                }
                if (t.empty() || used != t.size() || t[0] == '-' || v > 0xFFFF)
                  throw UsageError("--write: '" + t + "' is not 0..65535");
                return static_cast<std::uint16_t>(v);
              };
              if (eq == std::string::npos)
                throw UsageError("--write: expected ADDRESS=V[,V...], got '" + *m_write + "'");
              a.address = num(m_write->substr(0, eq));
              std::string rest = m_write->substr(eq + 1) + ",";
              for (std::size_t p = 0, q; (q = rest.find(',', p)) != std::string::npos; p = q + 1)
                a.values.push_back(num(rest.substr(p, q - p)));
              if (a.values.size() > 123)
                throw UsageError("--write: at most 123 registers in one request");
              if (a.address + a.values.size() > 65536)
                throw UsageError("--write: the registers run past 65535");
            } else {
              throw UsageError("modbus: give --read-holding, --read-input or --write");
            }
          } else if (nodes->parsed()) {
            file = *n_config;
            a.kind = BusAction::Kind::nodes;
            a.json = *n_json;
            a.wait_s = *n_wait;
          } else {
            if (file.empty()) throw UsageError("--config is required");
            if (!subject->empty()) a.subject = parse_subject(*subject);
            if (!source->empty()) a.source = parse_address("--source", *source);
            if ((a.json || a.subject || a.source) && !a.monitor)
              throw UsageError("--json, --subject and --source go with --monitor");
          }
          const BusSpec spec = parse_bus_config(read_config(file), file);
          const bool mbs = spec.role.rfind("modbus_", 0) == 0;
          if ((a.kind == BusAction::Kind::modbus) != (spec.role == "modbus_master") ||
              (spec.role == "modbus_slave" && a.kind != BusAction::Kind::run))
            throw UsageError(
                "`bus modbus` goes with a modbus_master config, a "
                "modbus_slave config with `bus -c` (got a " +
                spec.role + ")");
          if (a.kind != BusAction::Kind::run && !mbs && spec.role != "node")
            throw UsageError(
                "bus send, echo and nodes need a node config (\"role\": "
                "\"node\"), not a " +
                spec.role);
          return reading_input([&] { return run(spec, a); });
        });
      });
    }}};
}  // namespace
}  // namespace argonaut::tools
