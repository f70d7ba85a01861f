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
  /// as CSMA/CA). A data frame's window also doubles for each time a busy channel put off its
  /// start, and it draws its back-off whenever the channel clears while it waits.
  double backoff_min_s = 0.3, backoff_max_s = 2.4;
  /// A frame the link said itself, heard back within this long after it ended (room echo,
  /// decoder latency), is its own: counted, never delivered.
  double self_hearing_s = 1.0;
  std::uint64_t seed = 1;  ///< back-off draws and the first message id (portable generator)
  /// Data waits for the channel to have been idle this long (CSMA/CA's DIFS); acks do not, so an
  /// addressee's ack goes out before anyone else's data starts. Longer than the time a
  /// receiver needs to sense a frame (its preamble, about 0.15 s on `default`).
  double data_idle_s = 0.4;
  /// How long a received message's id is remembered per sender, so that its retries are acked
  /// again but not delivered again. Must outlast the sender's retries (with the defaults about
  /// 4 x (airtime + ack_timeout_s + backoff_max_s) = 26 s for a full default frame).
  double duplicate_memory_s = 60;
  /// Messages send() may hold (queued and in flight); send() throws std::length_error beyond.
  std::size_t max_queued = 64;
  /// @throws std::invalid_argument naming the field: address 255, max_attempts < 1, a
  /// non-finite or non-positive time (data_idle_s may be 0), backoff_max_s < backoff_min_s,
  /// max_queued 0.
  void validate() const;
};

/// Counted, never decremented.
struct LinkCounters {
  std::uint64_t messages_queued = 0;
  std::uint64_t transmissions = 0;  ///< data frames said (first attempts and retries)
  std::uint64_t retries = 0;
  std::uint64_t acks_sent = 0, acks_received = 0;
  std::uint64_t delivered = 0;      ///< own messages acknowledged by their addressee
  std::uint64_t failed = 0;         ///< own messages given up after max_attempts
  std::uint64_t received = 0;       ///< messages from others handed to the user (once each)
  std::uint64_t duplicates = 0;     ///< retries of a message already received (acked again)
  std::uint64_t self_heard = 0;     ///< own transmissions heard back (never delivered)
  std::uint64_t deferred_busy = 0;  ///< starts put off because the channel was busy
  std::uint64_t not_for_us = 0;     ///< frames addressed to another robot
  std::uint64_t refused = 0;  ///< damaged frames, unknown link versions, malformed link headers
  /// Of refused: intact frames from our own address that match nothing we said (another robot
  /// uses our address).
  std::uint64_t address_conflicts = 0;
  std::uint64_t broadcasts = 0;      ///< own broadcasts said (once each, never acked)
  std::uint64_t events_dropped = 0;  ///< events lost because kMaxEvents were waiting unread
};

enum class LinkEventKind : std::uint8_t {
  received,   ///< a message from another robot (addressed to us or broadcast), once
  delivered,  ///< our message was acknowledged
  failed,     ///< our message got no acknowledgement after max_attempts
  sent,       ///< our broadcast went out (once; broadcasts are never acknowledged)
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

/// Link header: the first bytes of a link frame's text (docs/PHONEMES.md, "The link layer").
inline constexpr std::uint8_t kLinkVersion = 1;
inline constexpr std::size_t kLinkHeaderBytes = 3;
enum class LinkKind : std::uint8_t { data = 0, ack = 1 };

/// What a link frame's text says, or nullopt if it is not a well-formed link header of this
/// version (an ack carries no text; a kind other than data and ack is refused).
struct LinkHeader {
  LinkKind kind = LinkKind::data;
  std::uint16_t message_id = 0;
  std::string_view text;  ///< the message (data); a view into the parsed bytes
};
[[nodiscard]] std::optional<LinkHeader> parse_link_header(std::string_view frame_text) noexcept;
/// The text of a link frame: header then `text` (empty for an ack).
[[nodiscard]] std::string link_frame_text(LinkKind kind, std::uint16_t message_id,
                                          std::string_view text);

class Link {
 public:
  /// Events waiting to be read are capped here (the oldest beyond it are dropped and counted).
  static constexpr std::size_t kMaxEvents = 1024;
  /// Remembered ids per sender (the oldest forgotten beyond it, or after duplicate_memory_s).
  static constexpr std::size_t kDuplicateMemoryPerPeer = 32;
  /// Own transmissions remembered for self-hearing (the oldest forgotten beyond it).
  static constexpr std::size_t kSelfHearingMemory = 32;

  /// @throws std::invalid_argument (LinkConfig::validate, or a profile that cannot carry the
  /// link header: letter-mode profiles carry only their alphabet's letters).
  Link(const Profile& profile, const LinkConfig& config);
  ~Link();
  Link(Link&&) noexcept;
  Link& operator=(Link&&) noexcept;

  /// Queues `text` for `to`; kBroadcast sends it once, unacknowledged. Returns the message id.
  /// @throws std::invalid_argument if the text does not fit one frame with the link header
  /// (max_text()) or `to` is our own address; std::length_error if max_queued messages wait.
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
  /// Own messages not yet delivered, failed or sent (queued and in flight).
  [[nodiscard]] std::size_t pending() const noexcept;
  /// The earliest time poll() may have something to do (a back-off or ack timer), if any;
  /// for a caller that sleeps between polls. Not a promise that a frame comes then.
  [[nodiscard]] std::optional<double> next_wake_s() const noexcept;
  [[nodiscard]] const LinkCounters& counters() const noexcept;
  [[nodiscard]] const LinkConfig& config() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace argonaut::phonemes
