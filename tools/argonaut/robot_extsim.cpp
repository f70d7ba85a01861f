#include "robot_extsim.hpp"

#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <memory>
#include <optional>
#include <stdexcept>
#include <vector>

#include <nlohmann/json.hpp>

#include <argonaut/direction/wire.hpp>
#include <argonaut/motion/wire.hpp>
#include <argonaut/phonemes/wire.hpp>

#include "command.hpp"
#include "extsim_protocol.hpp"
#include "hearing_node.hpp"
#include "interrupt.hpp"
#include "motor_driver.hpp"
#include "phoneme_cli.hpp"
#include "robot_motion.hpp"

namespace argonaut::tools {
namespace {

namespace es = extsim;

// The simulator owns the wheels: set-points go out in the reply, encoders come in with a step.
class ExternalWheels final : public MotorDriver {
 public:
  void command(const motion::WheelSpeeds& w) noexcept override {
    wheels_ = w;
    ++counters_.commands_sent;
  }
  void stop() noexcept override {
    wheels_ = {};
    ++counters_.stops;
  }
  void poll(double) noexcept override {}
  [[nodiscard]] std::optional<EncoderReading> encoders() const noexcept override {
    return reading_;
  }
  [[nodiscard]] std::string fault() const override { return {}; }
  [[nodiscard]] MotorDriverCounters counters() const noexcept override { return counters_; }

  void set_encoders(double left_rad, double right_rad, double t_s) noexcept {
    reading_ = EncoderReading{left_rad, right_rad, t_s};
    ++counters_.readings;
  }
  [[nodiscard]] const motion::WheelSpeeds& wheels() const noexcept { return wheels_; }

 private:
  motion::WheelSpeeds wheels_{};
  std::optional<EncoderReading> reading_;
  MotorDriverCounters counters_;
};

bool write_all(int fd, const std::vector<std::byte>& bytes) {
  std::size_t at = 0;
  while (at < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + at, bytes.size() - at);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    at += static_cast<std::size_t>(n);
  }
  return true;
}

MotionControlOptions motion_options(const RobotConfig& c) {
  MotionControlOptions mo;
  mo.seek = c.behaviour == BehaviourKind::seek;
  mo.seeking = c.seek;
  mo.safety.bearing_stale_s = c.safety.bearing_stale_s;
  mo.safety.heartbeat_stale_s = c.safety.heartbeat_stale_s;
  mo.safety.watch_heartbeat = true;  // the hearing node's heartbeat is every step
  mo.control_period_s = c.safety.control_period_s;
  mo.command_valid_s = c.safety.command_valid_s;
  return mo;
}

class Session {
 public:
  Session(const RobotConfig& c, int out_fd, std::FILE* log) : c_(c), out_fd_(out_fd), log_(log) {
    if (!c_.array) throw InputError(c_.file + ": --extsim needs the robot's microphone array");
    payloads_.reserve(es::kMaxEvents);
  }

  /// Handles one message; false when the session is over (rc_ says how it ended).
  bool handle(const es::Message& m) {
    switch (m.type) {
      case es::Type::hello:
        return hello(m.hello);
      case es::Type::step:
        return step(m.step);
      case es::Type::estop:
        return estop(m.estop);
      case es::Type::bye:
        return bye();
      default:
        return refuse(es::ErrorCode::bad_type,
                      "a " + std::string(es::to_string(m.type)) + " message is the stack's own");
    }
  }
  bool refuse(es::ErrorCode code, const std::string& why) {
    out_.clear();
    es::encode(es::Error{code, why}, out_);
    (void)write_all(out_fd_, out_);
    std::fprintf(stderr, "argonaut robot --extsim: %s\n", why.c_str());
    rc_ = kInputError;
    return false;
  }
  void hung_up() {
    if (motion_) motion_->shutdown(now_s_);
    std::fprintf(stderr, "argonaut robot --extsim: the simulator closed the stream mid-session\n");
    rc_ = kInputError;
  }
  [[nodiscard]] int rc() const noexcept { return rc_; }

