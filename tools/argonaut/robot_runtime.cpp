#include "robot_runtime.hpp"

#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstring>
#include <limits>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <random>
#include <set>
#include <string>
#include <thread>
#include <variant>
#include <vector>

#include <argonaut/audio/channel_sim.hpp>
#include <argonaut/audio/live.hpp>
#include <argonaut/direction.hpp>
#include <argonaut/motion/wire.hpp>
#include <argonaut/phonemes.hpp>
#include <argonaut/phonemes/wire.hpp>
#include <argonaut/sensornet.hpp>
#include <argonaut/sensornet/can.hpp>
#include <argonaut/sensornet/star.hpp>
#include <boost/asio/executor_work_guard.hpp>
#include <boost/asio/posix/stream_descriptor.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/read_until.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/streambuf.hpp>

#include "buffer_source.hpp"
#include "command.hpp"
#include "events.hpp"
#include "file_source.hpp"
#include "fleet_client.hpp"
#include "hearing_node.hpp"
#include "interrupt.hpp"
#include "robot_bus.hpp"
#include "robot_motion.hpp"

namespace argonaut::tools {
namespace {

namespace sn = argonaut::sensornet;
namespace asio = boost::asio;
using json = nlohmann::json;
using SteadyClock = std::chrono::steady_clock;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kRadToDeg = 57.29577951308232;
constexpr std::size_t kAudioBlockFrames = 1024;  // ~21 ms at 48 kHz: a device-like block
constexpr double kDrainS = 1.0;  // after the input ends: time for the last events to cross

/// v rounded to `decimals` places (dividing by a power of ten gives the double that prints
/// shortest: 19.9, not 19.900000000000002).
double round_to(double v, int decimals) {
  const double scale = std::pow(10.0, decimals);
  return std::round(v * scale) / scale;
}

sn::Address address_of(const std::string& s) {
  const auto a = sn::Address::parse(s);
  if (!a) throw InputError("bad address '" + s + "'");  // robot_config checked it already
  return *a;
}

/// One event per line: JSON (--json) or a human line. Flushed at once, so a pipe sees events as
/// they happen. Text that is not UTF-8 is replaced, never dropped or allowed to break the JSON.
class EventLog {
 public:
  EventLog(std::FILE* out, bool as_json) : out_(out), json_(as_json) {}
  void emit(const char* node, json e, double t_s) {
    e["t_s"] = round_to(t_s, 3);
    e["node"] = node;
    if (json_) {
      const std::string s = e.dump(-1, ' ', false, json::error_handler_t::replace);
      std::fprintf(out_, "%s\n", s.c_str());
    } else {
      std::string line;
      for (auto it = e.begin(); it != e.end(); ++it) {
        if (it.key() == "t_s" || it.key() == "node" || it.key() == "event") continue;
        line += " " + it.key() + "=" +
                (it->is_string() ? it->get<std::string>()
                                 : it->dump(-1, ' ', false, json::error_handler_t::replace));
      }
      std::fprintf(out_, "t=%.3f s %s: %s%s\n", t_s, node,
                   e.value("event", std::string("?")).c_str(), line.c_str());
    }
    std::fflush(out_);
  }

 private:
  std::FILE* out_;
  bool json_;
};

/// The robot's speaker on a thread of its own: LiveOutput::play blocks while the device plays
/// (a frame lasts seconds), and the io_context must keep running the buses, the motion node's
/// ticks and the hearing meanwhile (the robot hears itself speak: self-hearing needs it). One
/// frame at a time: the link hands out the next only after transmitted(). `done` runs on the
/// speaker's thread (post it to the loop) with when the sound started and ended, or an error.
class Speaker {
 public:
  using Done = std::function<void(SteadyClock::time_point start, SteadyClock::time_point end,
                                  const std::string& error)>;
  Speaker(std::unique_ptr<audio::LiveOutput> out, const phonemes::Profile& profile, Done done)
      : out_(std::move(out)), profile_(profile), done_(std::move(done)) {
    thread_ = std::thread([this] { run(); });
  }
  ~Speaker() {
    {
      const std::lock_guard lock(mutex_);
      stop_ = true;
    }
    cv_.notify_one();
    thread_.join();  // a frame being played is played to its end first
  }
  Speaker(const Speaker&) = delete;
  Speaker& operator=(const Speaker&) = delete;
  /// Loop thread only. Precondition: !busy().
  void say(const phonemes::Message& m) {
    busy_ = true;
    {
      const std::lock_guard lock(mutex_);
      pending_ = m;
    }
    cv_.notify_one();
  }
  /// Loop thread only: a frame handed over and its `done` not yet handled (done() clears it).
  [[nodiscard]] bool busy() const noexcept { return busy_; }
  void done() noexcept { busy_ = false; }
  [[nodiscard]] audio::LiveCounters counters() const noexcept { return out_->counters(); }
  [[nodiscard]] std::string device() const { return out_->device().name; }

 private:
  void run() {
    for (;;) {
      phonemes::Message m;
      {
        std::unique_lock lock(mutex_);
        cv_.wait(lock, [this] { return stop_ || pending_.has_value(); });
        if (stop_) return;
        m = std::move(*pending_);
        pending_.reset();
      }
      std::string error;
      SteadyClock::time_point start{}, end{};
      try {
        const audio::Buffer sound = phonemes::synthesize(profile_, m, out_->sample_rate_hz());
        out_->play(sound);  // returns once the device has played it
        end = SteadyClock::now();
        start = end - std::chrono::duration_cast<SteadyClock::duration>(
                          std::chrono::duration<double>(sound.duration_s()));
      } catch (const std::exception& e) {
        error = e.what();
        start = end = SteadyClock::now();
      }
      done_(start, end, error);
    }
  }

