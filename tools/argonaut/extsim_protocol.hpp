// The external-simulator protocol (docs/EXTSIM.md, byte by byte): another program (Gazebo,
// Webots, Isaac, a Python script) steps argonaut's robot stack in lockstep. The simulator owns
// the clock: it sends the audio of every microphone for one block and the wheel encoders; the
// stack hears, plans and answers with the wheel set-points and the events it published. Nothing
// waits on the wall clock, so a run is as fast and as repeatable as the simulator.
//
// Messages are length-prefixed, little-endian, over any byte stream (stdin/stdout, a TCP
// socket). Decoder parses them incrementally with one buffer allocated at construction; every
// size is checked against the limits below before a byte is copied.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace argonaut::tools::extsim {

inline constexpr std::uint32_t kMagic = 0x4D495341;  ///< "ASIM" as bytes 41 53 49 4D
inline constexpr std::uint8_t kVersion = 1;
inline constexpr std::size_t kHeaderBytes = 12;
inline constexpr std::size_t kMaxChannels = 16;
inline constexpr std::size_t kMaxBlockFrames = 16384;
inline constexpr std::size_t kMaxEvents = 64;
inline constexpr std::size_t kMaxEventBytes = 1024;
inline constexpr std::size_t kMaxNameBytes = 64;
/// Largest payload of any message: a step with kMaxChannels x kMaxBlockFrames samples.
inline constexpr std::size_t kMaxPayloadBytes = 48 + kMaxChannels * kMaxBlockFrames * 4;

enum class Type : std::uint8_t {
  // simulator -> stack
  hello = 0x01,  ///< opens the session: the rate and channels the simulator will send
  step = 0x02,   ///< one block of audio + encoders; answered by `reply`
  estop = 0x03,  ///< engage (1) or reset (0) the e-stop, as a bus e-stop message would
  bye = 0x04,    ///< ends the session; answered by `goodbye`
  // stack -> simulator
  welcome = 0x81,  ///< answers hello: the robot's microphones and control period
  reply = 0x82,    ///< answers step: wheel set-points and the events published during the block
  goodbye = 0x84,  ///< answers bye: totals
  error = 0xFF,    ///< a protocol violation; the stack closes after sending it
};

/// Error codes in an `error` message.
enum class ErrorCode : std::uint16_t {
  bad_magic = 1,
  bad_version = 2,
  bad_type = 3,
  bad_length = 4,    ///< payload length wrong for the type, or over kMaxPayloadBytes
  bad_value = 5,     ///< a non-finite, out-of-range or inconsistent field
  out_of_order = 6,  ///< step before hello, hello twice, a gap in first_frame
  stack_failed = 7,  ///< the stack could not process the block (text says why)
};

struct Hello {
  double sample_rate_hz = 0;   ///< > 0, <= 384000
  std::uint16_t channels = 0;  ///< the robot's microphones, or 0: "as many as it has"
  double start_time_s = 0;     ///< simulation time of frame 0
};

/// One block. samples are channel-major float32: channel 0's `frames` samples, then channel 1's.
struct Step {
  double time_s = 0;             ///< simulation time of the block's first frame
  std::int64_t first_frame = 0;  ///< must continue the previous block exactly (0 first)
  std::uint32_t frames = 0;      ///< 1..kMaxBlockFrames
  std::uint16_t channels = 0;    ///< as in hello
  double left_wheel_rad = 0;     ///< accumulated encoder angles at time_s
  double right_wheel_rad = 0;
  std::span<const float> samples;  ///< frames * channels values, a view into the decoder
  [[nodiscard]] const float* channel(std::size_t c) const noexcept {
    return samples.data() + c * frames;
  }
};

struct Estop {
  bool engage = true;
  double time_s = 0;
};

struct Mic {
  float x_m = 0, y_m = 0, z_m = 0;  ///< robot frame (x forward, y left, z up), mount applied
};

