// The acoustic link layer (issue 14): acknowledged, addressed messages between robots on top of
// phoneme frames. A sender retries with a randomised back-off until the addressee acknowledges
// or the attempts run out, and reports which; a receiver acknowledges every addressed message
// and delivers each once, however many retries it hears; nobody starts speaking while the
// channel carries a frame (carrier sense); and a robot never takes its own speaker's output for
// a message from someone else.
//
// The link is a pure state machine: frames and the channel state in, frames to say and events
// out, on one clock the caller gives (seconds, any origin, never decreasing). It reads no clock,
// owns no audio and does no I/O, so the simulator, the robot runtime and `say --ack` drive the
// same code. Its wire format (the link header inside a frame's text) is versioned and described
// byte by byte in docs/PHONEMES.md, "The link layer".
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "argonaut/phonemes/frame.hpp"
#include "argonaut/phonemes/profile.hpp"

namespace argonaut::phonemes {

struct LinkConfig {
  std::uint8_t address = 1;  ///< this robot's phoneme address: 0 .. 254 (kBroadcast is not one)
  int max_attempts = 4;      ///< transmissions of one message: the first and its retries (>= 1)
  /// How long after the end of its own transmission the sender waits for the acknowledgement
  /// before it retries: the ack's airtime, the addressee's turnaround and the room's echo.
  double ack_timeout_s = 2.0;
  /// Random back-off before a retry and after a busy channel: uniform in [0, window), the window
  /// starting at backoff_min_s and doubling per attempt up to backoff_max_s (binary exponential,
  /// as CSMA/CA).
  double backoff_min_s = 0.3, backoff_max_s = 2.4;
  /// A frame the link said itself, heard back within this long after it ended (room echo,
  /// decoder latency), is its own: counted, never delivered.
  double self_hearing_s = 1.0;
  std::uint64_t seed = 1;  ///< back-off draws (portable generator)
  /// @throws std::invalid_argument naming the field: address 255, max_attempts < 1, a
  /// non-finite or non-positive time, backoff_max_s < backoff_min_s.
  void validate() const;
};

/// Counted, never decremented.
struct LinkCounters {
  std::uint64_t messages_queued = 0;
  std::uint64_t transmissions = 0;  ///< data frames said (first attempts and retries)
  std::uint64_t retries = 0;
  std::uint64_t acks_sent = 0, acks_received = 0;
  std::uint64_t delivered = 0;    ///< own messages acknowledged by their addressee
  std::uint64_t failed = 0;       ///< own messages given up after max_attempts
  std::uint64_t received = 0;     ///< messages from others handed to the user (once each)
  std::uint64_t duplicates = 0;   ///< retries of a message already received (acked again)
  std::uint64_t self_heard = 0;   ///< own transmissions heard back (never delivered)
  std::uint64_t deferred_busy = 0;  ///< starts put off because the channel was busy
  std::uint64_t not_for_us = 0;     ///< frames addressed to another robot
  std::uint64_t refused = 0;  ///< damaged frames, unknown link versions, malformed link headers
};

enum class LinkEventKind : std::uint8_t {
  received,   ///< a message from another robot (addressed to us or broadcast), once
  delivered,  ///< our message was acknowledged
  failed,     ///< our message got no acknowledgement after max_attempts
};

struct LinkEvent {
  LinkEventKind kind = LinkEventKind::received;
  std::uint8_t peer = 0;         ///< the sender (received) or the addressee (delivered, failed)
  std::uint16_t message_id = 0;  ///< the sender's id of the message
  std::string text;              ///< what was received, or what we sent
  int attempts = 0;              ///< transmissions it took (delivered, failed)
  double time_s = 0;             ///< link clock
};

/// Where the link stands (for status lines and tests).
enum class LinkState : std::uint8_t { idle, backoff, transmitting, awaiting_ack };

class Link {
 public:
  /// @throws std::invalid_argument (LinkConfig::validate, or a profile that cannot carry the
  /// link header: letter-mode profiles carry only their alphabet's letters).
  Link(const Profile& profile, const LinkConfig& config);
  ~Link();
  Link(Link&&) noexcept;
  Link& operator=(Link&&) noexcept;

  /// Queues `text` for `to`; kBroadcast sends it once, unacknowledged. Returns the message id.
  /// @throws std::invalid_argument if the text does not fit one frame with the link header
  /// (max_text()) or `to` is our own address.
  std::uint16_t send(std::uint8_t to, std::string_view text, double now_s);
  /// The longest text one message carries on this profile.
  [[nodiscard]] std::size_t max_text() const noexcept;

  /// A frame the receiver heard, with the time it was heard on the link clock (the caller maps
  /// the receiver's sample clock onto it). Damaged frames are counted and ignored.
  void on_frame(const Frame& frame, double heard_s);
  /// Carrier sense: true while the receiver hears a frame in its band (a preamble detected and
  /// the frame not yet over).
  void set_channel_busy(bool busy, double now_s);

  /// Runs the timers. Returns the frame to say now, if any: the caller synthesises and plays it
  /// and then reports its real airtime with transmitted().
  [[nodiscard]] std::optional<Message> poll(double now_s);
  /// The frame poll() returned went out from start_s to end_s (link clock).
  void transmitted(double start_s, double end_s);

  /// The next event, if any (in the order they happened).
  [[nodiscard]] std::optional<LinkEvent> next_event();

  [[nodiscard]] LinkState state() const noexcept;
  [[nodiscard]] const LinkCounters& counters() const noexcept;
  [[nodiscard]] const LinkConfig& config() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace argonaut::phonemes