 private:
  bool hello(const es::Hello& h) {
    if (motion_) return refuse(es::ErrorCode::out_of_order, "hello twice");
    const std::size_t mics = c_.array->size();
    if (h.channels != 0 && h.channels != mics)
      return refuse(es::ErrorCode::bad_value, "hello: " + std::to_string(h.channels) +
                                                  " channels, but the robot has " +
                                                  std::to_string(mics) + " microphones");
    rate_hz_ = h.sample_rate_hz;
    start_s_ = h.start_time_s;
    now_s_ = start_s_;
    try {
      const phonemes::Profile profile = resolve_profile(c_.profile, "");
      hearing_ = std::make_unique<HearingNode>(profile, rate_hz_, *c_.array,
                                               static_cast<std::uint8_t>(c_.phoneme_address),
                                               [this] { return now_s_; });
      motion_ = std::make_unique<MotionControl>(motion_options(c_), wheels_);
    } catch (const std::exception& e) {
      return refuse(es::ErrorCode::stack_failed, e.what());
    }
    hearing_->on_heard = [this](const HeardReport& r) { heard(r); };
    motion_->publish = [this](std::uint16_t subject, std::span<const std::byte> p) {
      add_event(subject, p);
    };
    motion_->on_event = [this](const nlohmann::json& e) {
      nlohmann::json line = e;
      line["t_s"] = std::round(now_s_ * 1000) / 1000;
      line["node"] = "motion";
      std::fprintf(log_, "%s\n", line.dump().c_str());
      std::fflush(log_);
    };
    motion_->start(now_s_);
    next_tick_s_ = now_s_;
    es::Welcome w;
    w.sample_rate_hz = rate_hz_;
    w.control_period_s = c_.safety.control_period_s;
    w.wheel_radius_m = c_.wheels.wheel_radius_m;
    w.axle_length_m = 2 * c_.wheels.half_track_m;  // the paper's 2a
    w.name = c_.name.substr(0, es::kMaxNameBytes);
    const direction::MountPose& mount = c_.array->mount();
    const double cs = std::cos(mount.yaw_rad), sn = std::sin(mount.yaw_rad);
    for (const auto& p : c_.array->mics())  // array frame -> robot frame (mount applied)
      w.mics.push_back({static_cast<float>(mount.x_m + cs * p.x - sn * p.y),
                        static_cast<float>(mount.y_m + sn * p.x + cs * p.y),
                        static_cast<float>(p.z)});
    out_.clear();
    es::encode(w, out_);
    return send();
  }

  bool step(const es::Step& s) {
    if (!motion_) return refuse(es::ErrorCode::out_of_order, "step before hello");
    if (s.channels != c_.array->size())
      return refuse(es::ErrorCode::bad_value,
                    "step: " + std::to_string(s.channels) + " channels, the robot has " +
                        std::to_string(c_.array->size()) + " microphones");
    if (s.first_frame != next_frame_)
      return refuse(es::ErrorCode::out_of_order,
                    "step: first_frame " + std::to_string(s.first_frame) + ", expected " +
                        std::to_string(next_frame_) + " (blocks must be contiguous)");
    if (s.time_s + 1e-9 < now_s_)
      return refuse(es::ErrorCode::out_of_order, "step: time went backwards");
    payloads_.clear();
    // The control ticks due by the block's start run on the encoders of its start.
    now_s_ = s.time_s;
    wheels_.set_encoders(s.left_wheel_rad, s.right_wheel_rad, now_s_);
    while (next_tick_s_ <= now_s_ + 1e-12) {
      motion_->tick(next_tick_s_);
      next_tick_s_ += c_.safety.control_period_s;
    }
    // Then the block is heard; what it yields arrives at the block's end.
    const double end_s = s.time_s + static_cast<double>(s.frames) / rate_hz_;
    now_s_ = end_s;
    std::array<const float*, es::kMaxChannels> ptr{};
    for (std::size_t ch = 0; ch < s.channels; ++ch) ptr[ch] = s.channel(ch);
    audio::BlockView v;
    v.channel = std::span<const float* const>(ptr.data(), s.channels);
    v.frames = s.frames;
    v.sample_rate_hz = rate_hz_;
    v.first_frame = s.first_frame;
    try {
      hearing_->process(v);
    } catch (const std::exception& e) {
      return refuse(es::ErrorCode::stack_failed, e.what());
    }
    motion_->on_heartbeat(now_s_);  // the hearing node is this process: alive while it steps
    next_frame_ += s.frames;
    ++steps_;
    frames_ += s.frames;
    return reply(end_s);
  }

