// The acoustic link layer's state machine (link.hpp). Stop-and-wait per sender: one own message
// in flight at a time, acknowledgements ahead of data, every start behind carrier sense and a
// random back-off. The wire format is in docs/PHONEMES.md, "The link layer".
#include "argonaut/phonemes/link.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <deque>
#include <limits>
#include <stdexcept>
#include <utility>
#include <vector>

namespace argonaut::phonemes {

namespace {

constexpr std::size_t kMaxQueuedAcks = 32;

/// splitmix64 (Steele, Lea, Flood 2014): portable, so a seed gives the same back-offs on every
/// platform and standard library, unlike std:: distributions.
std::uint64_t splitmix64(std::uint64_t& state) noexcept {
  std::uint64_t z = (state += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

void require(bool ok, const char* what) {
  if (!ok) throw std::invalid_argument(std::string("link config: ") + what);
}

bool positive_finite(double v) noexcept {
  return std::isfinite(v) && v > 0;
}

}  // namespace

void LinkConfig::validate() const {
  require(address != kBroadcast, "address must be 0..254 (255 is the broadcast address)");
  require(max_attempts >= 1, "max_attempts must be >= 1");
  require(positive_finite(ack_timeout_s), "ack_timeout_s must be finite and > 0");
  require(positive_finite(backoff_min_s), "backoff_min_s must be finite and > 0");
  require(positive_finite(backoff_max_s), "backoff_max_s must be finite and > 0");
  require(backoff_max_s >= backoff_min_s, "backoff_max_s must be >= backoff_min_s");
  require(positive_finite(self_hearing_s), "self_hearing_s must be finite and > 0");
  require(std::isfinite(data_idle_s) && data_idle_s >= 0, "data_idle_s must be finite and >= 0");
  require(positive_finite(duplicate_memory_s), "duplicate_memory_s must be finite and > 0");
  require(max_queued >= 1, "max_queued must be >= 1");
}

std::optional<LinkHeader> parse_link_header(std::string_view frame_text) noexcept {
  if (frame_text.size() < kLinkHeaderBytes) return std::nullopt;
  const auto byte = [&](std::size_t i) { return static_cast<std::uint8_t>(frame_text[i]); };
  if ((byte(0) >> 4) != kLinkVersion) return std::nullopt;
  const unsigned kind = byte(0) & 0x0fU;
  if (kind > static_cast<unsigned>(LinkKind::ack)) return std::nullopt;
  LinkHeader header;
  header.kind = static_cast<LinkKind>(kind);
  header.message_id = static_cast<std::uint16_t>((byte(1) << 8) | byte(2));
  header.text = frame_text.substr(kLinkHeaderBytes);
  if (header.kind == LinkKind::ack && !header.text.empty()) return std::nullopt;
  return header;
}

std::string link_frame_text(LinkKind kind, std::uint16_t message_id, std::string_view text) {
  std::string out;
  out.reserve(kLinkHeaderBytes + text.size());
  out.push_back(static_cast<char>((kLinkVersion << 4) | static_cast<unsigned>(kind)));
  out.push_back(static_cast<char>(message_id >> 8));
  out.push_back(static_cast<char>(message_id & 0xff));
  out.append(text);
  return out;
}

struct Link::Impl {
  struct Outgoing {
    std::uint8_t to = 0;
    std::uint16_t id = 0;
    std::string text;
    int attempts = 0;   ///< transmissions so far
    int deferrals = 0;  ///< starts put off by a busy channel (each doubles the window too)
    bool awaiting = false;
    double ack_deadline_s = 0;
  };
  struct Ack {
    std::uint8_t to = 0;
    std::uint16_t id = 0;
  };
  struct Said {
    std::uint8_t to = 0;
    std::string text;  ///< the frame's whole text, link header included
    double start_s = 0, end_s = 0;
  };
  struct Seen {
    std::uint16_t id = 0;
    double heard_s = 0;
  };
  /// What poll() handed out and transmitted() has not yet confirmed.
  struct InAir {
    bool ack = false;
    std::uint8_t to = 0;
    std::uint16_t id = 0;
    std::string text;
  };

  Profile profile;
  LinkConfig config;
  LinkCounters counters;
  std::size_t max_text = 0;
  std::uint64_t rng = 0;
  std::uint16_t next_id = 0;
  double now_s = -std::numeric_limits<double>::infinity();

  std::deque<Outgoing> queue;  ///< front: the message in flight
  std::deque<Ack> acks;
  std::optional<InAir> in_air;
  std::deque<Said> said;
  /// Per sender, oldest first. Vectors, not deques: an empty vector allocates nothing (a
  /// libstdc++ deque allocates ~600 bytes at construction), and at most 32 entries are moved.
  std::array<std::vector<Seen>, 256> seen{};
  std::deque<LinkEvent> events;

  bool busy = false;
  double idle_since_s = -std::numeric_limits<double>::infinity();
  /// End of our own last transmission: a caller may report it ahead (a simulator knows the
  /// airtime), and nothing else starts before it.
  double own_end_s = -std::numeric_limits<double>::infinity();
  bool deferred = false;  ///< a start was put off by a busy channel; back off when it clears
  double data_hold_s = -std::numeric_limits<double>::infinity();
  double ack_hold_s = -std::numeric_limits<double>::infinity();

  void advance(double t) noexcept {
    if (std::isfinite(t) && t > now_s) now_s = t;
  }
  double clock() const noexcept { return std::isfinite(now_s) ? now_s : 0.0; }

  /// Binary exponential back-off: uniform in [0, window), the window backoff_min_s doubled per
  /// transmission already made, at most backoff_max_s.
  double draw_backoff_s(int attempts) noexcept {
    double window = config.backoff_min_s;
    for (int i = 1; i < attempts && window < config.backoff_max_s; ++i) window *= 2;
    window = std::min(window, config.backoff_max_s);
    const double unit = static_cast<double>(splitmix64(rng) >> 11) * 0x1.0p-53;  // [0, 1)
    return unit * window;
  }

  void emit(LinkEvent event) {
    if (events.size() >= kMaxEvents) {
      events.pop_front();
      ++counters.events_dropped;
    }
    events.push_back(std::move(event));
  }

  void finish(LinkEventKind kind) {
    Outgoing& m = queue.front();
    emit({kind, m.to, m.id, std::move(m.text), m.attempts, clock()});
    queue.pop_front();
  }

  bool wants_ack() const noexcept { return !acks.empty(); }
  bool wants_data() const noexcept { return !queue.empty() && !queue.front().awaiting; }

  void forget_old_said() {
    // Frames may be reported a while after they were heard (heard_s is the caller's mapping
    // of the receiver's clock), so entries stay for duplicate_memory_s, at most
    // kSelfHearingMemory of them.
    while (!said.empty() && (said.size() > kSelfHearingMemory ||
                             said.front().end_s + config.duplicate_memory_s < clock())) {
      said.pop_front();
    }
  }

  bool is_own(const Frame& frame, double heard_s) const {
    const auto near = [&](double start_s, double end_s) {
      return heard_s >= start_s - config.self_hearing_s && heard_s <= end_s + config.self_hearing_s;
    };
    for (const Said& s : said) {
      if (s.to == frame.to && s.text == frame.text() && near(s.start_s, s.end_s)) return true;
    }
    // Heard before transmitted() was called: the frame poll() handed out is being said now.
    return in_air && in_air->to == frame.to && in_air->text == frame.text() &&
           heard_s >= clock() - config.self_hearing_s;
  }

  /// True if `id` from `peer` was seen within duplicate_memory_s; remembers it otherwise.
  bool seen_before(std::uint8_t peer, std::uint16_t id, double heard_s) {
    auto& memory = seen[peer];
    std::erase_if(memory,
                  [&](const Seen& s) { return s.heard_s < heard_s - config.duplicate_memory_s; });
    for (Seen& s : memory) {
      if (s.id == id) {
        s.heard_s = std::max(s.heard_s, heard_s);  // a retry keeps the id alive
        return true;
      }
    }
    if (memory.size() >= kDuplicateMemoryPerPeer) memory.erase(memory.begin());
    memory.push_back({id, heard_s});
    return false;
  }

  void queue_ack(std::uint8_t to, std::uint16_t id) {
    for (const Ack& a : acks) {
      if (a.to == to && a.id == id) return;
    }
    if (acks.size() >= kMaxQueuedAcks) acks.pop_front();  // the sender retries; it is re-acked
    acks.push_back({to, id});
  }
};

Link::Link(const Profile& profile, const LinkConfig& config) : impl_(std::make_unique<Impl>()) {
  config.validate();
  profile.validate();
  if (profile.mode != Mode::coded) {
    throw std::invalid_argument("link: profile '" + profile.name +
                                "' is a letter-mode profile, which carries only its alphabet's "
                                "letters; the link header needs bytes (use a coded profile)");
  }
  const std::size_t capacity = text_capacity(profile, false);
  if (capacity <= kLinkHeaderBytes) {
    throw std::invalid_argument("link: profile '" + profile.name +
                                "' carries too few bytes per frame for the link header");
  }
  impl_->profile = profile;
  impl_->config = config;
  impl_->max_text = capacity - kLinkHeaderBytes;
  impl_->rng = config.seed;
  impl_->next_id = static_cast<std::uint16_t>(splitmix64(impl_->rng) >> 48);
}

Link::~Link() = default;
Link::Link(Link&&) noexcept = default;
Link& Link::operator=(Link&&) noexcept = default;

std::size_t Link::max_text() const noexcept {
  return impl_->max_text;
}

std::uint16_t Link::send(std::uint8_t to, std::string_view text, double now_s) {
  Impl& m = *impl_;
  if (to == m.config.address) {
    throw std::invalid_argument("link: cannot send to our own address " + std::to_string(to));
  }
  if (text.size() > m.max_text) {
    throw std::invalid_argument(
        "link: text of " + std::to_string(text.size()) + " bytes does not fit one frame (at most " +
        std::to_string(m.max_text) + " on profile '" + m.profile.name + "')");
  }
  if (m.queue.size() >= m.config.max_queued) {
    throw std::length_error("link: " + std::to_string(m.queue.size()) +
                            " messages already wait (max_queued)");
  }
  m.advance(now_s);
  const std::uint16_t id = m.next_id++;
  m.queue.push_back({to, id, std::string(text), 0, false, 0});
  ++m.counters.messages_queued;
  return id;
}

void Link::on_frame(const Frame& frame, double heard_s) {
  Impl& m = *impl_;
  if (!frame.ok || !std::isfinite(heard_s) || frame.length > frame.payload.size()) {
    ++m.counters.refused;
    return;
  }
  const std::uint8_t self = m.config.address;
  if (frame.from == self) {
    if (m.is_own(frame, heard_s)) {
      ++m.counters.self_heard;
    } else {
      ++m.counters.refused;
      ++m.counters.address_conflicts;
    }
    return;
  }
  if (frame.from == kBroadcast) {  // not a sender's address
    ++m.counters.refused;
    return;
  }
  if (frame.to != self && frame.to != kBroadcast) {
    ++m.counters.not_for_us;
    return;
  }
  const auto header = frame.segment.segmented() ? std::nullopt : parse_link_header(frame.text());
  if (!header || (header->kind == LinkKind::ack && frame.to == kBroadcast)) {
    ++m.counters.refused;
    return;
  }
  if (header->kind == LinkKind::ack) {
    ++m.counters.acks_received;
    if (!m.queue.empty()) {
      const Impl::Outgoing& current = m.queue.front();
      if (current.attempts >= 1 && current.to == frame.from && current.id == header->message_id) {
        ++m.counters.delivered;
        m.finish(LinkEventKind::delivered);
      }
    }
    return;
  }
  if (frame.to != kBroadcast) m.queue_ack(frame.from, header->message_id);
  if (m.seen_before(frame.from, header->message_id, heard_s)) {
    ++m.counters.duplicates;
    return;
  }
  ++m.counters.received;
  m.emit({LinkEventKind::received, frame.from, header->message_id, std::string(header->text), 0,
          heard_s});
}

void Link::set_channel_busy(bool busy, double now_s) {
  Impl& m = *impl_;
  m.advance(now_s);
  if (m.busy && !busy) {
    // The channel cleared: everyone with data waiting draws a back-off after data_idle_s, so
    // they do not all start at once, and an ack put off by the busy channel draws one too.
    if (m.wants_data()) {
      const Impl::Outgoing& current = m.queue.front();
      const int doublings = std::max(current.attempts, 1) + std::min(current.deferrals, 16);
      m.data_hold_s =
          std::max(m.data_hold_s, m.clock() + m.config.data_idle_s + m.draw_backoff_s(doublings));
    }
    if (m.deferred && m.wants_ack()) {
      m.ack_hold_s = std::max(m.ack_hold_s, m.clock() + m.draw_backoff_s(1));
    }
    m.deferred = false;
  }
  if (m.busy && !busy) m.idle_since_s = m.clock();
  m.busy = busy;
}

std::optional<Message> Link::poll(double now_s) {
  Impl& m = *impl_;
  m.advance(now_s);
  const double now = m.clock();
  if (m.in_air) return std::nullopt;
  if (!m.queue.empty() && m.queue.front().awaiting && now >= m.queue.front().ack_deadline_s) {
    Impl::Outgoing& current = m.queue.front();
    current.awaiting = false;
    if (current.attempts >= m.config.max_attempts) {
      ++m.counters.failed;
      m.finish(LinkEventKind::failed);
    } else {
      m.data_hold_s = now + m.draw_backoff_s(current.attempts);
    }
  }
  if (now < m.own_end_s) return std::nullopt;
  const bool ack_ready = m.wants_ack() && now >= m.ack_hold_s;
  const double idle_s = std::max(m.idle_since_s, m.own_end_s);
  const bool data_ready =
      m.wants_data() && now >= m.data_hold_s && (m.busy || now >= idle_s + m.config.data_idle_s);
  if (!ack_ready && !data_ready) return std::nullopt;
  if (m.busy) {
    if (!m.deferred) {
      m.deferred = true;
      ++m.counters.deferred_busy;
      if (data_ready) ++m.queue.front().deferrals;
    }
    return std::nullopt;
  }
  Impl::InAir air;
  if (ack_ready) {
    air = {true, m.acks.front().to, m.acks.front().id,
           link_frame_text(LinkKind::ack, m.acks.front().id, {})};
  } else {
    const Impl::Outgoing& current = m.queue.front();
    air = {false, current.to, current.id,
           link_frame_text(LinkKind::data, current.id, current.text)};
  }
  Message message{m.config.address, air.to, air.text, {}};
  m.in_air = std::move(air);
  return message;
}

void Link::transmitted(double start_s, double end_s) {
  Impl& m = *impl_;
  if (!m.in_air) return;
  if (!std::isfinite(start_s) || !std::isfinite(end_s) || end_s < start_s) {
    // The caller's times are unusable: take the frame as said now, for no time.
    start_s = end_s = m.clock();
  }
  m.own_end_s = std::max(m.own_end_s, end_s);
  Impl::InAir air = std::move(*m.in_air);
  m.in_air.reset();
  m.said.push_back({air.to, air.text, start_s, end_s});
  m.forget_old_said();
  if (air.ack) {
    if (!m.acks.empty() && m.acks.front().to == air.to && m.acks.front().id == air.id) {
      m.acks.pop_front();
    }
    ++m.counters.acks_sent;
    return;
  }
  ++m.counters.transmissions;
  const bool current = !m.queue.empty() && m.queue.front().id == air.id &&
                       m.queue.front().to == air.to && !m.queue.front().awaiting;
  if (!current) {  // acknowledged by a late ack while this retry was being said
    ++m.counters.retries;
    return;
  }
  Impl::Outgoing& message = m.queue.front();
  if (++message.attempts > 1) ++m.counters.retries;
  if (message.to == kBroadcast) {
    ++m.counters.broadcasts;
    m.finish(LinkEventKind::sent);
    return;
  }
  message.awaiting = true;
  message.ack_deadline_s = end_s + m.config.ack_timeout_s;
}

std::optional<LinkEvent> Link::next_event() {
  if (impl_->events.empty()) return std::nullopt;
  LinkEvent event = std::move(impl_->events.front());
  impl_->events.pop_front();
  return event;
}

LinkState Link::state() const noexcept {
  const Impl& m = *impl_;
  if (m.in_air) return LinkState::transmitting;
  if (!m.queue.empty() && m.queue.front().awaiting) return LinkState::awaiting_ack;
  if (m.clock() < m.own_end_s) return LinkState::transmitting;
  const double now = m.clock();
  const bool held =
      (m.wants_ack() && now < m.ack_hold_s) ||
      (m.wants_data() &&
       (now < m.data_hold_s || now < std::max(m.idle_since_s, m.own_end_s) + m.config.data_idle_s));
  if (held || ((m.wants_ack() || m.wants_data()) && (m.busy || m.deferred))) {
    return LinkState::backoff;
  }
  return LinkState::idle;
}

std::size_t Link::pending() const noexcept {
  return impl_->queue.size();
}

std::optional<double> Link::next_wake_s() const noexcept {
  const Impl& m = *impl_;
  if (m.in_air) return std::nullopt;
  std::optional<double> wake;
  const auto earliest = [&](double t) { wake = wake ? std::min(*wake, t) : t; };
  if (!m.busy) {
    if (m.wants_ack()) earliest(std::max({m.ack_hold_s, m.own_end_s, m.clock()}));
    if (m.wants_data()) {
      const double idle_s = std::max(m.idle_since_s, m.own_end_s);
      earliest(std::max({m.data_hold_s, idle_s + m.config.data_idle_s, m.clock()}));
    }
  }
  if (!m.queue.empty() && m.queue.front().awaiting) earliest(m.queue.front().ack_deadline_s);
  return wake;
}

const LinkCounters& Link::counters() const noexcept {
  return impl_->counters;
}
const LinkConfig& Link::config() const noexcept {
  return impl_->config;
}

}  // namespace argonaut::phonemes
