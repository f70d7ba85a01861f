#include "seek_world.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>
#include <stdexcept>

#include <argonaut/audio/channel_sim.hpp>
#include <argonaut/direction.hpp>
#include <argonaut/motion.hpp>
#include <argonaut/phonemes.hpp>
#include <argonaut/phonemes/wire.hpp>
#include <argonaut/sensornet/loopback.hpp>
#include <argonaut/sensornet/node.hpp>

#include "hearing_node.hpp"

namespace argonaut::tools {

namespace {

constexpr double kPi = 3.14159265358979323846;

std::string format(const char* fmt, auto... args) {
  char buf[512];
  std::snprintf(buf, sizeof buf, fmt, args...);
  return buf;
}

double deg(double rad) {
  return rad * 180.0 / kPi;
}

void validate(const WorldConfig& c) {
  auto inside = [&](double x, double y, const char* what) {
    if (!(x > 0.2 && x < c.room_x_m - 0.2 && y > 0.2 && y < c.room_y_m - 0.2))
      throw std::invalid_argument(
          format("%s must be inside the room, 0.2 m from the walls "
                 "(x in (0.2, %g), y in (0.2, %g) m), got (%g, %g)",
                 what, c.room_x_m - 0.2, c.room_y_m - 0.2, x, y));
  };
  auto in_range = [](double x, double lo, double hi, const char* what) {
    if (!(x >= lo && x <= hi))
      throw std::invalid_argument(format("%s must be in [%g, %g], got %g", what, lo, hi, x));
  };
  if (!(c.room_x_m > 1 && c.room_y_m > 1 && c.room_z_m > 1 && c.room_x_m <= 50 &&
        c.room_y_m <= 50 && c.room_z_m <= 20))
    throw std::invalid_argument("the room must be 1 to 50 m wide and 1 to 20 m high");
  if (!(c.rt60_s >= 0 && c.rt60_s <= 2)) throw std::invalid_argument("--rt60 must be in [0, 2] s");
  in_range(c.snr_db, -30, 120, "--snr (dB)");
  inside(c.caller_x_m, c.caller_y_m, "the caller (--source)");
  inside(c.start.x_m, c.start.y_m, "the robot (--start)");
  in_range(c.start.theta_rad, -100, 100, "the start heading (rad)");
  in_range(c.call_period_s, 0.5, 60, "the call period --period (s)");
  in_range(c.stop_distance_m, 0.05, 5, "the stop distance --stop (m)");
  in_range(c.fast_noise_deg, 0, 90, "--noise-deg");
  // Memory grows with the simulated time: ~7 kB/s of path and pose history, and without
  // --fast the microphones' audio timeline (4 channels x 48 kHz x 4 bytes = 768 kB/s).
  in_range(c.max_time_s, 0.1, c.fast ? 3600 : 120, "the time limit --max-time (s)");
  in_range(c.radius_error, -0.5, 0.5, "the wheel radius error");
  in_range(c.rate_hz, 8000, 96000, "the sample rate (Hz)");
  if (c.max_calls < 0) throw std::invalid_argument("the number of calls must be >= 0");
  if (std::hypot(c.caller_x_m - c.start.x_m, c.caller_y_m - c.start.y_m) <= c.stop_distance_m)
    throw std::invalid_argument("the robot starts within the stop distance of the caller");
}

}  // namespace

std::vector<audio::Vec3> mic_positions(const direction::ArrayGeometry& geo, const motion::Pose& p,
                                       double height) {
  std::vector<audio::Vec3> out;
  const double c = std::cos(p.theta_rad), s = std::sin(p.theta_rad);
  for (const audio::Vec3& m : geo.mics())
    out.push_back({p.x_m + c * m.x - s * m.y, p.y_m + s * m.x + c * m.y, height + m.z});
  return out;
}

namespace {

// The world in named steps: the scene (constructor), A's call schedule (call_if_due), B's ears
// for one control period (hear), one control tick of B's motion node and the plant (control),
// and the judge (judge_stop while running, finish at the end). run_world strings them together;
// the order of every step (and so of every random draw) is the one the results depend on.
class World {
 public:
  World(const WorldConfig& cfg, const std::function<void(const std::string&)>& log_fn)
      : cfg_(cfg),
        log_fn_(log_fn),
        fs_(cfg.rate_hz),
        profile_(phonemes::profile_by_name(cfg.profile)),
        geo_(direction::ArrayGeometry::square(cfg.array_side_m)),
        room_(room_config(cfg)),
        speaker_{cfg.caller_x_m, cfg.caller_y_m, cfg.speaker_height_m} {
    set_up_call();
    calibrate_level();
    set_up_bus();
    set_up_seeking();
    subscribe_motion();
    hear_frames();
    set_up_plant();
  }
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  /// One control period k: false once the world is over (time limit or the judge's verdict).
  bool tick(long k) {
    now_ = static_cast<double>(k) * static_cast<double>(hop_) / fs_;
    if (now_ > cfg_.max_time_s) {
      timed_out_ = true;
      return false;
    }
    call_if_due();
    hear();
    io_.poll();
    io_.restart();
    return control();
  }