  std::unique_ptr<audio::LiveOutput> out_;
  phonemes::Profile profile_;
  Done done_;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::optional<phonemes::Message> pending_;
  bool stop_ = false;
  bool busy_ = false;  // loop thread only
  std::thread thread_;
};

/// The speaker's buffer (PortAudio's suggested latency), as `say --play` has it (cmd_say.cpp:
/// a deep buffer rides out a busy machine with fewer output underflows).
constexpr double kSpeakerLatencyS = 0.5;
/// The audio level for the fleet: one event per this much audio.
constexpr double kLevelPeriodS = 0.25;

double to_dbfs(double power) {
  return power > 1e-12 ? round_to(10 * std::log10(power), 1) : -120.0;
}

/// A string field of a command, or `def` (fleet commands come from outside: never trust a type).
std::string str_field(const json& j, const char* key, const char* def) {
  const auto it = j.find(key);
  return it != j.end() && it->is_string() ? it->get<std::string>() : std::string(def);
}

/// The simulated caller's calls, rendered through the room to the array at the robot's start
/// pose, with white noise; deterministic for a seed.
audio::Buffer render_simulated(const RobotConfig& c) {
  const SimulatedAudio& s = c.audio.simulated;
  const double fs = c.audio.rate_hz;
  const phonemes::Profile profile = phonemes::profile_by_name(c.profile);
  phonemes::Message msg;
  msg.from = static_cast<std::uint8_t>(s.from);
  msg.to = static_cast<std::uint8_t>(c.phoneme_address);
  msg.text = s.text;
  const audio::Buffer call = phonemes::synthesize(profile, msg, fs);
  audio::RoomConfig rc;
  rc.size_m = {s.room_x_m, s.room_y_m, s.room_z_m};
  rc.rt60_s = s.rt60_s;
  rc.seed = s.seed;
  const audio::ShoeboxRoom room(rc);
  const direction::ArrayGeometry& geo = *c.array;
  const direction::MountPose& mount = geo.mount();
  const double yaw = direction::deg_to_rad(s.robot_yaw_deg);
  std::vector<audio::Vec3> mics;
  for (const audio::Vec3& m : geo.mics()) {
    const double bx = mount.x_m + std::cos(mount.yaw_rad) * m.x - std::sin(mount.yaw_rad) * m.y;
    const double by = mount.y_m + std::sin(mount.yaw_rad) * m.x + std::cos(mount.yaw_rad) * m.y;
    mics.push_back({s.robot_x_m + std::cos(yaw) * bx - std::sin(yaw) * by,
                    s.robot_y_m + std::sin(yaw) * bx + std::cos(yaw) * by, 1.0 + m.z});
  }
  const audio::Buffer heard = room.render(call, {s.caller_x_m, s.caller_y_m, 1.0}, mics);
  const auto total = static_cast<std::size_t>(
      std::llround((s.first_call_s + s.calls * s.period_s + s.tail_s) * fs));
  audio::Buffer tl(mics.size(), total, fs);
  for (int k = 0; k < s.calls; ++k)
    audio::mix_into(tl, heard,
                    static_cast<std::size_t>(std::llround((s.first_call_s + k * s.period_s) * fs)));
  for (auto& ch : tl.channel) ch.resize(total);  // a call running past the end is cut there
  const double sigma =
      std::sqrt(audio::noise_variance_for_snr(audio::active_power(call.channel[0], fs), s.snr_db));
  std::mt19937_64 rng(s.seed * 7919 + 1);
  std::normal_distribution<float> gauss(0.0f, static_cast<float>(std::max(sigma, 1e-12)));
  for (auto& ch : tl.channel)
    for (float& x : ch) x += gauss(rng);
  return tl;
}

/// The links of the buses one process attaches, in attach order per bus.
class Links {
 public:
  Links(asio::io_context& io, const RobotConfig& c) : io_(io), c_(c) {}
  /// The link end node `node_address` attaches for bus `name` (loopback: first, then second
  /// end). @throws InputError when a medium cannot be opened.
  sn::Link& attach(const std::string& name, sn::Address node_address) {
    const BusConfig& b = *c_.bus(name);
    if (b.kind == BusKind::loopback) {
      auto& ends = loop_[name];
      if (ends.first == nullptr) {
        auto pair = sn::LoopbackLink::make_pair(io_, 256, name);
        ends = {pair.first.get(), pair.second.get()};
        owned_.push_back(std::move(pair.first));
        owned_.push_back(std::move(pair.second));
        return *ends.first;
      }
      return *ends.second;
    }
    if (b.kind == BusKind::serial) {
      sn::SerialConfig sc;
      sc.path = b.path;
      sc.baud = b.baud;
      sc.pace_baud = b.pace_baud;
      sc.rs485 = b.rs485;
      auto l = std::make_unique<sn::StreamLink>(io_, name, sc);
      streams_.push_back(l.get());
      owned_.push_back(std::move(l));
      return *owned_.back();
    }
    if (b.kind == BusKind::tcp) {
      // Connects (backing off up to 1 s between attempts) or listens and accepts one peer at a
      // time; a peer that goes away is reconnected, so either process may start first or
      // restart (sensornet's restart detection resynchronises the sequence numbers).
      sn::SerialConfig sc;
      sc.tcp = sn::TcpEndpoint{b.host, b.port, b.listen};
      sc.reconnect_period = std::chrono::milliseconds(20);
      auto l = std::make_unique<sn::StreamLink>(io_, name, sc);
      streams_.push_back(l.get());
      tcp_.push_back({l.get(), &b});
      owned_.push_back(std::move(l));
      return *owned_.back();
    }
    // can
    try {
      media_.push_back(std::make_unique<sn::SocketCanMedia>(io_, b.interface));
    } catch (const std::exception& e) {
      throw InputError("bus '" + name + "': " + e.what());
    }
    sn::CanLink::Config cc;
    cc.node = node_address.leaf();
    owned_.push_back(std::make_unique<sn::CanLink>(io_, name, *media_.back(), cc));
    return *owned_.back();
  }
  /// Starts every link, then waits for the TCP ones as a blocking connect did (a connecting
  /// side up to 10 s while its peer starts, a listening side up to 60 s for its peer), so the
  /// first frames are not published into a link that is still coming up.
  /// @throws InputError naming the bus and the reason when one does not come up.
  void start() {
    for (sn::StreamLink* s : streams_) s->start();
    for (const auto& [l, b] : tcp_) {
      const auto deadline = SteadyClock::now() + std::chrono::seconds(b->listen ? 60 : 10);
      while (l->state() != sn::LinkState::up && SteadyClock::now() < deadline && !stop_requested())
        io_.run_for(std::chrono::milliseconds(10));
      if (l->state() != sn::LinkState::up && !stop_requested())
        throw InputError("bus '" + b->name + "': " +
                         (b->listen ? "no peer connected to " : "cannot connect to ") + b->host +
                         ":" + std::to_string(b->port) + " (" + l->last_error().message() + ")");
    }
  }
  void stop() {
    for (sn::StreamLink* s : streams_) s->stop();
  }
  [[nodiscard]] std::vector<sn::Link*> all() const {
    std::vector<sn::Link*> v;
    for (const auto& l : owned_) v.push_back(l.get());
    return v;
  }

 private:
  asio::io_context& io_;
  const RobotConfig& c_;
  std::vector<std::unique_ptr<sn::CanMedia>> media_;
  std::vector<std::unique_ptr<sn::Link>> owned_;
  std::vector<sn::StreamLink*> streams_;
  std::vector<std::pair<sn::StreamLink*, const BusConfig*>> tcp_;
  std::map<std::string, std::pair<sn::Link*, sn::Link*>> loop_;
};

sn::NodeConfig node_config(const RobotConfig& c, const std::string& address,
                           double heartbeat_period_s) {
  sn::NodeConfig nc;
  nc.address = address_of(address);
  nc.heartbeat_period = std::chrono::milliseconds(std::llround(heartbeat_period_s * 1000));
  nc.liveness_timeout = std::chrono::milliseconds(
      std::max<long long>(350, std::llround(c.safety.heartbeat_stale_s * 1000)));
  nc.stale_after = std::chrono::microseconds(5'000'000);
  return nc;
}

class Runtime {
 public:
  Runtime(const RobotConfig& c, const RuntimeOptions& o, const RuntimeHooks& h, std::FILE* out)
      : c_(c),
        o_(o),
        h_(h),
        log_(out, o.json),
        links_(io_, c),
        audio_timer_(io_),
        tick_timer_(io_),
        odom_timer_(io_),
        stdin_(io_) {}

