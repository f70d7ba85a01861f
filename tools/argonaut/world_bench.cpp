#include "world_bench.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <random>
#include <stdexcept>

namespace argonaut::tools {

namespace {

std::string format(const char* fmt, auto... args) {
  char buf[700];
  std::snprintf(buf, sizeof buf, fmt, args...);
  return buf;
}

// What the scorer keeps per message: its sender, addressee and how it ended.
struct Sent {
  std::size_t from = 0, to = 0;
  std::uint16_t id = 0;
  bool delivered = false, failed = false;
  int received = 0;
};

class Scorer {
 public:
  explicit Scorer(MultiWorld& w) : w_(w) {
    w_.on_link_event = [this](std::size_t i, const phonemes::LinkEvent& e) { event(i, e); };
  }
  /// Robot `from` sends a fresh message to `to`.
  void send(std::size_t from, std::size_t to) {
    const std::string text = format("m%zu", sent_.size());
    Sent s;
    s.from = from;
    s.to = to;
    s.id = w_.link(from).send(w_.config().robots[to].address, text, w_.now_s());
    by_text_[text] = sent_.size();
    sent_.push_back(s);
  }
  [[nodiscard]] bool settled(std::size_t k) const { return sent_[k].delivered || sent_[k].failed; }
  [[nodiscard]] bool all_settled() const {
    for (std::size_t k = 0; k < sent_.size(); ++k)
      if (!settled(k)) return false;
    return true;
  }
  [[nodiscard]] std::size_t count() const { return sent_.size(); }
  std::function<void(const std::string&)> log;

  LinkScore score(double wall_s) const {
    LinkScore s;
    s.sent = static_cast<int>(sent_.size());
    for (const Sent& m : sent_) {
      s.delivered += m.delivered;
      s.failed += m.failed;
      s.unreported += !m.delivered && !m.failed;
      s.received_once += m.received == 1;
      s.received_twice += m.received > 1;
      s.never_received += m.received == 0;
      s.delivered_unheard += m.delivered && m.received == 0;
    }
    s.self_decoded = self_decoded_;
    s.misdelivered = misdelivered_;
    for (std::size_t i = 0; i < w_.size(); ++i) {
      const auto& c = w_.link(i).counters();
      s.transmissions += c.transmissions;
      s.retries += c.retries;
      s.self_heard += c.self_heard;
      s.deferred_busy += c.deferred_busy;
    }
    s.airtime = airtime_stats(w_.utterances());
    s.simulated_s = w_.now_s();
    s.wall_s = wall_s;
    s.render_wall_s = w_.render_wall_s();
    return s;
  }