  WorldResult finish(std::chrono::steady_clock::time_point wall0);

 private:
  static audio::RoomConfig room_config(const WorldConfig& c) {
    audio::RoomConfig rc;
    rc.size_m = {c.room_x_m, c.room_y_m, c.room_z_m};
    rc.rt60_s = c.rt60_s;
    rc.seed = c.seed;
    return rc;
  }

  void log(const std::string& s) const {
    if (log_fn_) log_fn_(s);
  }
  double dist_to_a(const motion::Pose& p) const {
    return std::hypot(cfg_.caller_x_m - p.x_m, cfg_.caller_y_m - p.y_m);
  }
  static motion::Pose pose_at(const std::vector<std::pair<double, motion::Pose>>& hist, double t) {
    auto it = std::lower_bound(hist.begin(), hist.end(), t,
                               [](const auto& a, double x) { return a.first < x; });
    if (it == hist.end()) return hist.back().second;
    return it->second;
  }

  // ---- the scene ------------------------------------------------------------------------
  void set_up_call() {
    phonemes::Message msg;
    msg.from = static_cast<std::uint8_t>(cfg_.from);
    msg.to = static_cast<std::uint8_t>(cfg_.to);
    msg.text = cfg_.text;
    call_ = phonemes::synthesize(profile_, msg, fs_);
    airtime_ = call_.duration_s();
    noise_sigma_ = std::sqrt(
        audio::noise_variance_for_snr(audio::active_power(call_.channel[0], fs_), cfg_.snr_db));
  }

  // B's calibration of A's voice: the level its array measures 1 m from A in the open (robots
  // of one team know each other's speaker level), so each bearing's level gives a rough range.
  void calibrate_level() {
    // 1 m from A toward the room's centre (A may stand 0.8 m from a wall), facing A
    const double to_c = std::atan2(cfg_.room_y_m / 2 - speaker_.y, cfg_.room_x_m / 2 - speaker_.x);
    const motion::Pose at{speaker_.x + std::cos(to_c), speaker_.y + std::sin(to_c), to_c + kPi};
    const audio::Buffer b =
        room_.render(call_, speaker_, mic_positions(geo_, at, cfg_.mic_height_m));
    direction::Cue cue;
    cue.first_frame = 0;
    cue.end_frame = static_cast<std::int64_t>(b.frames());
    cue.sample_rate_hz = fs_;
    cue.band_low_hz = profile_.band_low_hz();
    cue.band_high_hz = profile_.band_high_hz();
    if (auto e = direction::locate_cue(b, cue, geo_)) level_1m_db_ = e->level_db;
  }

  // B's on-board network: hearing node (1) -> motion-control node (2) over a loopback link.
  void set_up_bus() {
    links_ = sensornet::LoopbackLink::make_pair(io_, 64, "B-onboard");
    sensornet::NodeConfig hcfg;
    hcfg.address = sensornet::Address::node(1);
    hcfg.heartbeat_period = std::chrono::milliseconds(0);
    hcfg.stale_after = std::chrono::microseconds(5'000'000);
    sensornet::NodeConfig mcfg = hcfg;
    mcfg.address = sensornet::Address::node(2);
    motion_address_ = mcfg.address;
    hearing_bus_ = std::make_unique<sensornet::Node>(io_, hcfg);
    motion_bus_ = std::make_unique<sensornet::Node>(io_, mcfg);
    hearing_bus_->add_link(*links_.first);
    motion_bus_->add_link(*links_.second);
    hearing_bus_->start();
    motion_bus_->start();
    // The hearing node's clock is the simulation's: register ages in simulated seconds.
    hearing_ = std::make_unique<HearingNode>(
        profile_, fs_, geo_, static_cast<std::uint8_t>(cfg_.to), [this] { return now_; });
    hearing_->attach_bus(*hearing_bus_, motion_address_);
  }

