#include "argonaut/sensornet/node.hpp"

#include <algorithm>
#include <cstring>
#include <random>
#include <stdexcept>

#include "argonaut/sensornet/errc.hpp"

namespace argonaut::sensornet {

namespace {
constexpr std::uint16_t kWindow = 1024;

std::uint32_t draw_boot_id() {
  std::random_device rd;
  std::uint32_t id = 0;
  while (id == 0) id = static_cast<std::uint32_t>(rd()) & kBootIdMask;
  return id;
}

std::uint32_t age_us(Clock::time_point now, Clock::time_point t) {
  const auto us = std::chrono::duration_cast<std::chrono::microseconds>(now - t).count();
  if (us <= 0) return 0;
  return us > 0xFFFFFFFFLL ? 0xFFFFFFFFu : static_cast<std::uint32_t>(us);
}
}  // namespace

Node::Node(boost::asio::io_context& io, const NodeConfig& config)
    : config_(config),
      clock_(config.clock ? config.clock : &steady_time()),
      timer_(io),
      pending_(config.max_pending),
      sources_(config.max_sources) {
  if (config.address.is_broadcast())
    throw std::invalid_argument("Node: address must not be broadcast (*)");
  if (config.max_pending == 0) throw std::invalid_argument("Node: max_pending must be >= 1");
  if (config.tick.count() < 0) throw std::invalid_argument("Node: tick must be >= 0");
  if (config.max_sources == 0) throw std::invalid_argument("Node: max_sources must be >= 1");
  if (config.boot_id > kBootIdMask)
    throw std::invalid_argument("Node: boot_id must be 0 (random) or 1..0x7FFFFFFF");
  if (config.boot_announce.count() < 0 || config.dedup_horizon.count() < 0)
    throw std::invalid_argument("Node: boot_announce and dedup_horizon must be >= 0");
  boot_id_ = config.boot_id ? config.boot_id : draw_boot_id();
  announce_until_ = clock_->now() + config.boot_announce;
}

Node::~Node() {
  stop();
}

void Node::add_link(Link& link) {
  links_.push_back(&link);
  link.on_frame([this, &link](std::span<const std::byte> f) { handle_frame(link, f); });
  link.on_state([this, &link](LinkState s) { handle_state(link, s); });
}

void Node::subscribe(std::uint16_t subject, Subscriber s) {
  subscribers_.emplace_back(subject, std::move(s));
}
void Node::subscribe_all(Subscriber s) {
  all_subscribers_.push_back(std::move(s));
}

void Node::start() {
  if (running_) return;
  running_ = true;
  next_heartbeat_ = clock_->now();
  announce_until_ = std::max(announce_until_, next_heartbeat_ + config_.boot_announce);
  if (config_.tick.count() > 0) schedule_tick();
}

void Node::stop() {
  running_ = false;
  timer_.cancel();
}

bool Node::peer_alive(Address peer) const noexcept {
  for (const auto& s : sources_)
    if (s.used && s.addr == peer) return s.alive;
  return false;
}

Link* Node::route(Address dst) const noexcept {
  if (dst.is_broadcast()) return nullptr;
  for (const auto& s : sources_)
    if (s.used && s.addr == dst && s.alive && s.link && s.link->state() == LinkState::up)
      return s.link;
  return nullptr;
}

std::uint32_t Node::boot_field(Clock::time_point now, bool always) const noexcept {
  const bool fresh = now < announce_until_;
  if (!always && !fresh) return 0;
  return boot_id_ | (fresh ? kBootNew : 0u);
}

std::error_code Node::send(const FrameHeader& h, std::span<const std::byte> payload,
                           Link* only) noexcept {
  const std::size_t n = encode_frame(h, payload, txbuf_);
  if (n == 0) return errc::payload_too_large;
  const std::span<const std::byte> frame(txbuf_.data(), n);
  bool any_up = false, any_accepted = false;
  for (Link* l : links_) {
    if (only && l != only) continue;
    const PushResult r = l->push(frame);
    if (r == PushResult::accepted) any_accepted = true;
    if (r != PushResult::link_down) any_up = true;
  }
  if (any_accepted) return {};
  return any_up ? make_error_code(errc::would_block) : make_error_code(errc::link_down);
}

std::error_code Node::publish(std::uint16_t subject, std::span<const std::byte> payload,
                              const PublishOptions& o) noexcept {
  if (payload.size() > kMaxPayloadBytes) return errc::payload_too_large;
  if (o.reliable && (o.dst.is_broadcast() || o.dst == config_.address)) return errc::bad_address;
  const Clock::time_point now = clock_->now();
  const Clock::time_point t = o.event_time == Clock::time_point{} ? now : o.event_time;
  FrameHeader h;
  h.kind = Kind::data;
  h.src = config_.address;
  h.dst = o.dst;
  h.subject = subject;
  h.age_us = age_us(now, t);
  h.boot = boot_field(now, o.reliable);
  Pending* slot = nullptr;
  if (o.reliable) {
    for (auto& p : pending_)
      if (!p.used) {
        slot = &p;
        break;
      }
    if (!slot) {
      ++counters_.pending_full;
      return errc::would_block;
    }
    h.flags = kFlagAckRequested;
  }
  h.seq = next_seq_;
  Link* via = route(o.dst);
  const std::error_code ec = send(h, payload, via);
  if (ec && !o.reliable) return ec;
  if (ec == errc::payload_too_large) return ec;
  ++next_seq_;
  ++counters_.published;
  if (o.reliable) {
    // Queued even if every link refused it now: the retry timer sends it again.
    slot->used = true;
    slot->dst = o.dst;
    slot->subject = subject;
    slot->seq = h.seq;
    slot->retries_left = o.max_retries;
    slot->ack_timeout = o.ack_timeout;
    slot->event_time = t;
    slot->next_try = now + o.ack_timeout;
    slot->link = via;
    slot->cut = false;
    slot->payload_len = payload.size();
    if (!payload.empty()) std::memcpy(slot->payload.data(), payload.data(), payload.size());
    ++pending_count_;
  }
  return {};
}

Node::Source* Node::source(Address a, Clock::time_point now) noexcept {
  // Eviction policy (docs/SENSORNET.md "Duplicates"): a free entry first, else the entry of the
  // source heard least recently, but only if it has been silent for dedup_horizon (no copy of
  // its frames can still arrive); else none: the caller refuses the frame and counts it.
  Source* free_slot = nullptr;
  Source* oldest = nullptr;
  for (auto& s : sources_) {
    if (s.used && s.addr == a) return &s;
    if (!s.used) {
      if (!free_slot) free_slot = &s;
    } else if (!oldest || s.last_heard < oldest->last_heard) {
      oldest = &s;
    }
  }
  Source* s = free_slot;
  if (!s) {
    if (!oldest || now - oldest->last_heard < config_.dedup_horizon) {
      ++counters_.sources_full;
      return nullptr;
    }
    if (oldest->alive && on_peer_) on_peer_(oldest->addr, false);
    ++counters_.source_evictions;
    s = oldest;
  }
  *s = Source{};
  s->used = true;
  s->addr = a;
  return s;
}

void Node::note_boot(Source& s, std::uint32_t boot, bool was_alive) noexcept {
  if (boot == 0) return;
  const std::uint32_t id = boot & kBootIdMask;
  const bool heard_before = s.window != decltype(s.window){};
  bool restart = false;
  if (s.boot != 0)
    restart = s.boot != id;
  else  // the window was built from frames without a boot id: which boot were they from?
    restart = heard_before && ((boot & kBootNew) || !was_alive);
  if (restart) {
    s.window.fill(0);  // the next frame starts a new window
    s.highest = 0;
    ++counters_.restarts;
  }
  s.boot = id;
}

bool Node::is_duplicate(Source& s, std::uint16_t seq) noexcept {
  // Sliding window of kWindow bits behind the highest sequence seen (serial-number arithmetic).
  auto bit = [&](std::uint16_t back) -> bool { return (s.window[back / 64] >> (back % 64)) & 1u; };
  auto set = [&](std::uint16_t back) { s.window[back / 64] |= std::uint64_t{1} << (back % 64); };
  if (s.window == decltype(s.window){}) {  // first frame from this source (or after a reset)
    s.highest = seq;
    set(0);
    return false;
  }
  const auto ahead = static_cast<std::uint16_t>(seq - s.highest);
  if (ahead == 0) return true;
  if (ahead < 0x8000) {  // newer: shift the window forward
    if (ahead >= kWindow) {
      s.window.fill(0);
    } else {
      const unsigned words = ahead / 64u, bits = ahead % 64u;
      for (int i = 15; i >= 0; --i) {
        const int src = i - static_cast<int>(words);
        std::uint64_t v = src >= 0 ? s.window[static_cast<std::size_t>(src)] << bits : 0;
        if (bits && src - 1 >= 0) v |= s.window[static_cast<std::size_t>(src - 1)] >> (64 - bits);
        s.window[static_cast<std::size_t>(i)] = v;
      }
    }
    s.highest = seq;
    set(0);
    return false;
  }
  const auto back = static_cast<std::uint16_t>(s.highest - seq);
  if (back >= kWindow) {  // far behind: the sender restarted its sequence; start a new window
    s.window.fill(0);
    s.highest = seq;
    set(0);
    return false;
  }
  if (bit(back)) return true;
  set(back);
  return false;
}

void Node::handle_frame(Link& link, std::span<const std::byte> frame) {
  FrameView v;
  if (decode_frame(frame, v)) {
    ++counters_.bad_frames;
    return;
  }
  const FrameHeader& h = v.header;
  if (h.src == config_.address) return;  // our own frame echoed on a shared bus
  const Clock::time_point now = clock_->now();
  Source* s = source(h.src, now);
  if (!s) return;  // table full of sources heard within the horizon: refused, counted
  const bool was_alive = s->alive;
  s->last_heard = now;
  s->link = &link;
  if (h.kind == Kind::data || h.kind == Kind::heartbeat) note_boot(*s, h.boot, was_alive);
  if (!s->alive) {
    s->alive = true;
    if (on_peer_) on_peer_(h.src, true);
  }
  if (tap_) tap_(link, v);
  const bool for_us = h.dst.is_broadcast() || h.dst == config_.address;
  if (!for_us) {
    ++counters_.not_for_us;
    return;
  }
  switch (h.kind) {
    case Kind::data: {
      if (h.flags & kFlagAckRequested) {
        FrameHeader a;
        a.kind = Kind::ack;
        a.src = config_.address;
        a.dst = h.src;
        a.subject = h.subject;
        a.seq = h.seq;
        a.boot = h.boot & kBootIdMask;  // echoed: the sender matches it against its own boot
        if (!send(a, {}, &link)) ++counters_.acks_tx;
      }
      if (is_duplicate(*s, h.seq)) {
        ++counters_.duplicates;
        ++link.counters().duplicates;
        return;
      }
      Delivery d;
      d.src = h.src;
      d.subject = h.subject;
      d.seq = h.seq;
      d.age = std::chrono::microseconds(h.age_us);
      d.stale = d.age > config_.stale_after;
      d.via = &link;
      if (d.stale) ++counters_.stale;
      bool any = false;
      for (auto& [subject, sub] : subscribers_)
        if (subject == h.subject) {
          sub(d, v.payload);
          any = true;
        }
      for (auto& sub : all_subscribers_) {
        sub(d, v.payload);
        any = true;
      }
      if (any)
        ++counters_.delivered;
      else
        ++counters_.no_subscriber;
      break;
    }
    case Kind::ack:
      ++counters_.acks_rx;
      if ((h.boot & kBootIdMask) != boot_id_) {  // for a previous boot of ours (or no boot)
        ++counters_.stale_acks;
        break;
      }
      for (auto& p : pending_)
        if (p.used && p.seq == h.seq && p.dst == h.src) {
          p.used = false;
          --pending_count_;
          break;
        }
      break;
    case Kind::cut: {
      if (h.boot != 0 && (h.boot & kBootIdMask) != boot_id_) {
        ++counters_.stale_acks;
        break;
      }
      ++counters_.cut_notices;
      ++link.counters().cut_frames;
      // The payload of a cut notice is the original destination (u32 LE).
      bool was_pending = false;
      for (auto& p : pending_)
        if (p.used && p.seq == h.seq) {
          p.cut = true;  // keep retrying; reported with reason `cut` if retries run out
          was_pending = true;
        }
      if (!was_pending) {
        DeliveryFailure f;
        f.dst = v.payload.size() >= 4
                    ? Address{std::uint32_t{std::to_integer<std::uint8_t>(v.payload[0])} |
                              (std::uint32_t{std::to_integer<std::uint8_t>(v.payload[1])} << 8) |
                              (std::uint32_t{std::to_integer<std::uint8_t>(v.payload[2])} << 16) |
                              (std::uint32_t{std::to_integer<std::uint8_t>(v.payload[3])} << 24)}
                    : h.src;
        f.subject = h.subject;
        f.seq = h.seq;
        f.reason = FailReason::cut;
        ++counters_.delivery_failed;
        ++link.counters().delivery_failed;
        if (on_failed_) on_failed_(f);
      }
      break;
    }
    case Kind::heartbeat:
    case Kind::poll:
    case Kind::poll_end:
    case Kind::subscribe:
      break;
  }
}

void Node::handle_state(Link& link, LinkState state) {
  if (state == LinkState::down) {
    for (auto& s : sources_)
      if (s.used && s.link == &link) s.link = nullptr;
  }
  if (on_link_state_) on_link_state_(link, state);
}

void Node::fail(Pending& p, FailReason reason) {
  DeliveryFailure f;
  f.dst = p.dst;
  f.subject = p.subject;
  f.seq = p.seq;
  f.reason = reason;
  p.used = false;
  --pending_count_;
  ++counters_.delivery_failed;
  if (p.link)
    ++p.link->counters().delivery_failed;
  else if (!links_.empty())
    ++links_.front()->counters().delivery_failed;
  if (on_failed_) on_failed_(f);
}

void Node::schedule_tick() {
  timer_.expires_after(config_.tick);
  timer_.async_wait([this](const boost::system::error_code& ec) {
    if (ec || !running_) return;
    poll(clock_->now());
    schedule_tick();
  });
}

void Node::poll(Clock::time_point now) {
  if (!running_) return;
  if (pending_count_ > 0) {
    for (auto& p : pending_) {
      if (!p.used || now < p.next_try) continue;
      Link* lk = p.link ? p.link : (links_.empty() ? nullptr : links_.front());
      if (lk) ++lk->counters().timeouts;
      if (p.retries_left == 0) {
        fail(p, p.cut ? FailReason::cut : FailReason::retries_exhausted);
        continue;
      }
      --p.retries_left;
      FrameHeader h;
      h.kind = Kind::data;
      h.flags = kFlagAckRequested;
      h.src = config_.address;
      h.dst = p.dst;
      h.subject = p.subject;
      h.seq = p.seq;
      h.age_us = age_us(now, p.event_time);
      h.boot = boot_field(now, true);
      p.link = route(p.dst);
      (void)send(h, {p.payload.data(), p.payload_len}, p.link);
      ++counters_.retries;
      if (p.link)
        ++p.link->counters().retries;
      else if (lk)
        ++lk->counters().retries;
      p.next_try = now + p.ack_timeout;
    }
  }
  if (config_.heartbeat_period.count() > 0 && now >= next_heartbeat_) {
    next_heartbeat_ = now + config_.heartbeat_period;
    FrameHeader h;
    h.kind = Kind::heartbeat;
    h.src = config_.address;
    h.dst = kBroadcast;
    h.seq = 0;
    h.boot = boot_field(now, true);
    (void)send(h, {}, nullptr);
  }
  for (auto& s : sources_) {
    if (s.used && s.alive && now - s.last_heard > config_.liveness_timeout) {
      s.alive = false;
      if (on_peer_) on_peer_(s.addr, false);
    }
  }
}

}  // namespace argonaut::sensornet
