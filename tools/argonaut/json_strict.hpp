// A JSON object read strictly, for small config files (`argonaut bus -c`): every key read is
// marked and done() refuses the rest; each error names the key's path ("links[1].baud") and the
// expected type or range. robot_config.cpp has the same reader for robot.json (a candidate to
// share this header).
#pragma once

#include <cmath>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <set>
#include <stdexcept>
#include <string>

namespace argonaut::tools {

/// A bad config value: the message is "<file>: <key path>: <reason>". Exit 2.
class ConfigError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

class StrictObject {
 public:
  using json = nlohmann::json;
  StrictObject(const json& j, std::string path, const std::string& file)
      : j_(j), path_(std::move(path)), file_(file) {
    if (!j_.is_object()) fail("must be an object");
  }
  [[noreturn]] void fail(const std::string& why) const { fail_at(path_, why); }
  [[noreturn]] void fail_at(const std::string& path, const std::string& why) const {
    throw ConfigError(file_ + ": " + (path.empty() ? std::string("(top level)") : path) + ": " +
                      why);
  }
  [[nodiscard]] std::string at(const std::string& key) const {
    return path_.empty() ? key : path_ + "." + key;
  }
  const json* get(const std::string& key) {
    used_.insert(key);
    const auto it = j_.find(key);
    return it == j_.end() ? nullptr : &*it;
  }
  const json& need(const std::string& key) {
    const json* v = get(key);
    if (!v) fail_at(at(key), "is required");
    return *v;
  }
  [[nodiscard]] bool has(const std::string& key) const { return j_.contains(key); }
  /// An integer in [lo, hi]; `def` when absent.
  long long integer(const std::string& key, long long def, long long lo, long long hi) {
    const json* v = get(key);
    if (!v) return def;
    const std::string range = "an integer in " + std::to_string(lo) + ".." + std::to_string(hi);
    if (!v->is_number_integer()) fail_at(at(key), "must be " + range);
    if (v->is_number_unsigned() &&
        v->get<unsigned long long>() > static_cast<unsigned long long>(hi))
      fail_at(at(key), "must be " + range + " (got " + v->dump() + ")");
    const auto x = v->get<long long>();
    if (x < lo || x > hi) fail_at(at(key), "must be " + range + " (got " + v->dump() + ")");
    return x;
  }
  double number(const std::string& key, double def, double lo, double hi) {
    const json* v = get(key);
    if (!v) return def;
    auto text = [](double d) {
      std::string s = std::to_string(d);
      while (s.size() > 1 && s.back() == '0') s.pop_back();
      if (!s.empty() && s.back() == '.') s.pop_back();
      return s;
    };
    const std::string range = "a number in [" + text(lo) + ", " + text(hi) + "]";
    if (!v->is_number()) fail_at(at(key), "must be " + range);
    const double x = v->get<double>();
    if (!std::isfinite(x) || x < lo || x > hi)
      fail_at(at(key), "must be " + range + " (got " + v->dump() + ")");
    return x;
  }
  std::string string(const std::string& key, bool required, std::size_t max_len = 4096) {
    const json* v = required ? &need(key) : get(key);
    if (!v) return {};
    if (!v->is_string()) fail_at(at(key), "must be a string");
    std::string s = v->get<std::string>();
    if (s.empty()) fail_at(at(key), "must not be empty");
    if (s.size() > max_len)
      fail_at(at(key), "is longer than " + std::to_string(max_len) + " bytes");
    if (s.find('\0') != std::string::npos) fail_at(at(key), "must not contain NUL");
    return s;
  }
  bool boolean(const std::string& key, bool def) {
    const json* v = get(key);
    if (!v) return def;
    if (!v->is_boolean()) fail_at(at(key), "must be true or false");
    return v->get<bool>();
  }
  /// The array at `key` (empty when absent); elements are read by the caller.
  const json& array(const std::string& key) {
    static const json empty = json::array();
    const json* v = get(key);
    if (!v) return empty;
    if (!v->is_array()) fail_at(at(key), "must be a list");
    return *v;
  }
  StrictObject object(const std::string& key) {
    static const json empty = json::object();
    const json* v = get(key);
    return StrictObject(v ? *v : empty, at(key), file_);
  }
  /// Refuses every key not read.
  void done() const {
    for (auto it = j_.begin(); it != j_.end(); ++it)
      if (!used_.count(it.key())) fail_at(at(it.key()), "unknown key");
  }
  [[nodiscard]] const std::string& path() const { return path_; }

 private:
  const json& j_;
  std::string path_;
  const std::string& file_;
  std::set<std::string> used_;
};

}  // namespace argonaut::tools