  int run() {
    install_stop_handler();
    build();
    t0_ = SteadyClock::now();
    emit("runtime", {{"event", "start"}, {"robot", c_.name}, {"address", c_.address}});
    if (telemetry_)
      emit("central", {{"event", "telemetry"},
                       {"bind", c_.central->telemetry_bind},
                       {"port", telemetry_->port()},
                       {"token", !c_.central->telemetry_token.empty()}});
    links_.start();
    if (hearing_bus_) hearing_bus_->start();
    if (motion_bus_) motion_bus_->start();
    if (central_bus_) central_bus_->start();
    if (motion_) {
      for (sn::Link* l : motion_bus_->links())
        if (l->state() == sn::LinkState::down) down_.insert(l);
      motion_->start(now());
      update_links_down();
      schedule_tick(1);
    }
    if (source_) {
      audio_t0_ = now();
      asio::post(io_, [this] { audio_step(); });
    }
    if (fleet_ && motion_) schedule_odom();
    if (o_.stdin_commands) start_stdin();
    auto guard = asio::make_work_guard(io_);
    while (!stop_requested()) {
      io_.run_for(std::chrono::milliseconds(20));
      const double t = now();
      if (o_.seconds > 0 && t >= o_.seconds) break;
      if (t >= end_at_) break;
      if (failed_) break;
    }
    // Stop: wheels to zero first, then let the last frames go out.
    stopping_ = true;  // no new audio blocks, no new frames to say
    const double t_end = now();
    if (motion_) motion_->shutdown(t_end);
    if (hearing_ && !input_ended_) hearing_->flush();
    tick_timer_.cancel();
    audio_timer_.cancel();
    odom_timer_.cancel();
    boost::system::error_code ignored;
    stdin_.close(ignored);
    io_.run_for(std::chrono::milliseconds(200));
    if (speaker_) {
      speaker_.reset();  // joins its thread (a frame playing ends first)
      io_.run_for(std::chrono::milliseconds(10));
    }
    if (link_) drain_link();
    summary(now());
    if (fleet_) fleet_->close(1.0);  // delivers the summary and the last events
    if (hearing_bus_) hearing_bus_->stop();
    if (motion_bus_) motion_bus_->stop();
    if (central_bus_) central_bus_->stop();
    links_.stop();
    io_.run_for(std::chrono::milliseconds(10));
    return failed_ ? kInputError : kOk;
  }

 private:
  [[nodiscard]] double now() const {
    return std::chrono::duration<double>(SteadyClock::now() - t0_).count();
  }
  /// One event: to the log, and to the fleet's bridges when there is a fleet. `telemetry`
  /// events (odometry, level, status) go to the log only with --log-telemetry.
  void emit(const char* node, json e, bool telemetry = false) {
    const double t = now();
    if (fleet_) {
      json f = e;
      f["t_s"] = round_to(t, 3);
      f["node"] = node;
      if (!fleet_->publish(f)) ++fleet_dropped_;
    }
    if (!telemetry || o_.log_telemetry) log_.emit(node, std::move(e), t);
  }

  void build() {
    if (c_.hearing) build_hearing();
    if (c_.motion) build_motion();
    if (c_.central && !c_.central->buses.empty()) build_central();
    if (c_.central && c_.central->telemetry_port >= 0) {
      try {
        sn::TelemetryOptions to;
        to.token = c_.central->telemetry_token;
        telemetry_ = std::make_unique<sn::TelemetryServer>(
            io_, c_.central->telemetry_bind, static_cast<std::uint16_t>(c_.central->telemetry_port),
            to);
      } catch (const std::exception& e) {
        throw InputError(std::string("central: telemetry server: ") + e.what());
      }
      if (hearing_bus_) telemetry_->attach(*hearing_bus_);
      if (motion_bus_) telemetry_->attach(*motion_bus_);
      if (central_bus_) telemetry_->attach(*central_bus_);
    }
    // The central log of a process without the motion node: the motion node's status as it
    // arrives over the bus, at each change (why the wheels stopped, seen from here).
    if (central_bus_)
      log_remote_status(*central_bus_);
    else if (c_.central && hearing_bus_ && !motion_bus_)
      log_remote_status(*hearing_bus_);
    if (c_.fleet) {
      // Last, so that its commands do not wait for the rest of the set-up (the simulated
      // audio's rendering). They arrive on the bridges' threads: posted to the loop
      // (asio::post is thread-safe), acted on there like the stdin commands.
      fleet_ = FleetClient::open(c_.fleet_json, c_.name, [this](const json& cmd) {
        asio::post(io_, [this, cmd] { fleet_command(cmd); });
      });
    }
  }

  void build_central() {
    const CentralNodeConfig& cc = *c_.central;
    central_bus_ = std::make_unique<sn::Node>(io_, node_config(c_, cc.address, 0.1));
    for (const std::string& b : cc.buses)
      central_bus_->add_link(links_.attach(b, central_bus_->address()));
    watch_links(*central_bus_, "central", false);
    central_bus_->on_peer([this](sn::Address a, bool alive) {
      emit("central", {{"event", "peer"}, {"address", a.to_string()}, {"alive", alive}});
    });
  }

  void log_remote_status(sn::Node& node) {
    node.subscribe(kSubjectMotionStatus,
                   [this](const sn::Delivery& d, std::span<const std::byte> p) {
                     const auto m = motion::decode_status(p);
                     if (!m) return;
                     if (have_remote_status_ && m->phase == remote_status_.phase &&
                         m->reason == remote_status_.reason)
                       return;
                     remote_status_ = *m;
                     have_remote_status_ = true;
                     emit("central", {{"event", "status"},
                                      {"from", d.src.to_string()},
                                      {"phase", motion::to_string(m->phase)},
                                      {"reason", motion::to_string(m->reason)},
                                      {"stopped", m->stopped}});
                   });
  }

  void watch_links(sn::Node& node, const char* name, bool is_motion) {
    node.on_link_state([this, name, is_motion](sn::Link& l, sn::LinkState s) {
      emit(name, {{"event", "link"}, {"bus", l.name()}, {"up", s == sn::LinkState::up}});
      if (is_motion && motion_) {
        if (s == sn::LinkState::down)
          down_.insert(&l);
        else
          down_.erase(&l);
        update_links_down();
      }
    });
  }
  void update_links_down() {
    motion_->on_links_down(static_cast<int>(down_.size()) + (hearing_dead_ ? 1 : 0), now());
  }