  void set_up_seeking() {
    sc_.geometry = {0.05, 0.15};
    sc_.limits = {20};
    sc_.cruise_m_s = 0.3;
    sc_.stop_distance_m = cfg_.stop_distance_m;
    sc_.max_age_s = airtime_ + 1.5;  // a call's bearing is known only once the call has ended
    if (cfg_.ranging) sc_.source_level_db = level_1m_db_;
    seeker_ = std::make_unique<motion::SoundSeeking>(sc_);
    dt_ = sc_.control_period_s;
    hop_ = static_cast<std::size_t>(std::lround(dt_ * fs_));
  }

  // The motion node's side of the bus: messages are logged, bearings drive the seeker.
  void subscribe_motion() {
    motion_bus_->subscribe(
        kSubjectHeard, [this](const sensornet::Delivery& d, std::span<const std::byte> payload) {
          const auto m = phonemes::decode(payload);
          count_bus(d, payload);
          if (!m) {
            log("bus: undecodable message payload dropped");
            return;
          }
          log(format("bus: message -> motion (%zu bytes, %lld us): '%.*s' from %u", payload.size(),
                     static_cast<long long>(d.age.count()), static_cast<int>(m->length),
                     m->text_bytes.data(), m->from));
        });
    motion_bus_->subscribe(
        kSubjectBearing, [this](const sensornet::Delivery& d, std::span<const std::byte> payload) {
          const auto ev = direction::decode(payload);
          count_bus(d, payload);
          if (!ev) {
            log("bus: undecodable bearing payload dropped");
            return;
          }
          log(format("bus: bearing event -> motion (%zu bytes, %lld us)", payload.size(),
                     static_cast<long long>(d.age.count())));
          bearing_to_motion(*ev);
        });
  }

  void count_bus(const sensornet::Delivery& d, std::span<const std::byte> payload) {
    res_.bus_frames += 1;
    res_.bus_bytes += payload.size();
    res_.bus_max_latency_us = std::max(res_.bus_max_latency_us, static_cast<double>(d.age.count()));
  }

  void bearing_to_motion(const direction::BearingEvent& ev) {
    // The bearing is measured over the whole call: it belongs to B's pose at the call's middle
    // (B may have turned and driven since its first sample), not at the event's first frame.
    // (--fast's bearing model is instantaneous, at the call's start: its pose is the start's)
    const double mid_s = ev.time_s() + (cfg_.fast ? 0.0 : 0.5 * airtime_);
    const motion::Pose at = pose_at(odo_hist_, mid_s);
    if (seeker_->phase() == motion::SeekPhase::arrived) {
      // B stopped, yet A still calls: if A sounds farther than the stand-off (range from the
      // received level, calibrated 1 m from A in this room), seek again from here.
      const double range = std::pow(10.0, (level_1m_db_ - ev.level_db) / 20.0);
      // (the level reads high near A and saturates in the reverberant field far from it: 0.7 m
      // at 0.5 m, ~1 m at 0.7 m, 1.4-1.9 m beyond 2 m over the homing scenes; 0.8 m of margin)
      if (range > cfg_.stop_distance_m + 0.8) {
        log(format("t=%.2f s motion: A still calls, about %.1f m away by its level: seeking again",
                   now_, range));
        replans_before_restart_ += seeker_->counters().replans;
        seeker_ = std::make_unique<motion::SoundSeeking>(sc_);
        replans_seen_ = 0;
      } else {
        ++quiet_bearings_while_stopped_;
      }
    }
    (void)seeker_->update(ev, at, now_);
    const motion::Pose tr = pose_at(truth_hist_, mid_s);
    const double true_az = motion::wrap_angle_rad(
        std::atan2(cfg_.caller_y_m - tr.y_m, cfg_.caller_x_m - tr.x_m) - tr.theta_rad);
    res_.bearing_log.push_back(
        {now_, ev.time_s(), deg(ev.azimuth_robot_rad), static_cast<double>(ev.confidence),
         deg(true_az), tr, static_cast<double>(ev.level_db),
         std::pow(10.0, (level_1m_db_ - ev.level_db) / 20.0), dist_to_a(tr)});
    ++res_.bearings;
    if (seeker_->counters().replans != replans_seen_) {
      replans_seen_ = seeker_->counters().replans;
      if (auto e = seeker_->source_estimate())
        log(format("t=%.2f s motion: caller estimated at (%.2f, %.2f) m; new path, %.2f s", now_,
                   e->x_m, e->y_m, seeker_->plan().duration_s()));
    } else if (auto e = seeker_->source_estimate()) {
      log(format("t=%.2f s motion: caller estimated at (%.2f, %.2f) m, range sd %.2f m%s", now_,
                 e->x_m, e->y_m, seeker_->range_sigma_m(),
                 seeker_->fixed() ? "" : ": not fixed yet, steering"));
    }
  }

