#include "dds_config.hpp"

#include <cctype>

namespace argonaut::fleet {
namespace {

/// A ROS 2 name token (a frame id or a namespace part): [A-Za-z_][A-Za-z0-9_]*.
bool ros_token(const std::string& t) {
  if (t.empty() || std::isdigit(static_cast<unsigned char>(t[0]))) return false;
  for (const char ch : t)
    if (!std::isalnum(static_cast<unsigned char>(ch)) && ch != '_') return false;
  return true;
}

std::string frame_id(tools::StrictObject& o, const char* key, const std::string& def) {
  if (!o.has(key)) {
    (void)o.get(key);
    return def;
  }
  const std::string s = o.string(key, false, 64);
  if (!ros_token(s))
    o.fail_at(o.at(key),
              "must be a ROS 2 frame id (letters, digits and '_', not starting "
              "with a digit)");
  return s;
}

}  // namespace

std::string normalise_ros_namespace(const std::string& ns, std::string& why) {
  why.clear();
  std::string out;
  std::size_t i = 0;
  while (i < ns.size()) {
    if (ns[i] == '/') {
      if (i > 0 && ns[i - 1] == '/') {
        why = "must not contain \"//\"";
        return {};
      }
      ++i;
      continue;
    }
    const std::size_t j = ns.find('/', i);
    const std::string part = ns.substr(i, j == std::string::npos ? std::string::npos : j - i);
    if (!ros_token(part)) {
      why =
          "must be a ROS 2 namespace (\"/robot1\": parts of letters, digits and '_', not "
          "starting with a digit)";
      return {};
    }
    out += "/" + part;
    i = j == std::string::npos ? ns.size() : j;
  }
  return out;
}

DdsConfig parse_dds_config(tools::StrictObject& o) {
  DdsConfig c;
  c.domain_id = static_cast<int>(o.integer("domain_id", c.domain_id, 0, 232));
  std::string why;
  c.topic_namespace = normalise_ros_namespace(o.string("namespace", false, 128), why);
  if (!why.empty()) o.fail_at(o.at("namespace"), why);
  const std::string mode = o.string("cmd_vel", false, 16);
  if (mode.empty() || mode == "off")
    c.cmd_vel = CmdVelMode::off;
  else if (mode == "publish")
    c.cmd_vel = CmdVelMode::publish;
  else if (mode == "subscribe")
    c.cmd_vel = CmdVelMode::subscribe;
  else
    o.fail_at(o.at("cmd_vel"), "must be \"off\", \"publish\" or \"subscribe\"");
  c.cyclone_config = o.string("cyclone_config", false, 1 << 16);
  c.history_depth = static_cast<int>(o.integer("history_depth", c.history_depth, 1, 10000));
  const auto& peers = o.array("peers");
  if (peers.size() > 256) o.fail_at(o.at("peers"), "must list at most 256 namespaces");
  for (std::size_t k = 0; k < peers.size(); ++k) {
    const std::string key = o.at("peers") + "[" + std::to_string(k) + "]";
    if (!peers[k].is_string() || peers[k].get<std::string>().size() > 128)
      o.fail_at(key, "must be a namespace string of at most 128 bytes");
    const std::string ns = normalise_ros_namespace(peers[k].get<std::string>(), why);
    if (!why.empty()) o.fail_at(key, why);
    c.peers.push_back(ns);
  }
  c.odom_frame = frame_id(o, "odom_frame", c.odom_frame);
  c.base_frame = frame_id(o, "base_frame", c.base_frame);
  return c;
}

}  // namespace argonaut::fleet