  void build_hearing() {
    const HearingNodeConfig& hc = *c_.hearing;
    hearing_bus_ =
        std::make_unique<sn::Node>(io_, node_config(c_, hc.address, hc.heartbeat_period_s));
    for (const std::string& b : hc.buses)
      hearing_bus_->add_link(links_.attach(b, hearing_bus_->address()));
    watch_links(*hearing_bus_, "hearing", false);
    hearing_bus_->on_peer([this](sn::Address a, bool alive) {
      emit("hearing", {{"event", "peer"}, {"address", a.to_string()}, {"alive", alive}});
    });
    publish_to_ = address_of(hc.publish_to);
    switch (c_.audio.source) {
      case AudioSource::file:
        try {
          source_ = std::make_unique<FileSource>(c_.audio.file, kAudioBlockFrames);
        } catch (const std::exception& e) {
          throw InputError("audio.file: " + std::string(e.what()));
        }
        break;
      case AudioSource::simulated:
        simulated_ = render_simulated(c_);
        source_ = std::make_unique<BufferSource>(simulated_, kAudioBlockFrames, 0, "simulated");
        break;
      case AudioSource::live:
        if (!h_.make_live_source)
          throw InputError(
              "audio.source: live capture is not in this build yet (use \"file\" or "
              "\"simulated\")");
        source_ = h_.make_live_source(c_);
        break;
    }
    if (source_->channels() != c_.array->size())
      throw InputError("audio: " + source_->name() + " has " + std::to_string(source_->channels()) +
                       " channels but the array has " + std::to_string(c_.array->size()) +
                       " microphones");
    rate_hz_ = source_->sample_rate_hz();
    hearing_ =
        std::make_unique<HearingNode>(phonemes::profile_by_name(c_.profile), rate_hz_, *c_.array,
                                      static_cast<std::uint8_t>(c_.phoneme_address));
    hearing_->attach_bus(*hearing_bus_, publish_to_);
    if (c_.link) build_link();
    hearing_->on_heard = [this](const HeardReport& r) {
      const phonemes::Frame& f = r.frame;
      json heard{{"event", "heard"},
                 {"from", f.from},
                 {"to", f.to},
                 {"ok", f.ok},
                 {"for_us", r.for_us},
                 {"text", std::string(f.text())},
                 {"start_s", round_to(f.start_s(), 3)},  // on the audio's sample clock
                 {"end_s", round_to(f.end_s(), 3)},
                 {"snr_db", round_to(f.snr_db, 1)}};
      if (link_) {
        // A link frame from or to us (or a broadcast) goes to the link, on its clock: the
        // sample clock mapped with the blocks' capture times. The line shows the message's text
        // (the link header is binary), its kind and id; "own": our speaker's (self-hearing).
        const std::uint8_t self = link_->config().address;
        const bool ours = f.from == self || f.to == self || f.to == phonemes::kBroadcast;
        const auto header =
            f.ok && !f.segment.segmented() ? phonemes::parse_link_header(f.text()) : std::nullopt;
        if (ours && header) {
          heard["text"] = std::string(header->text);
          heard["link"] = header->kind == phonemes::LinkKind::ack ? "ack" : "data";
          heard["id"] = header->message_id;
          if (f.from == self) heard["own"] = true;
          if (f.from == self && speaker_ && speaker_->busy()) {
            // Our own frame, heard before the speaker reported its airtime: on a loaded
            // machine the hearing can lag the sound by more than the link's self-hearing
            // window, so the link could not match it to the frame still "in the air". Held
            // until transmitted() has told the link when that frame went out.
            own_heard_.push_back({f, input_origin_s_ + f.end_s()});
          } else {
            link_->on_frame(f, input_origin_s_ + f.end_s());
          }
        }
      }
      emit("hearing", std::move(heard));
      if (r.bearing)
        emit("hearing", {{"event", "bearing"},
                         {"azimuth_deg", round_to(r.bearing->azimuth_robot_rad * kRadToDeg, 1)},
                         {"confidence", round_to(r.bearing->confidence, 2)},
                         {"track", r.bearing->track},
                         {"sent", r.bearing_bytes > 0}});
    };
  }

  void audio_step() {
    if (stop_requested() || input_ended_ || stopping_) return;
    if (!source_->ready()) {
      // A live device paces itself: poll its ring rather than block the bus and the ticks
      // while a hop fills (2 ms, a tenth of a 1024-frame hop at 48 kHz).
      audio_timer_.expires_after(std::chrono::milliseconds(2));
      audio_timer_.async_wait([this](const boost::system::error_code& ec) {
        if (!ec) audio_step();
      });
      return;
    }
    const audio::BlockView* b = nullptr;
    try {
      b = source_->next();
    } catch (const std::exception& e) {
      emit("hearing", {{"event", "error"}, {"what", e.what()}});
      failed_ = true;
      return;
    }
    if (!b) {
      end_of_input();
      return;
    }
    const double end_s =
        static_cast<double>(b->first_frame + static_cast<std::int64_t>(b->frames)) / rate_hz_;
    if (b->has_t0) {  // the block's capture time: the sample clock on the runtime's clock
      input_origin_s_ = std::chrono::duration<double>(b->t0 - t0_).count() -
                        static_cast<double>(b->first_frame) / rate_hz_;
      have_input_origin_ = true;
    } else if (!have_input_origin_) {  // no capture time: the first block arrived just now
      input_origin_s_ = now() - end_s;
      have_input_origin_ = true;
    }
    std::array<std::byte, kHearingClockWireSize> clk{};
    const std::size_t n = encode(HearingClock{end_s}, clk);
    (void)hearing_bus_->publish(kSubjectHearingClock, std::span<const std::byte>(clk.data(), n),
                                sn::PublishOptions{.dst = publish_to_});
    hearing_->process(*b);
    if (link_) link_turn();
    if (fleet_ || o_.log_telemetry) measure_level(*b);
    if (c_.audio.realtime && c_.audio.source != AudioSource::live) {
      // the next block is due when its last sample would have arrived from a device
      const double due = audio_t0_ + end_s + static_cast<double>(b->frames) / rate_hz_;
      audio_timer_.expires_at(t0_ + std::chrono::duration_cast<SteadyClock::duration>(
                                        std::chrono::duration<double>(due)));
      audio_timer_.async_wait([this](const boost::system::error_code& ec) {
        if (!ec) audio_step();
      });
    } else {
      asio::post(io_, [this] { audio_step(); });
    }
  }