  // What B's hearing node reports for each frame (the log; the bus carries the events).
  void hear_frames() {
    hearing_->on_heard = [this](const HeardReport& r) {
      const phonemes::Frame& f = r.frame;
      if (!f.ok) {
        ++res_.messages_damaged;
        log(format("t=%.2f s B heard a damaged frame (SNR %.1f dB): ignored", now_,
                   static_cast<double>(f.snr_db)));
        return;
      }
      ++res_.messages_ok;
      const std::string text(f.text());
      const double said = said_at_.empty() ? 0 : said_at_.back();
      res_.messages.push_back(
          {said, now_, text, f.from, f.to, static_cast<double>(f.snr_db), true});
      if (!r.for_us) {
        log(format("t=%.2f s B heard '%s' from %u to %u: not for B", now_, text.c_str(), f.from,
                   f.to));
        return;
      }
      res_.decoded = true;
      if (r.bearing)
        log(format("t=%.2f s B heard '%s' from %u, SNR %.1f dB; bearing %.1f deg (conf %.2f)", now_,
                   text.c_str(), f.from, static_cast<double>(f.snr_db),
                   deg(r.bearing->azimuth_robot_rad), static_cast<double>(r.bearing->confidence)));
      else
        log(format("t=%.2f s B heard '%s' from %u, SNR %.1f dB; no bearing", now_, text.c_str(),
                   f.from, static_cast<double>(f.snr_db)));
    };
  }

  // The closed loop: commands -> wheels (right radius off by radius_error) -> truth; odometry
  // from the wheel angles with the nominal geometry.
  void set_up_plant() {
    truth_ = cfg_.start;
    odo_ = std::make_unique<motion::Odometry>(sc_.geometry, cfg_.start);
    odo_hist_ = {{0.0, cfg_.start}};
    truth_hist_ = {{0.0, cfg_.start}};
    res_.heard = audio::Buffer(geo_.size(), 0, fs_);
    rng_.seed(cfg_.seed * 7919 + 1);
    gauss_ = std::normal_distribution<float>(0.0f, static_cast<float>(noise_sigma_));
    // (a standard deviation of 0 is outside normal_distribution's domain: take 1e-9 deg)
    bearing_noise_ =
        std::normal_distribution<double>(0.0, std::max(cfg_.fast_noise_deg, 1e-9) * kPi / 180);
    ptr_.resize(geo_.size());
    next_call_ = cfg_.first_call_s;
    r_left_ = sc_.geometry.wheel_radius_m;
    r_right_ = sc_.geometry.wheel_radius_m * (1 + cfg_.radius_error);
    half_track_ = sc_.geometry.half_track_m;
  }

