// fuzz: phonemes
// Fuzzes the link layer's state machine (link.hpp) with arbitrary frames (any sender, receiver,
// check flags, segment, text bytes and link headers, its own frames echoed back, acks for what
// it has in flight), sends, channel states, polls, airtime reports and times, some of them
// going backwards or not finite. Nothing may crash, and the invariants hold after every step:
// - every frame handed to on_frame() lands in exactly one counter (self_heard, refused,
//   not_for_us, acks_received, received, duplicates);
// - no message is lost silently: delivered + failed + broadcasts + pending() == messages_queued,
//   and each of those has one event;
// - poll() never hands out a frame while the channel is busy, or before the previous one was
//   reported transmitted, and every frame it hands out is ours, well formed and not to us;
// - send() throws exactly for our own address, a text over max_text() or a full queue.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>

#include <argonaut/phonemes.hpp>

using namespace argonaut::phonemes;

namespace {

void check(bool ok) {
  if (!ok) __builtin_trap();
}

std::uint64_t frame_counters(const LinkCounters& c) {
  return c.self_heard + c.refused + c.not_for_us + c.acks_received + c.received + c.duplicates;
}

Frame frame_of(std::uint8_t from, std::uint8_t to, const std::string& text) {
  Frame f;
  f.ok = f.header_ok = true;
  f.version = kFrameVersion;
  f.from = from;
  f.to = to;
  f.length = std::min(text.size(), f.payload.size());
  for (std::size_t i = 0; i < f.length; ++i) f.payload[i] = text[i];
  return f;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const Profile profile = profile_by_name("default");
  if (size < 2) return 0;
  LinkConfig config;
  config.address = static_cast<std::uint8_t>(data[0] % 255);
  config.max_attempts = 1 + data[1] % 5;
  config.ack_timeout_s = 0.5;
  config.max_queued = 4;
  config.seed = data[1];
  Link link(profile, config);
  const std::uint8_t self = config.address;

  double now_s = 0;
  bool busy = false, in_air = false;
  std::optional<Message> last;  // the last frame poll() handed out
  std::uint64_t events[4] = {};
  std::size_t i = 2;
  while (i + 4 <= size) {
    const std::uint8_t op = data[i], a = data[i + 1], b = data[i + 2], c = data[i + 3];
    i += 4;
    const LinkCounters before = link.counters();
    std::uint64_t frames_fed = 0;
    switch (op % 9) {
      case 0:  // time goes on (or, rarely, back: the link must not care)
        now_s += (op & 0x80) ? -0.3 : a * 0.05;
        break;
      case 1: {  // send
        const auto to = static_cast<std::uint8_t>(a % 4 == 0 ? kBroadcast : a);
        const std::string text(b % 64, static_cast<char>(c));
        const bool expect_throw =
            to == self || text.size() > link.max_text() || link.pending() >= config.max_queued;
        bool threw = false;
        try {
          (void)link.send(to, text, now_s);
        } catch (const std::invalid_argument&) {
          threw = true;
        } catch (const std::length_error&) {
          threw = true;
        }
        check(threw == expect_throw);
        break;
      }
      case 2: {  // an arbitrary frame: bytes of the input as its text
        const std::size_t n = std::min<std::size_t>(c % 16, size - i);
        Frame f = frame_of(a, b, std::string(reinterpret_cast<const char*>(data + i), n));
        i += n;
        f.ok = (op & 0x10) == 0;
        if (op & 0x20) f.segment = {static_cast<std::uint16_t>(a * 7), 0, 2};
        const double heard_s = (op & 0x40) ? NAN : now_s - b * 0.01;
        link.on_frame(f, heard_s);
        frames_fed = 1;
        break;
      }
      case 3:  // carrier sense
        busy = (a & 1) != 0;
        link.set_channel_busy(busy, now_s);
        break;
      case 4: {  // poll
        const auto m = link.poll(now_s);
        if (m) {
          check(!busy && !in_air);
          check(m->from == self && m->to != self);
          const auto header = parse_link_header(m->text);
          check(header.has_value());
          check(m->text.size() <= link.max_text() + kLinkHeaderBytes);
          if (header->kind == LinkKind::ack) check(m->to != kBroadcast);
          in_air = true;
          last = m;
          check(link.state() == LinkState::transmitting);
        }
        break;
      }
      case 5:  // the frame poll() handed out went out (sometimes with nonsense times)
        if (op & 0x80) {
          link.transmitted(NAN, now_s - a);
        } else {
          link.transmitted(now_s, now_s + a * 0.02);
        }
        in_air = false;
        break;
      case 6:  // our own last frame heard back (or by a robot with our address, later)
        if (last) {
          link.on_frame(frame_of(last->from, last->to, last->text), now_s + (a % 8) * 0.5);
          frames_fed = 1;
        }
        break;
      case 7:  // the addressee of our last data frame answers: an ack (maybe for another id)
        if (last && last->to != kBroadcast) {
          const auto header = parse_link_header(last->text);
          const auto id = static_cast<std::uint16_t>(header->message_id + (a % 3 == 0 ? 1 : 0));
          const LinkKind kind = (b % 5 == 0) ? LinkKind::data : LinkKind::ack;
          link.on_frame(frame_of(last->to, self, link_frame_text(kind, id, {})), now_s);
          frames_fed = 1;
        }
        break;
      case 8:  // read events
        while (const auto e = link.next_event()) {
          check(static_cast<unsigned>(e->kind) < 4);
          ++events[static_cast<unsigned>(e->kind)];
          if (e->kind != LinkEventKind::received) check(e->attempts >= 1);
          if (e->kind == LinkEventKind::sent) check(e->peer == kBroadcast);
          if (e->kind == LinkEventKind::failed) check(e->attempts == config.max_attempts);
        }
        break;
    }
    const LinkCounters& after = link.counters();
    check(frame_counters(after) == frame_counters(before) + frames_fed);
    check(after.messages_queued ==
          after.delivered + after.failed + after.broadcasts + link.pending());
    check(after.retries <= after.transmissions);
    check(after.address_conflicts <= after.refused);
    check(after.transmissions >= before.transmissions && after.refused >= before.refused);
  }
  while (const auto e = link.next_event()) ++events[static_cast<unsigned>(e->kind)];
  const LinkCounters& c = link.counters();
  const std::uint64_t all = events[0] + events[1] + events[2] + events[3];
  check(all + c.events_dropped == c.received + c.delivered + c.failed + c.broadcasts);
  if (c.events_dropped == 0) {
    check(events[static_cast<unsigned>(LinkEventKind::received)] == c.received);
    check(events[static_cast<unsigned>(LinkEventKind::delivered)] == c.delivered);
    check(events[static_cast<unsigned>(LinkEventKind::failed)] == c.failed);
    check(events[static_cast<unsigned>(LinkEventKind::sent)] == c.broadcasts);
  }
  return 0;
}