 private:
  void event(std::size_t i, const phonemes::LinkEvent& e) {
    if (log)
      log(format("t=%.2f s robot %zu: %s '%s' peer %u id %u attempts %d", e.time_s, i,
                 e.kind == phonemes::LinkEventKind::received    ? "received"
                 : e.kind == phonemes::LinkEventKind::delivered ? "delivered"
                 : e.kind == phonemes::LinkEventKind::failed    ? "FAILED"
                                                                : "event",
                 e.text.c_str(), e.peer, e.message_id, e.attempts));
    const auto it = by_text_.find(e.text);
    if (it == by_text_.end()) return;  // (not one of ours: counted nowhere)
    Sent& m = sent_[it->second];
    switch (e.kind) {
      case phonemes::LinkEventKind::received:
        if (i == m.from)
          ++self_decoded_;
        else if (i != m.to)
          ++misdelivered_;
        else
          ++m.received;
        break;
      case phonemes::LinkEventKind::delivered:
        if (i == m.from) m.delivered = true;
        break;
      case phonemes::LinkEventKind::failed:
        if (i == m.from) m.failed = true;
        break;
      default:
        break;
    }
  }
  MultiWorld& w_;
  std::vector<Sent> sent_;
  std::map<std::string, std::size_t> by_text_;
  int self_decoded_ = 0, misdelivered_ = 0;
};

MultiWorldConfig room(double snr_db, double rt60_s, std::uint64_t seed) {
  MultiWorldConfig wc;
  wc.room_x_m = 7;
  wc.room_y_m = 5;
  wc.room_z_m = 3;
  wc.snr_db = snr_db;
  wc.rt60_s = rt60_s;
  wc.seed = seed;
  return wc;
}

}  // namespace

std::string LinkScore::summary() const {
  return format(
      "%d sent: %d delivered, %d failed (reported), %d unreported; addressees received %d "
      "once, %d more than once, %d never; %d taken by their sender from its own speaker, %d by "
      "a robot not addressed; %d acknowledged yet never received; %llu transmissions (%llu "
      "retries), %llu own frames heard back, %llu starts deferred (busy); airtime %.1f s, "
      "%.1f s of it collided (%.1f %%, %d utterances); %.0f s simulated in %.0f s (%.0f s "
      "rendering)",
      sent, delivered, failed, unreported, received_once, received_twice, never_received,
      self_decoded, misdelivered, delivered_unheard, static_cast<unsigned long long>(transmissions),
      static_cast<unsigned long long>(retries), static_cast<unsigned long long>(self_heard),
      static_cast<unsigned long long>(deferred_busy), airtime.busy_s, airtime.collided_s,
      100 * airtime.lost_fraction(), airtime.collided_utterances, simulated_s, wall_s,
      render_wall_s);
}

LinkScore run_pair(const PairConfig& c, const std::function<void(const std::string&)>& log) {
  if (c.messages < 1 || c.messages > 10000)
    throw std::invalid_argument("the pair bench sends 1 to 10000 messages");
  if (!(c.distance_m >= 0.5 && c.distance_m <= 5))
    throw std::invalid_argument("the robots must be 0.5 to 5 m apart");
  const auto wall0 = std::chrono::steady_clock::now();
  MultiWorldConfig wc = room(c.snr_db, c.rt60_s, c.seed);
  const double cx = wc.room_x_m / 2, cy = wc.room_y_m / 2;
  wc.robots = {{"A", 1, {cx - c.distance_m / 2, cy - 0.3, 0.4}},
               {"B", 2, {cx + c.distance_m / 2, cy + 0.3, 2.9}}};
  MultiWorld w(wc);
  Scorer sc(w);
  sc.log = log;
  const double limit = c.max_time_s > 0 ? c.max_time_s : 30.0 * c.messages;
  // One message at a time, the sender alternating: the next goes out once the last settled.
  std::size_t k = 0;
  while (w.now_s() < limit) {
    if (sc.count() == k && static_cast<int>(k) < c.messages) sc.send(k % 2, 1 - k % 2);
    w.step();
    if (sc.count() > 0 && sc.settled(sc.count() - 1)) {
      k = sc.count();
      if (static_cast<int>(k) >= c.messages) {
        // let the last ack's echoes and any retry settle at the addressee
        const double until = w.now_s() + 3;
        while (w.now_s() < until) w.step();
        break;
      }
    }
  }
  return sc.score(std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count());
}

LinkScore run_crowd(const CrowdConfig& c, const std::function<void(const std::string&)>& log) {
  if (c.robots < 2 || c.robots > 8) throw std::invalid_argument("the crowd is 2 to 8 robots");
  if (c.messages < 1 || c.messages > 10000)
    throw std::invalid_argument("the crowd bench sends 1 to 10000 messages");
  if (!(c.mean_interval_s > 0 && c.mean_interval_s <= 600))
    throw std::invalid_argument("the mean interval must be in (0, 600] s");
  if (!(c.radius_m >= 0.5 && c.radius_m <= 2))
    throw std::invalid_argument("the circle's radius must be 0.5 to 2 m");
  const auto wall0 = std::chrono::steady_clock::now();
  MultiWorldConfig wc = room(c.snr_db, c.rt60_s, c.seed);
  const double cx = wc.room_x_m / 2, cy = wc.room_y_m / 2;
  for (int i = 0; i < c.robots; ++i) {
    const double a = 2 * 3.14159265358979323846 * i / c.robots + 0.3;
    wc.robots.push_back({std::string(1, static_cast<char>('A' + i)),
                         static_cast<std::uint8_t>(i + 1),
                         {cx + c.radius_m * std::cos(a), cy + c.radius_m * std::sin(a), a}});
  }
  MultiWorld w(wc);
  Scorer sc(w);
  sc.log = log;
  // The send schedule: per robot a Poisson process, addressees uniform among the others; the
  // whole schedule is drawn up front (portable: integer draws mapped by hand).
  std::mt19937_64 rng(c.seed * 104729 + 7);
  auto uniform = [&rng] { return (static_cast<double>(rng() >> 11) + 0.5) / 9007199254740992.0; };
  struct Due {
    double t_s;
    std::size_t from, to;
  };
  std::vector<Due> due;
  std::vector<double> next(static_cast<std::size_t>(c.robots));
  for (double& t : next) t = 0.5 - c.mean_interval_s * std::log(uniform());
  for (int m = 0; m < c.messages; ++m) {
    std::size_t from = 0;
    for (std::size_t i = 1; i < next.size(); ++i)
      if (next[i] < next[from]) from = i;
    std::size_t to = static_cast<std::size_t>(uniform() * (c.robots - 1));
    if (to >= from) ++to;
    due.push_back({next[from], from, to});
    next[from] += -c.mean_interval_s * std::log(uniform());
  }
  std::size_t d = 0;
  const double end = due.back().t_s + c.drain_s;
  while (w.now_s() < end) {
    while (d < due.size() && due[d].t_s <= w.now_s()) {
      sc.send(due[d].from, due[d].to);
      ++d;
    }
    w.step();
    if (d == due.size() && sc.all_settled()) {
      const double until = w.now_s() + 3;
      while (w.now_s() < until) w.step();
      break;
    }
  }
  return sc.score(std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count());
}

}  // namespace argonaut::tools