  // ---- the call schedule: A calls every call_period_s from first_call_s -------------------
  void call_if_due() {
    if (!(now_ >= next_call_ && (cfg_.max_calls == 0 || res_.calls < cfg_.max_calls))) return;
    ++res_.calls;
    said_at_.push_back(now_);
    log(format("t=%.2f s robot A says '%s' (from %d to %d, %.2f s of tones); B is %.2f m away",
               now_, cfg_.text.c_str(), cfg_.from, cfg_.to, airtime_, dist_to_a(truth_)));
    if (!cfg_.fast) {
      // Rendered from B's pose as A starts the call, with B's motion over the call (the wheel
      // command in force now, held: A is placed where it is in B's own frame at each instant,
      // around B's pose at the start, as multi_world does): a robot that turns or drives while
      // it listens hears the caller swing round, so a bearing belongs to the middle of the call.
      const std::vector<audio::Vec3> mics = mic_positions(geo_, truth_, cfg_.mic_height_m);
      audio::Buffer heard;
      if (wheels_.left_rad_s == 0 && wheels_.right_rad_s == 0) {
        heard = room_.render(call_, speaker_, mics);
      } else {
        std::vector<audio::Waypoint> path;
        for (double t = 0;; t += 0.05) {  // 50 ms: 15 mm at cruise (render_moving interpolates)
          const double tt = std::min(t, airtime_);
          const motion::Pose pl = motion::integrate_constant(
              {1.0, half_track_}, truth_,
              {r_left_ * wheels_.left_rad_s, r_right_ * wheels_.right_rad_s}, tt);
          const double turned = pl.theta_rad - truth_.theta_rad;
          const double c = std::cos(turned), sn = std::sin(turned);
          const double dx = speaker_.x - pl.x_m, dy = speaker_.y - pl.y_m;
          audio::Vec3 q = speaker_;
          q.x = std::clamp(truth_.x_m + c * dx + sn * dy, 0.05, cfg_.room_x_m - 0.05);
          q.y = std::clamp(truth_.y_m - sn * dx + c * dy, 0.05, cfg_.room_y_m - 0.05);
          path.push_back({tt, q});
          if (tt >= airtime_) break;
        }
        heard = room_.render_moving(call_, path, mics);
      }
      audio::mix_into(res_.heard, heard, static_cast<std::size_t>(std::llround(now_ * fs_)));
    } else {
      fast_due_.push_back(now_);
    }
    next_call_ += cfg_.call_period_s;
  }

  // ---- B's ears for one control period: the microphones' next hop (with the room's noise)
  // into the hearing node, or with --fast the bearing model for every call that has ended.
  void hear() {
    if (!cfg_.fast) {
      audio::Buffer& tl = res_.heard;
      const std::size_t need = fed_ + hop_;
      if (tl.frames() < need)
        for (auto& c : tl.channel) c.resize(need, 0.0f);
      for (auto& c : tl.channel)
        for (std::size_t i = fed_; i < need; ++i) c[i] += gauss_(rng_);
      for (std::size_t c = 0; c < ptr_.size(); ++c) ptr_[c] = tl.channel[c].data() + fed_;
      audio::BlockView v;
      v.channel = std::span<const float* const>(ptr_.data(), ptr_.size());
      v.frames = hop_;
      v.sample_rate_hz = fs_;
      v.first_frame = static_cast<std::int64_t>(fed_);
      fed_ = need;
      hearing_->process(v);
      return;
    }
    while (!fast_due_.empty() && now_ >= fast_due_.front() + airtime_) {
      const double t_ev = fast_due_.front();
      fast_due_.erase(fast_due_.begin());
      const motion::Pose tr = pose_at(truth_hist_, t_ev);
      direction::BearingEvent ev;
      ev.sample_rate_hz = fs_;
      ev.first_frame = static_cast<std::int64_t>(std::llround(t_ev * fs_));
      const double az =
          std::atan2(cfg_.caller_y_m - tr.y_m, cfg_.caller_x_m - tr.x_m) - tr.theta_rad;
      ev.azimuth_robot_rad = static_cast<float>(motion::wrap_angle_rad(az + bearing_noise_(rng_)));
      ev.azimuth_array_rad = ev.azimuth_robot_rad;
      ev.confidence = 0.9f;
      ev.track = static_cast<std::uint8_t>(cfg_.from);
      ev.level_db = static_cast<float>(level_1m_db_ - 20 * std::log10(dist_to_a(tr)));
      res_.decoded = true;
      log(format("t=%.2f s B's bearing model: %.1f deg (noise %.1f deg)", now_,
                 deg(ev.azimuth_robot_rad), cfg_.fast_noise_deg));
      std::array<std::byte, direction::kBearingWireSize> b{};
      const std::size_t n = direction::encode(ev, b);
      (void)hearing_bus_->publish(kSubjectBearing, std::span<const std::byte>(b.data(), n),
                                  sensornet::PublishOptions{.dst = motion_address_});
    }
  }