  void build_link() {
    const phonemes::Profile profile = phonemes::profile_by_name(c_.profile);
    phonemes::LinkConfig lc;
    lc.address = static_cast<std::uint8_t>(c_.phoneme_address);
    lc.max_attempts = c_.link->max_attempts;
    lc.ack_timeout_s = c_.link->ack_timeout_s;
    lc.backoff_min_s = c_.link->backoff_min_s;
    lc.backoff_max_s = c_.link->backoff_max_s;
    // Retries of a message must be remembered as duplicates for as long as they may come.
    lc.duplicate_memory_s = std::max(
        lc.duplicate_memory_s, 2 * lc.max_attempts * (3.0 + lc.ack_timeout_s + lc.backoff_max_s));
    lc.seed = (static_cast<std::uint64_t>(std::random_device{}()) << 32) ^ std::random_device{}();
    try {
      link_ = std::make_unique<phonemes::Link>(profile, lc);
    } catch (const std::invalid_argument& e) {
      throw InputError("phonemes.link: " + std::string(e.what()));
    }
    // One channel, or two when the device takes no mono stream (as say --play opens it).
    audio::LiveConfig oc;
    oc.device = c_.audio.speaker_device == "default" ? std::string() : c_.audio.speaker_device;
    oc.channels = 1;
    oc.sample_rate_hz = rate_hz_;
    oc.latency_s = kSpeakerLatencyS;
    std::unique_ptr<audio::LiveOutput> out;
    try {
      try {
        out = std::make_unique<audio::LiveOutput>(oc);
      } catch (const audio::DeviceError&) {
        const auto d = audio::find_device(oc.device, false);
        if (!d || d->max_output_channels < 2) throw;
        oc.channels = 2;
        out = std::make_unique<audio::LiveOutput>(oc);
      }
    } catch (const std::exception& e) {
      throw InputError("audio.speaker: " + std::string(e.what()));
    }
    speaker_ = std::make_unique<Speaker>(
        std::move(out), profile,
        [this](SteadyClock::time_point start, SteadyClock::time_point end,
               const std::string& error) {
          asio::post(io_, [this, start, end, error] { spoken(start, end, error); });
        });
  }

  /// One turn of the link, after each block of audio: carrier sense from the hearing node's
  /// receiver, the timers, the next frame to say (if the speaker is free), the events.
  void link_turn() {
    const double t = now();
    link_->set_channel_busy(hearing_->receiver().in_reception(), t);
    if (speaker_ && !speaker_->busy() && !stop_requested() && !stopping_) {
      if (auto m = link_->poll(t)) {
        const auto h = phonemes::parse_link_header(m->text);
        speaking_ = {{"event", "speak"},
                     {"to", m->to},
                     {"link", h && h->kind == phonemes::LinkKind::ack ? "ack" : "data"},
                     {"id", h ? h->message_id : 0}};
        speaker_->say(*m);
      }
    }
    drain_link();
  }
  void spoken(SteadyClock::time_point start, SteadyClock::time_point end,
              const std::string& error) {
    const double a = std::chrono::duration<double>(start - t0_).count();
    const double b = std::chrono::duration<double>(end - t0_).count();
    link_->transmitted(a, b);
    for (const auto& [frame, heard_s] : own_heard_) link_->on_frame(frame, heard_s);
    own_heard_.clear();
    if (!speaker_) return;  // handled while stopping, after the speaker's thread was joined
    speaker_->done();
    if (!error.empty()) {
      emit("link", {{"event", "error"}, {"what", "speaker: " + error}});
      failed_ = true;
      return;
    }
    speaking_["airtime_s"] = round_to(b - a, 3);
    const audio::LiveCounters sc = speaker_->counters();
    if (const std::uint64_t u = sc.output_underflows + sc.output_overflows; u > speaker_xruns_) {
      speaking_["underflows"] = u - speaker_xruns_;  // gaps in the sound: it may be damaged
      speaker_xruns_ = u;
    }
    emit("link", speaking_);
    drain_link();
  }
  void drain_link() {
    while (const auto e = link_->next_event()) {
      json j{{"id", e->message_id}, {"text", e->text}};
      switch (e->kind) {
        case phonemes::LinkEventKind::received:
          j["event"] = "received";
          j["from"] = e->peer;
          break;
        case phonemes::LinkEventKind::delivered:
          j["event"] = "delivered";
          j["to"] = e->peer;
          j["attempts"] = e->attempts;
          break;
        case phonemes::LinkEventKind::failed:
          j["event"] = "failed";
          j["to"] = e->peer;
          j["attempts"] = e->attempts;
          break;
        case phonemes::LinkEventKind::sent:
          j["event"] = "sent";
          j["to"] = e->peer;
          break;
      }
      emit("link", std::move(j));
    }
  }
  /// Queues a message on the link ("say N text" on stdin, the fleet's say); a refusal is an
  /// event saying why (no link, too long, our own address, the queue full).
  bool link_send(int to, const std::string& text, const std::string& via) {
    if (!link_) {
      emit("link", {{"event", "refused"},
                    {"command", "say"},
                    {"via", via},
                    {"why", "no link: robot.json has no phonemes.link (docs/ROBOT.md)"}});
      return false;
    }
    try {
      const std::uint16_t id = link_->send(static_cast<std::uint8_t>(to), text, now());
      emit("link", {{"event", "say"}, {"to", to}, {"id", id}, {"text", text}, {"via", via}});
      return true;
    } catch (const std::exception& e) {
      emit(
          "link",
          {{"event", "refused"}, {"command", "say"}, {"via", via}, {"why", std::string(e.what())}});
      return false;
    }
  }

  /// The level of the hearing node's first microphone, for the fleet, every kLevelPeriodS.
  void measure_level(const audio::BlockView& b) {
    if (b.channel.empty()) return;
    const float* x = b.channel[0];
    for (std::size_t i = 0; i < b.frames; ++i) {
      const double v = x[i];
      level_sum_sq_ += v * v;
      level_peak_ = std::max(level_peak_, std::abs(v));
    }
    level_frames_ += b.frames;
    if (static_cast<double>(level_frames_) < kLevelPeriodS * rate_hz_) return;
    emit("hearing",
         {{"event", "level"},
          {"rms_dbfs", to_dbfs(level_sum_sq_ / static_cast<double>(level_frames_))},
          {"peak_dbfs", to_dbfs(level_peak_ * level_peak_)}},
         true);
    level_sum_sq_ = level_peak_ = 0;
    level_frames_ = 0;
  }