struct Welcome {
  double sample_rate_hz = 0;
  double control_period_s = 0;
  double wheel_radius_m = 0;
  double axle_length_m = 0;
  std::vector<Mic> mics;  ///< one per channel, in channel order
  std::string name;       ///< the robot's name (<= kMaxNameBytes)
};

struct Event {
  std::uint16_t subject = 0;           ///< the sensornet subject the payload was published on
  std::span<const std::byte> payload;  ///< the module's wire.hpp encoding
};

/// Flags of a reply.
inline constexpr std::uint8_t kReplyStop = 0x01;     ///< the wheels are commanded to zero
inline constexpr std::uint8_t kReplyEstop = 0x02;    ///< the e-stop is latched
inline constexpr std::uint8_t kReplyArrived = 0x04;  ///< the behaviour finished

struct Reply {
  double time_s = 0;                       ///< the end of the block just processed
  double left_rad_s = 0, right_rad_s = 0;  ///< wheel set-points to hold until the next reply
  std::uint8_t flags = 0;
  std::uint16_t status = 0;   ///< motion::CommandStatus of the last command
  std::vector<Event> events;  ///< views valid until the next decode/encode on their buffer
};

struct Goodbye {
  std::uint64_t steps = 0, frames = 0, events = 0;
};

struct Error {
  ErrorCode code = ErrorCode::bad_value;
  std::string text;
};

// ---- encoding: each appends one whole message to `out` -------------------------------------
void encode(const Hello& m, std::vector<std::byte>& out);
/// @throws std::invalid_argument if samples.size() != frames * channels or a limit is exceeded.
void encode(const Step& m, std::vector<std::byte>& out);
void encode(const Estop& m, std::vector<std::byte>& out);
void encode_bye(std::vector<std::byte>& out);
void encode(const Welcome& m, std::vector<std::byte>& out);
void encode(const Reply& m, std::vector<std::byte>& out);
void encode(const Goodbye& m, std::vector<std::byte>& out);
void encode(const Error& m, std::vector<std::byte>& out);

// ---- decoding --------------------------------------------------------------------------------

/// One decoded message; the member for `type` is set. Views point into the decoder's buffer and
/// stay valid until the next call to Decoder::next().
struct Message {
  Type type = Type::error;
  Hello hello;
  Step step;
  Estop estop;
  Welcome welcome;
  Reply reply;
  Goodbye goodbye;
  Error error;
};

/// Incremental parser for a byte stream. feed() what arrives, then call next() until it returns
/// nothing. A malformed message sets failed() (with the code and reason); a stream is not
/// resynchronised after that: the peer is not speaking the protocol.
class Decoder {
 public:
  Decoder();
  /// Appends received bytes; returns how many were taken (fewer when the buffer holds one whole
  /// message not yet taken by next(): call next(), then feed the rest).
  std::size_t feed(std::span<const std::byte> bytes) noexcept;
  /// The next whole message, or nothing (more bytes needed, or failed()).
  [[nodiscard]] const Message* next();
  [[nodiscard]] bool failed() const noexcept { return failed_; }
  [[nodiscard]] ErrorCode error_code() const noexcept { return code_; }
  [[nodiscard]] const std::string& error_text() const noexcept { return text_; }
  /// Forgets everything buffered and any failure: a new stream (a new session).
  void reset() noexcept {
    start_ = size_ = 0;
    failed_ = false;
    text_.clear();
  }
  /// Bytes buffered and not yet parsed into a message.
  [[nodiscard]] std::size_t buffered() const noexcept { return size_ - start_; }

 private:
  const Message* fail(ErrorCode code, std::string text);
  std::vector<std::byte> buf_;
  std::size_t start_ = 0, size_ = 0;
  std::vector<float> samples_;  // aligned copy of a step's samples
  Message msg_;
  bool failed_ = false;
  ErrorCode code_ = ErrorCode::bad_value;
  std::string text_;
};

[[nodiscard]] std::string_view to_string(Type type) noexcept;

}  // namespace argonaut::tools::extsim