  // ---- one control tick: the seeker's command, the judge, then the plant ------------------
  bool control() {
    const motion::WheelCommand cmd = seeker_->step(odo_->pose(), now_);
    res_.path.push_back({now_, truth_, odo_->pose(), cmd.wheels.left_rad_s, cmd.wheels.right_rad_s,
                         static_cast<int>(seeker_->phase())});
    if (now_ >= next_progress_ && seeker_->phase() != motion::SeekPhase::waiting && !stopped_) {
      const motion::BodyVelocity bv = motion::forward_kinematics(sc_.geometry, cmd.wheels);
      log(format("t=%.2f s B drives: %.2f m to go (%.2f m from A), v %.2f m/s", now_,
                 std::max(0.0, dist_to_a(truth_) - cfg_.stop_distance_m), dist_to_a(truth_),
                 bv.v_m_s));
      next_progress_ = now_ + 2.0;
    }
    if (cmd.stop && !stopped_) {
      stopped_ = true;
      stopped_at_ = now_;
      quiet_bearings_while_stopped_ = 0;
      log(format("t=%.2f s B stops %.2f m from A (stop distance %.2f m); listening for A", now_,
                 dist_to_a(truth_), cfg_.stop_distance_m));
    } else if (!cmd.stop && stopped_) {
      stopped_ = false;
    }
    if (judge_stop()) return false;
    step_plant(cmd);
    return true;
  }

  void step_plant(const motion::WheelCommand& cmd) {
    const double wl = cmd.wheels.left_rad_s, wr = cmd.wheels.right_rad_s;
    wheels_ = cmd.wheels;
    const motion::Pose next =
        motion::integrate_constant({1.0, half_track_}, truth_, {r_left_ * wl, r_right_ * wr}, dt_);
    // B's bumper: its footprint does not enter a wall (the wheels slip; odometry still counts)
    const double rr = cfg_.robot_radius_m;
    if (next.x_m < rr || next.y_m < rr || next.x_m > cfg_.room_x_m - rr ||
        next.y_m > cfg_.room_y_m - rr) {
      if (!res_.bumped) log(format("t=%.2f s B's bumper meets a wall: it stops there", now_));
      res_.bumped = true;
    } else {
      truth_ = next;
    }
    phi_l_ += wl * dt_;
    phi_r_ += wr * dt_;
    odo_->update(phi_l_, phi_r_);
    odo_hist_.push_back({now_ + dt_, odo_->pose()});
    truth_hist_.push_back({now_ + dt_, truth_});
  }

  // ---- the judge, on the true pose: B must really be near A, not just believe it ----------
  bool near_enough() const {
    return std::abs(dist_to_a(truth_) - cfg_.stop_distance_m) <= cfg_.arrival_tolerance_m;
  }

  // Arrived: stopped, and the next call heard out without a reason to move again.
  bool judge_stop() {
    if (!(stopped_ && now_ > stopped_at_ + cfg_.call_period_s + airtime_ + 0.5)) return false;
    res_.arrived = near_enough();
    res_.time_s = stopped_at_;
    log(format(res_.arrived ? "t=%.2f s B arrived %.2f m from A"
                            : "t=%.2f s B gave up %.2f m from A: not there",
               stopped_at_, dist_to_a(truth_)));
    return true;
  }

  // The time limit fell inside the confirmation wait: B has stopped and A's calls heard since
  // gave no reason to move again. Judged on the true pose, as above.
  void judge_time_limit() {
    if (!(timed_out_ && stopped_ && quiet_bearings_while_stopped_ > 0)) return;
    res_.arrived = near_enough();
    res_.time_s = stopped_at_;
    log(format(res_.arrived
                   ? "t=%.2f s time limit: B stopped at t=%.2f s, %.2f m from A, and A's "
                     "calls since gave no reason to move: arrived"
                   : "t=%.2f s time limit: B stopped at t=%.2f s, %.2f m from A: not there",
               now_, stopped_at_, dist_to_a(truth_)));
  }