  void schedule_odom() {
    odom_timer_.expires_after(std::chrono::duration_cast<SteadyClock::duration>(
        std::chrono::duration<double>(1.0 / c_.fleet->odom_rate_hz)));
    odom_timer_.async_wait([this](const boost::system::error_code& ec) {
      if (ec) return;
      const motion::Pose& p = motion_->pose();
      if (std::isfinite(p.x_m) && std::isfinite(p.y_m) && std::isfinite(p.theta_rad))
        emit("motion",
             {{"event", "odom"},
              {"x_m", round_to(p.x_m, 4)},
              {"y_m", round_to(p.y_m, 4)},
              {"yaw_rad", round_to(p.theta_rad, 4)},
              {"v_m_s", round_to(motion_->body_speed_m_s(), 4)},
              {"omega_rad_s", round_to(motion_->body_turn_rad_s(), 4)}},
             true);
      // The wheel command as a body twist: what the DDS bridge's cmd_vel "publish" mode hands a
      // ROS 2 base (docs/FLEET.md); the wheels' last command, not their measured speed.
      const motion::WheelSpeeds& w = motion_->last_command();
      const double r = c_.wheels.wheel_radius_m, b = c_.wheels.half_track_m;
      if (std::isfinite(w.left_rad_s) && std::isfinite(w.right_rad_s))
        emit("motion",
             {{"event", "twist"},
              {"v_m_s", round_to(r * (w.left_rad_s + w.right_rad_s) / 2, 4)},
              {"omega_rad_s", round_to(r * (w.right_rad_s - w.left_rad_s) / (2 * b), 4)}},
             true);
      schedule_odom();
    });
  }

  /// A command from the fleet (on the loop): estop/reset as on stdin, say to the link, twist to
  /// teleop; goal is refused (this runtime plans no path to a pose yet: docs/ROBOT.md).
  void fleet_command(const json& j) {
    ++fleet_commands_;
    const std::string via = str_field(j, "via", "fleet");
    const auto cmd = fleet::command_from_json(j);
    auto refuse = [&](const std::string& what, const std::string& why) {
      ++fleet_refused_;
      emit("runtime", {{"event", "refused"}, {"command", what}, {"via", via}, {"why", why}});
    };
    if (!cmd) return refuse(str_field(j, "command", "?"), "not a fleet command");
    if (const auto* e = std::get_if<fleet::EStop>(&*cmd)) {
      operator_estop(e->engage, via);
    } else if (const auto* s = std::get_if<fleet::Say>(&*cmd)) {
      if (s->to < 0 || s->to > 254) return refuse("say", "to must be 0..254 (0: everyone)");
      if (!link_send(s->to == 0 ? phonemes::kBroadcast : s->to, s->text, via)) ++fleet_refused_;
    } else if (const auto* t = std::get_if<fleet::Twist>(&*cmd)) {
      if (!motion_) return refuse("twist", "no motion node in this process");
      if (c_.behaviour != BehaviourKind::teleop)
        return refuse("twist", std::string("behaviour is \"") +
                                   (c_.behaviour == BehaviourKind::seek ? "seek" : "idle") +
                                   "\": twist commands need \"teleop\"");
      (void)motion_->twist(t->v_m_s, t->omega_rad_s, now());
      ++fleet_twists_;
    } else {
      refuse("goal", "driving to a goal pose is not in this runtime yet (docs/ROBOT.md)");
    }
  }

  void end_of_input() {
    input_ended_ = true;
    hearing_->flush();
    const SourceCounters sc = source_->counters();
    json e{{"event", "end"},
           {"input", source_->name()},
           {"overflows", sc.overflows},
           {"underflows", sc.underflows},
           {"frames_lost", sc.frames_lost}};
    if (const std::string w = source_->warning(); !w.empty()) e["warning"] = w;
    emit("hearing", e);
    end_at_ = now() + kDrainS;
  }

  void build_motion() {
    const MotionNodeConfig& mc = *c_.motion;
    motion_bus_ = std::make_unique<sn::Node>(io_, node_config(c_, mc.address, 0.1));
    for (const std::string& b : mc.buses)
      motion_bus_->add_link(links_.attach(b, motion_bus_->address()));
    watch_links(*motion_bus_, "motion", true);
    hearing_address_ = address_of(mc.hearing);
    motion_bus_->on_peer([this](sn::Address a, bool alive) {
      emit("motion", {{"event", "peer"}, {"address", a.to_string()}, {"alive", alive}});
      if (a == hearing_address_) {
        hearing_dead_ = !alive;
        update_links_down();
      }
    });
    if (!h_.make_motor) throw InputError("motor.driver: no motor drivers in this build");
    driver_ = h_.make_motor(c_, io_);
    MotionControlOptions mo;
    mo.seek = c_.behaviour == BehaviourKind::seek;
    mo.teleop = c_.behaviour == BehaviourKind::teleop;
    mo.twist_valid_s = c_.teleop.twist_valid_s;
    mo.safety.watch_bearing = !mo.teleop;
    mo.seeking = c_.seek;
    mo.safety.bearing_stale_s = c_.safety.bearing_stale_s;
    mo.safety.heartbeat_stale_s = c_.safety.heartbeat_stale_s;
    mo.safety.watch_heartbeat = true;
    mo.control_period_s = c_.safety.control_period_s;
    mo.command_valid_s = c_.safety.command_valid_s;
    motion_ = std::make_unique<MotionControl>(mo, *driver_);
    motion_->on_event = [this](const json& e) {
      if (e.contains("source") && e["source"].is_number_unsigned()) {  // e-stop: its address
        json named = e;
        named["source"] = sn::Address{e["source"].get<std::uint32_t>()}.to_string();
        emit("motion", named);
      } else {
        emit("motion", e);
      }
    };
    motion_->publish = [this](std::uint16_t subject, std::span<const std::byte> payload) {
      if (motion_bus_->publish(subject, payload)) ++publish_errors_;
      if (subject == kSubjectMotionStatus && (fleet_ || o_.log_telemetry))
        if (const auto m = motion::decode_status(payload))
          emit("motion",
               {{"event", "status"},
                {"phase", motion::to_string(m->phase)},
                {"reason", motion::to_string(m->reason)},
                {"stopped", m->stopped},
                {"estop", m->estop_latched}},
               true);
    };
    motion_bus_->subscribe(
        kSubjectHearingClock, [this](const sn::Delivery& d, std::span<const std::byte> p) {
          const auto clk = decode_hearing_clock(p);
          if (!clk) return bad_payload("hearing_clock");
          const double t = now();
          clock_map_.heartbeat(t, static_cast<double>(d.age.count()) * 1e-6, clk->stream_s);
          motion_->on_heartbeat(t);
        });
    motion_bus_->subscribe(kSubjectBearing,
                           [this](const sn::Delivery&, std::span<const std::byte> p) {
                             const auto ev = direction::decode(p);
                             if (!ev) return bad_payload("bearing");
                             const double t = now();
                             const double local = clock_map_.to_local(ev->time_s(), t);
                             motion_->on_bearing(*ev, local, t);
                           });
    motion_bus_->subscribe(
        kSubjectHeard, [this](const sn::Delivery&, std::span<const std::byte> p) {
          const auto m = phonemes::decode(p);
          if (!m) return bad_payload("heard");
          const std::string_view text(m->text_bytes.data(), m->length);
          json e{{"event", "heard"}, {"from", m->from}, {"to", m->to}, {"text", std::string(text)}};
          if (const auto h = phonemes::parse_link_header(text)) {  // shown as the hearing's are
            e["text"] = std::string(h->text);
            e["link"] = h->kind == phonemes::LinkKind::ack ? "ack" : "data";
            e["id"] = h->message_id;
          }
          emit("motion", std::move(e));
        });
    motion_bus_->subscribe(kSubjectEStop,
                           [this](const sn::Delivery&, std::span<const std::byte> p) {
                             const auto m = motion::decode_estop(p);
                             if (!m) return bad_payload("estop");
                             motion_->on_estop(*m, now());
                           });
  }

