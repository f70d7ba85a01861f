#include "extsim_protocol.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <stdexcept>

namespace argonaut::tools::extsim {
namespace {

static_assert(std::endian::native == std::endian::little,
              "the protocol is little-endian; a big-endian port needs byte swaps here");

// Payload sizes of the fixed-size messages.
constexpr std::size_t kHelloBytes = 8 + 2 + 8;                  // rate, channels, start time
constexpr std::size_t kStepFixedBytes = 8 + 8 + 4 + 2 + 8 + 8;  // then the samples
constexpr std::size_t kEstopBytes = 1 + 8;
constexpr std::size_t kWelcomeFixedBytes = 8 + 8 + 8 + 8 + 2 + 1;  // then mics, then name
constexpr std::size_t kReplyFixedBytes = 8 + 8 + 8 + 1 + 2 + 2;    // then events
constexpr std::size_t kGoodbyeBytes = 8 + 8 + 8;

template <class T>
void put(std::vector<std::byte>& out, T v) {
  std::byte b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  out.insert(out.end(), b, b + sizeof(T));
}

void header(std::vector<std::byte>& out, Type type, std::size_t payload) {
  put<std::uint32_t>(out, kMagic);
  put<std::uint8_t>(out, static_cast<std::uint8_t>(type));
  put<std::uint8_t>(out, kVersion);
  put<std::uint16_t>(out, 0);
  put<std::uint32_t>(out, static_cast<std::uint32_t>(payload));
}

// Reads fixed-size little-endian fields from a payload; bounds were checked by the caller.
struct Cursor {
  const std::byte* p;
  const std::byte* end;
  template <class T>
  T get() noexcept {
    T v;
    std::memcpy(&v, p, sizeof(T));
    p += sizeof(T);
    return v;
  }
  [[nodiscard]] std::size_t left() const noexcept { return static_cast<std::size_t>(end - p); }
};

bool finite_all(std::initializer_list<double> values) {
  return std::all_of(values.begin(), values.end(), [](double v) { return std::isfinite(v); });
}

}  // namespace

void encode(const Hello& m, std::vector<std::byte>& out) {
  header(out, Type::hello, kHelloBytes);
  put(out, m.sample_rate_hz);
  put(out, m.channels);
  put(out, m.start_time_s);
}

void encode(const Step& m, std::vector<std::byte>& out) {
  if (m.channels == 0 || m.channels > kMaxChannels || m.frames == 0 || m.frames > kMaxBlockFrames)
    throw std::invalid_argument("extsim step: channels or frames outside the protocol's limits");
  if (m.samples.size() != static_cast<std::size_t>(m.frames) * m.channels)
    throw std::invalid_argument("extsim step: samples.size() != frames * channels");
  header(out, Type::step, kStepFixedBytes + m.samples.size() * sizeof(float));
  put(out, m.time_s);
  put(out, m.first_frame);
  put(out, m.frames);
  put(out, m.channels);
  put(out, m.left_wheel_rad);
  put(out, m.right_wheel_rad);
  const auto* b = reinterpret_cast<const std::byte*>(m.samples.data());
  out.insert(out.end(), b, b + m.samples.size() * sizeof(float));
}

void encode(const Estop& m, std::vector<std::byte>& out) {
  header(out, Type::estop, kEstopBytes);
  put<std::uint8_t>(out, m.engage ? 1 : 0);
  put(out, m.time_s);
}

void encode_bye(std::vector<std::byte>& out) {
  header(out, Type::bye, 0);
}

void encode(const Welcome& m, std::vector<std::byte>& out) {
  if (m.mics.empty() || m.mics.size() > kMaxChannels || m.name.size() > kMaxNameBytes)
    throw std::invalid_argument("extsim welcome: microphones or name outside the limits");
  header(out, Type::welcome, kWelcomeFixedBytes + m.mics.size() * 12 + m.name.size());
  put(out, m.sample_rate_hz);
  put(out, m.control_period_s);
  put(out, m.wheel_radius_m);
  put(out, m.axle_length_m);
  put(out, static_cast<std::uint16_t>(m.mics.size()));
  put(out, static_cast<std::uint8_t>(m.name.size()));
  for (const Mic& mic : m.mics) {
    put(out, mic.x_m);
    put(out, mic.y_m);
    put(out, mic.z_m);
  }
  const auto* b = reinterpret_cast<const std::byte*>(m.name.data());
  out.insert(out.end(), b, b + m.name.size());
}

void encode(const Reply& m, std::vector<std::byte>& out) {
  if (m.events.size() > kMaxEvents)
    throw std::invalid_argument("extsim reply: more than kMaxEvents events");
  std::size_t payload = kReplyFixedBytes;
  for (const Event& e : m.events) {
    if (e.payload.size() > kMaxEventBytes)
      throw std::invalid_argument("extsim reply: an event over kMaxEventBytes");
    payload += 4 + e.payload.size();
  }
  header(out, Type::reply, payload);
  put(out, m.time_s);
  put(out, m.left_rad_s);
  put(out, m.right_rad_s);
  put(out, m.flags);
  put(out, m.status);
  put(out, static_cast<std::uint16_t>(m.events.size()));
  for (const Event& e : m.events) {
    put(out, e.subject);
    put(out, static_cast<std::uint16_t>(e.payload.size()));
    out.insert(out.end(), e.payload.begin(), e.payload.end());
  }
}

void encode(const Goodbye& m, std::vector<std::byte>& out) {
  header(out, Type::goodbye, kGoodbyeBytes);
  put(out, m.steps);
  put(out, m.frames);
  put(out, m.events);
}

void encode(const Error& m, std::vector<std::byte>& out) {
  const std::size_t n = std::min<std::size_t>(m.text.size(), 1024);
  header(out, Type::error, 2 + 2 + n);
  put(out, static_cast<std::uint16_t>(m.code));
  put(out, static_cast<std::uint16_t>(n));
  const auto* b = reinterpret_cast<const std::byte*>(m.text.data());
  out.insert(out.end(), b, b + n);
}

Decoder::Decoder()
    : buf_(kHeaderBytes + kMaxPayloadBytes), samples_(kMaxChannels * kMaxBlockFrames) {
  msg_.welcome.mics.reserve(kMaxChannels);
  msg_.welcome.name.reserve(kMaxNameBytes);
  msg_.reply.events.reserve(kMaxEvents);
  msg_.error.text.reserve(1024);
}

std::size_t Decoder::feed(std::span<const std::byte> bytes) noexcept {
  if (failed_) return bytes.size();  // a failed stream is drained, never parsed again
  if (start_ > 0 && size_ + bytes.size() > buf_.size()) {  // make room: move the tail down
    std::memmove(buf_.data(), buf_.data() + start_, size_ - start_);
    size_ -= start_;
    start_ = 0;
  }
  const std::size_t n = std::min(bytes.size(), buf_.size() - size_);
  std::memcpy(buf_.data() + size_, bytes.data(), n);
  size_ += n;
  return n;
}

const Message* Decoder::fail(ErrorCode code, std::string text) {
  failed_ = true;
  code_ = code;
  text_ = std::move(text);
  return nullptr;
}

const Message* Decoder::next() {
  if (failed_ || size_ - start_ < kHeaderBytes) return nullptr;
  Cursor h{buf_.data() + start_, buf_.data() + size_};
  const auto magic = h.get<std::uint32_t>();
  const auto type = h.get<std::uint8_t>();
  const auto version = h.get<std::uint8_t>();
  const auto reserved = h.get<std::uint16_t>();
  const auto length = h.get<std::uint32_t>();
  if (magic != kMagic) return fail(ErrorCode::bad_magic, "not an argonaut extsim stream (magic)");
  if (version != kVersion)
    return fail(ErrorCode::bad_version, "protocol version " + std::to_string(version) +
                                            ", this stack speaks " + std::to_string(kVersion));
  if (reserved != 0) return fail(ErrorCode::bad_value, "reserved header field is not 0");
  if (length > kMaxPayloadBytes)
    return fail(ErrorCode::bad_length,
                "payload of " + std::to_string(length) + " bytes is over the limit");
  if (size_ - start_ < kHeaderBytes + length) return nullptr;  // wait for the rest
  Cursor c{h.p, h.p + length};
  const auto t = static_cast<Type>(type);
  msg_.type = t;
  auto bad_length = [&] {
    return fail(ErrorCode::bad_length,
                std::string("wrong payload length for ") + std::string(to_string(t)));
  };
  switch (t) {
    case Type::hello: {
      if (length != kHelloBytes) return bad_length();
      Hello& m = msg_.hello;
      m.sample_rate_hz = c.get<double>();
      m.channels = c.get<std::uint16_t>();
      m.start_time_s = c.get<double>();
      if (!finite_all({m.sample_rate_hz, m.start_time_s}) || !(m.sample_rate_hz > 0) ||
          m.sample_rate_hz > 384000 || m.channels > kMaxChannels)
        return fail(ErrorCode::bad_value, "hello: rate must be in (0, 384000] Hz, channels in 0.." +
                                              std::to_string(kMaxChannels));
      break;
    }
    case Type::step: {
      if (length < kStepFixedBytes) return bad_length();
      Step& m = msg_.step;
      m.time_s = c.get<double>();
      m.first_frame = c.get<std::int64_t>();
      m.frames = c.get<std::uint32_t>();
      m.channels = c.get<std::uint16_t>();
      m.left_wheel_rad = c.get<double>();
      m.right_wheel_rad = c.get<double>();
      if (m.channels == 0 || m.channels > kMaxChannels || m.frames == 0 ||
          m.frames > kMaxBlockFrames)
        return fail(ErrorCode::bad_value, "step: channels or frames outside the limits");
      const std::size_t n = static_cast<std::size_t>(m.frames) * m.channels;
      if (c.left() != n * sizeof(float)) return bad_length();
      if (!finite_all({m.time_s, m.left_wheel_rad, m.right_wheel_rad}) || m.first_frame < 0)
        return fail(ErrorCode::bad_value,
                    "step: a non-finite time or encoder, or a negative frame");
      std::memcpy(samples_.data(), c.p, n * sizeof(float));  // aligned, and owned past feed()
      for (std::size_t i = 0; i < n; ++i)
        if (!std::isfinite(samples_[i]))
          return fail(ErrorCode::bad_value, "step: a non-finite sample");
      m.samples = std::span<const float>(samples_.data(), n);
      break;
    }
    case Type::estop: {
      if (length != kEstopBytes) return bad_length();
      const auto engage = c.get<std::uint8_t>();
      msg_.estop.time_s = c.get<double>();
      if (engage > 1 || !std::isfinite(msg_.estop.time_s))
        return fail(ErrorCode::bad_value, "estop: engage must be 0 or 1, time finite");
      msg_.estop.engage = engage == 1;
      break;
    }
    case Type::bye:
      if (length != 0) return bad_length();
      break;
    case Type::welcome: {
      if (length < kWelcomeFixedBytes) return bad_length();
      Welcome& m = msg_.welcome;
      m.sample_rate_hz = c.get<double>();
      m.control_period_s = c.get<double>();
      m.wheel_radius_m = c.get<double>();
      m.axle_length_m = c.get<double>();
      const auto mics = c.get<std::uint16_t>();
      const auto name = c.get<std::uint8_t>();
      if (mics == 0 || mics > kMaxChannels || name > kMaxNameBytes)
        return fail(ErrorCode::bad_value, "welcome: microphones or name outside the limits");
      if (c.left() != mics * 12u + name) return bad_length();
      if (!finite_all({m.sample_rate_hz, m.control_period_s, m.wheel_radius_m, m.axle_length_m}))
        return fail(ErrorCode::bad_value, "welcome: a non-finite field");
      m.mics.clear();
      for (std::size_t i = 0; i < mics; ++i) {
        Mic mic;
        mic.x_m = c.get<float>();
        mic.y_m = c.get<float>();
        mic.z_m = c.get<float>();
        if (!finite_all({mic.x_m, mic.y_m, mic.z_m}))
          return fail(ErrorCode::bad_value, "welcome: a non-finite microphone position");
        m.mics.push_back(mic);
      }
      m.name.assign(reinterpret_cast<const char*>(c.p), name);
      break;
    }
    case Type::reply: {
      if (length < kReplyFixedBytes) return bad_length();
      Reply& m = msg_.reply;
      m.time_s = c.get<double>();
      m.left_rad_s = c.get<double>();
      m.right_rad_s = c.get<double>();
      m.flags = c.get<std::uint8_t>();
      m.status = c.get<std::uint16_t>();
      const auto count = c.get<std::uint16_t>();
      if (!finite_all({m.time_s, m.left_rad_s, m.right_rad_s}) || count > kMaxEvents ||
          (m.flags & ~(kReplyStop | kReplyEstop | kReplyArrived)) != 0)
        return fail(ErrorCode::bad_value,
                    "reply: a non-finite field, unknown flags or too many events");
      m.events.clear();
      for (std::size_t i = 0; i < count; ++i) {
        if (c.left() < 4) return bad_length();
        Event e;
        e.subject = c.get<std::uint16_t>();
        const auto n = c.get<std::uint16_t>();
        if (n > kMaxEventBytes || c.left() < n) return bad_length();
        e.payload = std::span<const std::byte>(c.p, n);
        c.p += n;
        m.events.push_back(e);
      }
      if (c.left() != 0) return bad_length();
      break;
    }
    case Type::goodbye: {
      if (length != kGoodbyeBytes) return bad_length();
      msg_.goodbye.steps = c.get<std::uint64_t>();
      msg_.goodbye.frames = c.get<std::uint64_t>();
      msg_.goodbye.events = c.get<std::uint64_t>();
      break;
    }
    case Type::error: {
      if (length < 4) return bad_length();
      const auto code = c.get<std::uint16_t>();
      const auto n = c.get<std::uint16_t>();
      if (c.left() != n || n > 1024) return bad_length();
      msg_.error.code = static_cast<ErrorCode>(code);
      msg_.error.text.assign(reinterpret_cast<const char*>(c.p), n);
      break;
    }
    default:
      return fail(ErrorCode::bad_type, "unknown message type " + std::to_string(type));
  }
  start_ += kHeaderBytes + length;
  if (start_ == size_) start_ = size_ = 0;
  return &msg_;
}

std::string_view to_string(Type type) noexcept {
  switch (type) {
    case Type::hello:
      return "hello";
    case Type::step:
      return "step";
    case Type::estop:
      return "estop";
    case Type::bye:
      return "bye";
    case Type::welcome:
      return "welcome";
    case Type::reply:
      return "reply";
    case Type::goodbye:
      return "goodbye";
    case Type::error:
      return "error";
  }
  return "unknown";
}

}  // namespace argonaut::tools::extsim