  const WorldConfig& cfg_;
  const std::function<void(const std::string&)>& log_fn_;
  WorldResult res_;
  const double fs_;
  const phonemes::Profile profile_;
  const direction::ArrayGeometry geo_;
  const audio::ShoeboxRoom room_;
  const audio::Vec3 speaker_;
  audio::Buffer call_;
  double airtime_ = 0, noise_sigma_ = 0, level_1m_db_ = 0;

  boost::asio::io_context io_;
  std::pair<std::unique_ptr<sensornet::LoopbackLink>, std::unique_ptr<sensornet::LoopbackLink>>
      links_;
  sensornet::Address motion_address_{};
  std::unique_ptr<sensornet::Node> hearing_bus_, motion_bus_;
  std::unique_ptr<HearingNode> hearing_;

  motion::SeekingConfig sc_;
  std::unique_ptr<motion::SoundSeeking> seeker_;
  int quiet_bearings_while_stopped_ = 0;  // bearings heard after stopping that gave no restart
  unsigned replans_before_restart_ = 0;   // re-plans of the seekers replaced by restarts
  unsigned replans_seen_ = 0;
  double dt_ = 0;
  std::size_t hop_ = 0;

  motion::Pose truth_{};
  std::unique_ptr<motion::Odometry> odo_;
  double phi_l_ = 0, phi_r_ = 0;
  std::vector<std::pair<double, motion::Pose>> odo_hist_, truth_hist_;
  double now_ = 0;
  std::vector<double> said_at_;
  std::mt19937_64 rng_;
  std::normal_distribution<float> gauss_;
  std::normal_distribution<double> bearing_noise_;
  std::vector<const float*> ptr_;
  std::size_t fed_ = 0;
  std::vector<double> fast_due_;  // --fast: calls whose bearing is due at the call's end
  double next_call_ = 0, next_progress_ = 0;
  double r_left_ = 0, r_right_ = 0, half_track_ = 0;
  motion::WheelSpeeds wheels_{};  // the command in force (a call is rendered with it held)
  bool stopped_ = false;
  double stopped_at_ = 0;
  bool timed_out_ = false;
};

WorldResult World::finish(std::chrono::steady_clock::time_point wall0) {
  if (!cfg_.fast) hearing_->flush();
  judge_time_limit();
  if (!res_.arrived) res_.time_s = now_;
  res_.final_distance_m = dist_to_a(truth_);
  if (auto e = seeker_->source_estimate()) {
    res_.estimate_x_m = e->x_m;
    res_.estimate_y_m = e->y_m;
  }
  res_.replans = replans_before_restart_ + seeker_->counters().replans;
  const auto& sc_c = seeker_->counters();
  res_.rejected_bearings = sc_c.stale + sc_c.low_confidence + sc_c.contradictory;
  res_.plan_failures = sc_c.plan_failures;
  if (!cfg_.keep_audio || cfg_.fast) res_.heard = audio::Buffer();
  res_.airtime_s = airtime_;
  res_.call_s = said_at_;
  hearing_bus_->stop();
  motion_bus_->stop();
  res_.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return std::move(res_);
}

}  // namespace

WorldResult run_world(const WorldConfig& cfg,
                      const std::function<void(const std::string&)>& log_fn) {
  validate(cfg);
  const auto wall0 = std::chrono::steady_clock::now();  // for WorldResult::wall_s only
  auto world = std::make_unique<World>(cfg, log_fn);
  for (long k = 0; world->tick(k); ++k) {
  }
  return world->finish(wall0);
}

WorldConfig homing_scene(std::uint64_t n) {
  std::mt19937_64 g(n);
  auto u = [&g](double lo, double hi) {  // 53 random bits, the same on every library
    return lo + (hi - lo) * static_cast<double>(g() >> 11) * 0x1.0p-53;
  };
  WorldConfig c;
  c.seed = n;
  c.room_x_m = u(5, 9), c.room_y_m = u(4, 7), c.room_z_m = u(2.5, 3.2);
  c.rt60_s = u(0.2, 0.6);
  c.snr_db = u(20, 30);
  c.call_period_s = 3;
  c.stop_distance_m = 0.5;
  constexpr double wall = 0.8;
  for (int tries = 0;; ++tries) {
    c.caller_x_m = u(wall, c.room_x_m - wall), c.caller_y_m = u(wall, c.room_y_m - wall);
    c.start.x_m = u(wall, c.room_x_m - wall), c.start.y_m = u(wall, c.room_y_m - wall);
    const double d = std::hypot(c.caller_x_m - c.start.x_m, c.caller_y_m - c.start.y_m);
    if ((d >= 2 && d <= 6) || tries > 10000) break;  // a 5 x 4 m room always has such pairs
  }
  c.start.theta_rad = u(-kPi, kPi);
  return c;
}

HomingMetrics homing_metrics(const WorldConfig& c, const WorldResult& r) {
  HomingMetrics m;
  if (r.path.empty()) return m;
  auto to_a = [&](const motion::Pose& p) {
    return std::hypot(c.caller_x_m - p.x_m, c.caller_y_m - p.y_m);
  };
  const motion::Pose& p0 = r.path.front().truth;
  m.start_distance_m = to_a(p0);
  m.final_error_m = std::abs(to_a(r.path.back().truth) - c.stop_distance_m);
  m.initial_turn_deg = std::abs(deg(motion::wrap_angle_rad(
      std::atan2(c.caller_y_m - p0.y_m, c.caller_x_m - p0.x_m) - p0.theta_rad)));
  m.min_wall_m = 1e9;
  m.min_caller_m = 1e9;
  for (std::size_t i = 0; i < r.path.size(); ++i) {
    const motion::Pose& p = r.path[i].truth;
    m.min_wall_m = std::min({m.min_wall_m, p.x_m, c.room_x_m - p.x_m, p.y_m, c.room_y_m - p.y_m});
    m.min_caller_m = std::min(m.min_caller_m, to_a(p));
    if (i == 0) continue;
    const motion::Pose& q = r.path[i - 1].truth;
    m.path_m += std::hypot(p.x_m - q.x_m, p.y_m - q.y_m);
    m.turning_deg += std::abs(deg(motion::wrap_angle_rad(p.theta_rad - q.theta_rad)));
  }
  const double to_drive = m.start_distance_m - c.stop_distance_m;
  m.path_ratio = m.path_m / to_drive;
  m.stopped = r.arrived;
  m.arrival_s = r.time_s;
  m.arrival_budget_s = to_drive / 0.3 + 2 * c.call_period_s;  // 0.3 m/s: the seeker's cruise
  if (!r.call_s.empty()) {
    const double heard_end = r.call_s.front() + r.airtime_s + m.start_distance_m / 343.0;
    for (const PathSample& s : r.path) {
      if (s.t_s < heard_end) continue;
      const double bearing = motion::wrap_angle_rad(
          std::atan2(c.caller_y_m - s.truth.y_m, c.caller_x_m - s.truth.x_m) - s.truth.theta_rad);
      const double turn = s.right_rad_s - s.left_rad_s, ahead = s.right_rad_s + s.left_rad_s;
      const bool toward = std::abs(bearing) < 10 * kPi / 180 ? ahead > 1e-3 : turn * bearing > 1e-3;
      if (toward) {
        m.latency_s = s.t_s - heard_end;
        break;
      }
    }
  }
  m.bumped = r.bumped;
  if (r.bumped) m.min_wall_m = std::min(m.min_wall_m, c.robot_radius_m - 1e-3);  // it touched
  m.straight = !r.bumped && m.path_ratio <= 1.3 && m.turning_deg <= m.initial_turn_deg + 180 &&
               m.min_wall_m >= c.robot_radius_m && r.arrived && m.arrival_s <= m.arrival_budget_s;
  return m;
}

// write_world_svg: world_svg.cpp

void write_path_csv(const std::string& path, const WorldResult& r) {
  std::ofstream o(path);
  if (!o) throw std::runtime_error(path + ": cannot write the CSV");
  o << "t_s,x_m,y_m,theta_rad,odo_x_m,odo_y_m,odo_theta_rad,left_rad_s,right_rad_s,phase\n";
  for (const PathSample& p : r.path)
    o << p.t_s << ',' << p.truth.x_m << ',' << p.truth.y_m << ',' << p.truth.theta_rad << ','
      << p.odometry.x_m << ',' << p.odometry.y_m << ',' << p.odometry.theta_rad << ','
      << p.left_rad_s << ',' << p.right_rad_s << ',' << p.phase << '\n';
  o.close();
  if (!o) throw std::runtime_error(path + ": cannot write the CSV");
}

}  // namespace argonaut::tools