  void bad_payload(const char* what) {
    emit("motion", {{"event", "bad_payload"}, {"subject", what}});
  }

  void schedule_tick(std::uint64_t k) {
    const double due = static_cast<double>(k) * c_.safety.control_period_s;
    tick_timer_.expires_at(t0_ + std::chrono::duration_cast<SteadyClock::duration>(
                                     std::chrono::duration<double>(due)));
    tick_timer_.async_wait([this, k](const boost::system::error_code& ec) {
      if (ec) return;
      motion_->tick(now());
      // late (a loaded machine): skip the missed ticks rather than bunch them
      const auto next =
          static_cast<std::uint64_t>(std::floor(now() / c_.safety.control_period_s)) + 1;
      schedule_tick(std::max(k + 1, next));
    });
  }

  void start_stdin() {
    if (c_.audio.source == AudioSource::file && c_.audio.file == "-" && c_.hearing) return;
    const int fd = ::dup(STDIN_FILENO);
    if (fd < 0) return;
    boost::system::error_code ec;
    stdin_.assign(fd, ec);  // a regular file or /dev/null cannot be waited on: no commands
    if (ec) {
      ::close(fd);
      return;
    }
    read_line();
  }
  void read_line() {
    asio::async_read_until(
        stdin_, stdin_buf_, '\n', [this](const boost::system::error_code& ec, std::size_t n) {
          if (ec) return;  // end of input: no more commands
          std::string line(asio::buffers_begin(stdin_buf_.data()),
                           asio::buffers_begin(stdin_buf_.data()) + static_cast<std::ptrdiff_t>(n));
          stdin_buf_.consume(n);
          while (!line.empty() && std::isspace(static_cast<unsigned char>(line.back())))
            line.pop_back();
          command(line);
          read_line();
        });
  }
  void command(const std::string& line) {
    if (line == "estop" || line == "reset") {
      operator_estop(line == "estop", "stdin");
    } else if (line == "quit") {
      request_stop();
    } else if (line.rfind("say ", 0) == 0) {
      // "say N text": N a phoneme address (255: everyone), the text the rest of the line
      const std::size_t sp = line.find(' ', 4);
      int to = -1;
      if (sp != std::string::npos && sp > 4 && sp - 4 <= 3 &&
          line.find_first_not_of("0123456789", 4) == sp)
        to = std::stoi(line.substr(4, sp - 4));
      if (to < 0 || to > 255 || sp + 1 >= line.size())
        emit("runtime", {{"event", "unknown_command"},
                         {"command", line},
                         {"why", "say takes an address 0..255 and a text: say 3 hello"}});
      else
        (void)link_send(to, line.substr(sp + 1), "stdin");
    } else if (!line.empty()) {
      emit("runtime", {{"event", "unknown_command"}, {"command", line}});
    }
  }
  void operator_estop(bool engage, const std::string& via) {
    {
      const std::string line = engage ? "estop" : "reset";
      motion::EStopMsg m;
      m.action = engage ? motion::EStopAction::engage : motion::EStopAction::reset;
      m.reason = motion::EStopReason::operator_request;
      m.source = address_of(c_.address).value;
      m.sequence = estop_seq_++;
      json cmd{{"event", "command"}, {"command", line}};
      if (via != "stdin") cmd["via"] = via;
      emit("runtime", cmd);
      if (motion_) {
        motion_->on_estop(m, now());
      } else if (hearing_bus_) {
        std::array<std::byte, motion::kEStopWireSize> b{};
        const std::size_t n = motion::encode(m, b);
        (void)hearing_bus_->publish(kSubjectEStop, std::span<const std::byte>(b.data(), n));
      }
    }
  }

  void summary(double t) {
    json e{{"event", "summary"}};
    if (motion_) {
      const MotionCounters& m = motion_->counters();
      e["motion"] = {{"bearings", m.bearings},
                     {"accepted", m.accepted},
                     {"commands", m.commands},
                     {"stops", m.stops},
                     {"estops", m.estops},
                     {"resets", m.resets},
                     {"reason", motion::to_string(motion_->stop_reason())},
                     {"x_m", round_to(motion_->pose().x_m, 3)},
                     {"y_m", round_to(motion_->pose().y_m, 3)}};
      const MotorDriverCounters d = driver_->counters();
      e["driver"] = {{"commands_sent", d.commands_sent},     {"stops", d.stops},
                     {"commands_failed", d.commands_failed}, {"readings", d.readings},
                     {"reads_failed", d.reads_failed},       {"fault", driver_->fault()}};
    }
    json links = json::array();
    for (sn::Link* l : links_.all()) {
      const sn::LinkCounters& lc = l->counters();
      links.push_back({{"bus", l->name()},
                       {"frames_tx", lc.frames_tx},
                       {"frames_rx", lc.frames_rx},
                       {"crc_errors", lc.crc_errors},
                       {"framing_errors", lc.framing_errors},
                       {"tx_dropped", lc.tx_dropped}});
    }
    e["links"] = links;
    e["publish_errors"] = publish_errors_;
    if (source_) {
      const SourceCounters sc = source_->counters();
      e["input"] = {{"overflows", sc.overflows},
                    {"underflows", sc.underflows},
                    {"frames_lost", sc.frames_lost}};
    }
    if (link_) {
      const phonemes::LinkCounters& k = link_->counters();
      e["link"] = {{"queued", k.messages_queued},
                   {"transmissions", k.transmissions},
                   {"retries", k.retries},
                   {"acks_sent", k.acks_sent},
                   {"acks_received", k.acks_received},
                   {"delivered", k.delivered},
                   {"failed", k.failed},
                   {"received", k.received},
                   {"duplicates", k.duplicates},
                   {"self_heard", k.self_heard},
                   {"deferred_busy", k.deferred_busy},
                   {"not_for_us", k.not_for_us},
                   {"refused", k.refused},
                   {"address_conflicts", k.address_conflicts},
                   {"broadcasts", k.broadcasts},
                   {"pending", link_->pending()},
                   {"speaker_underflows", speaker_xruns_}};
    }
    if (fleet_) {
      e["fleet"] = {{"commands", fleet_commands_},
                    {"refused", fleet_refused_},
                    {"twists", fleet_twists_},
                    {"publish_dropped", fleet_dropped_},
                    {"bridges", fleet_->counters()}};
    }
    (void)t;
    emit("runtime", e);
  }