  bool estop(const es::Estop& e) {
    if (!motion_) return refuse(es::ErrorCode::out_of_order, "estop before hello");
    motion::EStopMsg m;
    m.action = e.engage ? motion::EStopAction::engage : motion::EStopAction::reset;
    m.reason = motion::EStopReason::remote_node;
    m.sequence = ++estops_;
    motion_->on_estop(m, now_s_);
    return true;  // answered by nothing; the next reply carries the latched flag
  }

  bool bye() {
    if (hearing_) hearing_->flush();
    if (motion_) motion_->shutdown(now_s_);
    out_.clear();
    es::encode(es::Goodbye{steps_, frames_, events_}, out_);
    rc_ = send() ? kOk : kInputError;
    return false;
  }

  bool reply(double end_s) {
    es::Reply r;
    r.time_s = end_s;
    r.left_rad_s = wheels_.wheels().left_rad_s;
    r.right_rad_s = wheels_.wheels().right_rad_s;
    if (r.left_rad_s == 0 && r.right_rad_s == 0) r.flags |= es::kReplyStop;
    if (motion_->estop_latched()) r.flags |= es::kReplyEstop;
    if (motion_->phase() == motion::MotionPhase::arrived) r.flags |= es::kReplyArrived;
    r.status = static_cast<std::uint16_t>(motion_->stop_reason());
    for (const Payload& p : payloads_)
      r.events.push_back({p.subject, std::span<const std::byte>(p.bytes.data(), p.size)});
    events_ += r.events.size();
    out_.clear();
    es::encode(r, out_);
    return send();
  }

  void heard(const HeardReport& r) {
    if (r.frame.ok) {
      std::array<std::byte, phonemes::kHeardWireMaxSize> b{};
      const std::size_t n = phonemes::encode(r.frame, b);
      if (n > 0) add_event(kSubjectHeard, std::span<const std::byte>(b.data(), n));
    }
    if (r.bearing) {
      std::array<std::byte, direction::kBearingWireSize> b{};
      const std::size_t n = direction::encode(*r.bearing, b);
      add_event(kSubjectBearing, std::span<const std::byte>(b.data(), n));
      // The event's time on this clock: the simulation time of its first frame.
      motion_->on_bearing(*r.bearing, start_s_ + r.bearing->time_s(), now_s_);
    }
  }

  void add_event(std::uint16_t subject, std::span<const std::byte> p) {
    if (payloads_.size() >= es::kMaxEvents || p.size() > es::kMaxEventBytes) {
      ++dropped_events_;  // never silently: reported at the end of the session
      std::fprintf(stderr,
                   "argonaut robot --extsim: event on subject 0x%04x not sent (reply full)\n",
                   subject);
      return;
    }
    Payload& q = payloads_.emplace_back();
    q.subject = subject;
    q.size = p.size();
    std::memcpy(q.bytes.data(), p.data(), p.size());
  }

  bool send() {
    if (write_all(out_fd_, out_)) return true;
    std::fprintf(stderr, "argonaut robot --extsim: cannot write to the simulator: %s\n",
                 std::strerror(errno));
    rc_ = kInputError;
    return false;
  }

  struct Payload {
    std::uint16_t subject = 0;
    std::size_t size = 0;
    std::array<std::byte, es::kMaxEventBytes> bytes{};
  };