  const RobotConfig& c_;
  RuntimeOptions o_;
  const RuntimeHooks& h_;
  EventLog log_;
  asio::io_context io_;
  Links links_;
  SteadyClock::time_point t0_ = SteadyClock::now();
  std::unique_ptr<sn::Node> hearing_bus_, motion_bus_, central_bus_;
  std::unique_ptr<sn::TelemetryServer> telemetry_;
  audio::Buffer simulated_;  // the simulated input, read by source_
  std::unique_ptr<BlockSource> source_;
  std::unique_ptr<HearingNode> hearing_;
  std::unique_ptr<MotorDriver> driver_;
  std::unique_ptr<MotionControl> motion_;
  asio::steady_timer audio_timer_, tick_timer_, odom_timer_;
  asio::posix::stream_descriptor stdin_;
  asio::streambuf stdin_buf_;
  sn::Address publish_to_{}, hearing_address_{};
  double rate_hz_ = 0, audio_t0_ = 0, end_at_ = kInf;
  StreamClockMap clock_map_;
  bool input_ended_ = false, failed_ = false, hearing_dead_ = false, have_remote_status_ = false;
  motion::MotionStatusMsg remote_status_;
  std::set<sn::Link*> down_;
  std::uint32_t estop_seq_ = 0;
  std::uint64_t publish_errors_ = 0;
  // the link layer (phonemes.link) and its speaker
  std::unique_ptr<phonemes::Link> link_;
  std::unique_ptr<Speaker> speaker_;
  json speaking_;  // the frame the speaker is saying, for its "speak" event
  std::vector<std::pair<phonemes::Frame, double>> own_heard_;  // heard while saying (above)
  std::uint64_t speaker_xruns_ = 0;
  double input_origin_s_ = 0;  // runtime time of the input's sample 0
  bool have_input_origin_ = false;
  bool stopping_ = false;  // the main loop ended
  // the fleet (robot.json "fleet"); destroyed before the loop it posts to
  std::unique_ptr<FleetClient> fleet_;
  std::uint64_t fleet_commands_ = 0, fleet_refused_ = 0, fleet_twists_ = 0, fleet_dropped_ = 0;
  double level_sum_sq_ = 0, level_peak_ = 0;
  std::size_t level_frames_ = 0;
};

}  // namespace

int run_robot(const RobotConfig& config, const RuntimeOptions& options, const RuntimeHooks& hooks,
              std::FILE* out) {
  Runtime rt(config, options, hooks, out);
  return rt.run();
}

int send_estop(const RobotConfig& c, bool engage, std::FILE* out) {
  asio::io_context io;
  Links links(io, c);
  const sn::Address self = address_of(c.address);
  std::set<std::string> buses;
  if (c.hearing) buses.insert(c.hearing->buses.begin(), c.hearing->buses.end());
  if (c.motion) buses.insert(c.motion->buses.begin(), c.motion->buses.end());
  if (c.central) buses.insert(c.central->buses.begin(), c.central->buses.end());
  // A sensornet Node of its own at the robot's address: its random boot id tells every
  // receiver that this is a new sender (sensornet's restart detection), so its sequence
  // numbers, from 0 as in every run, are never taken for the previous --estop's duplicates.
  sn::NodeConfig nc;
  nc.address = self;
  nc.heartbeat_period = std::chrono::milliseconds(0);  // a one-shot sender: no liveness
  sn::Node node(io, nc);
  std::vector<sn::Link*> out_links;
  for (const std::string& b : buses)
    if (c.bus(b)->kind != BusKind::loopback) {
      out_links.push_back(&links.attach(b, self));
      node.add_link(*out_links.back());
    }
  if (out_links.empty())
    throw InputError("--estop: the config's nodes attach no bus that leaves the process");
  links.start();
  node.start();
  auto any_up = [&] {
    for (sn::Link* l : out_links)
      if (l->state() == sn::LinkState::up) return true;
    return false;
  };
  const auto deadline = SteadyClock::now() + std::chrono::seconds(3);
  while (!any_up() && SteadyClock::now() < deadline) io.run_for(std::chrono::milliseconds(10));
  auto finish = [&] {
    node.stop();
    links.stop();
    io.run_for(std::chrono::milliseconds(10));
  };
  if (!any_up()) {
    finish();
    throw InputError("--estop: no bus link came up within 3 s");
  }
  motion::EStopMsg m;
  m.action = engage ? motion::EStopAction::engage : motion::EStopAction::reset;
  m.reason = motion::EStopReason::operator_request;
  m.source = self.value;
  std::array<std::byte, motion::kEStopWireSize> payload{};
  const std::size_t n = motion::encode(m, payload);
  const std::span<const std::byte> bytes(payload.data(), n);
  const char* what = engage ? "e-stop" : "reset";
  // The motion node's address, when the config names it (its own motion node, or the one its
  // hearing node publishes to): reliable, acknowledged by it or retried (sensornet's ack and
  // retries). Otherwise broadcast, three times.
  std::optional<sn::Address> motion_address;
  if (c.motion)
    motion_address = address_of(c.motion->address);
  else if (c.hearing)
    motion_address = address_of(c.hearing->publish_to);
  if (motion_address) {
    bool failed = false;
    node.on_delivery_failed([&](const sn::DeliveryFailure&) { failed = true; });
    sn::PublishOptions po;
    po.dst = *motion_address;
    po.reliable = true;
    po.max_retries = 10;
    po.ack_timeout = std::chrono::milliseconds(100);
    if (const std::error_code ec = node.publish(kSubjectEStop, bytes, po)) {
      finish();
      throw InputError(std::string("--estop: the message could not be sent: ") + ec.message());
    }
    const auto until = SteadyClock::now() + std::chrono::seconds(3);
    while (node.pending() > 0 && !failed && SteadyClock::now() < until)
      io.run_for(std::chrono::milliseconds(5));
    const bool acked = node.pending() == 0 && !failed;
    finish();
    if (!acked)
      throw InputError(std::string("--estop: no acknowledgement from the motion node ") +
                       motion_address->to_string() + " (" + std::to_string(po.max_retries) +
                       " retries)");
    std::fprintf(out, "%s acknowledged by %s (sent from %s)\n", what,
                 motion_address->to_string().c_str(), self.to_string().c_str());
    return kOk;
  }
  int sent = 0;
  for (int i = 0; i < 3; ++i) {
    if (!node.publish(kSubjectEStop, bytes)) ++sent;
    io.run_for(std::chrono::milliseconds(30));
  }
  io.run_for(std::chrono::milliseconds(100));
  finish();
  if (sent == 0) throw InputError("--estop: the message could not be sent");
  std::fprintf(out, "%s broadcast (%d frames) from %s\n", what, sent, self.to_string().c_str());
  return kOk;
}

}  // namespace argonaut::tools