  const RobotConfig& c_;
  int out_fd_;
  std::FILE* log_;
  ExternalWheels wheels_;
  std::unique_ptr<HearingNode> hearing_;
  std::unique_ptr<MotionControl> motion_;
  double rate_hz_ = 0, start_s_ = 0, now_s_ = 0, next_tick_s_ = 0;
  std::int64_t next_frame_ = 0;
  std::uint64_t steps_ = 0, frames_ = 0, events_ = 0, dropped_events_ = 0;
  std::uint32_t estops_ = 0;
  std::vector<Payload> payloads_;
  std::vector<std::byte> out_;
  int rc_ = kOk;
};

}  // namespace

int serve_extsim(const RobotConfig& config, int in_fd, int out_fd, std::FILE* log) {
  Session session(config, out_fd, log);
  es::Decoder decoder;
  std::vector<std::byte> buf(64 * 1024);
  for (;;) {
    const ssize_t n = ::read(in_fd, buf.data(), buf.size());
    if (n < 0 && errno == EINTR) {
      if (stop_requested()) {
        session.hung_up();
        return session.rc();
      }
      continue;
    }
    if (n < 0) {
      std::fprintf(stderr, "argonaut robot --extsim: read: %s\n", std::strerror(errno));
      session.hung_up();
      return kInputError;
    }
    if (n == 0) {
      session.hung_up();
      return session.rc();
    }
    std::span<const std::byte> in(buf.data(), static_cast<std::size_t>(n));
    while (!in.empty()) {
      const std::size_t took = decoder.feed(in);
      in = in.subspan(took);
      while (const es::Message* m = decoder.next())
        if (!session.handle(*m)) return session.rc();
      if (decoder.failed()) {
        session.refuse(decoder.error_code(), decoder.error_text());
        return session.rc();
      }
    }
  }
}

int run_extsim(const RobotConfig& config, const std::string& endpoint, std::FILE* log) {
  if (endpoint == "-") return serve_extsim(config, STDIN_FILENO, STDOUT_FILENO, log);
  if (endpoint.rfind("tcp:", 0) != 0)
    throw std::invalid_argument("--extsim takes - (standard input/output) or tcp:PORT, not '" +
                                endpoint + "'");
  int port = 0;
  try {
    std::size_t used = 0;
    port = std::stoi(endpoint.substr(4), &used);
    if (used != endpoint.size() - 4) throw std::invalid_argument("trailing characters");
  } catch (const std::exception&) {
    throw std::invalid_argument("--extsim tcp:PORT: '" + endpoint.substr(4) + "' is not a port");
  }
  if (port < 1 || port > 65535)
    throw std::invalid_argument("--extsim tcp:PORT: the port must be in 1..65535");
  const int server = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (server < 0) throw InputError(std::string("--extsim: socket: ") + std::strerror(errno));
  const int one = 1;
  (void)::setsockopt(server, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_ANY);
  addr.sin_port = htons(static_cast<std::uint16_t>(port));
  if (::bind(server, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0 ||
      ::listen(server, 1) != 0) {
    const std::string why = std::strerror(errno);
    ::close(server);
    throw InputError("--extsim: cannot listen on port " + std::to_string(port) + ": " + why);
  }
  std::fprintf(stderr, "argonaut robot --extsim: waiting for a simulator on port %d\n", port);
  int client = -1;
  while (client < 0) {
    client = ::accept4(server, nullptr, nullptr, SOCK_CLOEXEC);
    if (client < 0 && errno == EINTR && stop_requested()) {
      ::close(server);
      return kOk;
    }
    if (client < 0 && errno != EINTR) {
      const std::string why = std::strerror(errno);
      ::close(server);
      throw InputError("--extsim: accept: " + why);
    }
  }
  ::close(server);
  const int rc = serve_extsim(config, client, client, log);
  ::close(client);
  return rc;
}

}  // namespace argonaut::tools
