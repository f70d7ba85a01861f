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

std::vector<audio::Vec3> mic_positions(const direction::ArrayGeometry& geo, const motion::Pose& p,
                                       double height) {
  std::vector<audio::Vec3> out;
  const double c = std::cos(p.theta_rad), s = std::sin(p.theta_rad);
  for (const audio::Vec3& m : geo.mics())
    out.push_back({p.x_m + c * m.x - s * m.y, p.y_m + s * m.x + c * m.y, height + m.z});
  return out;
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

WorldResult run_world(const WorldConfig& cfg,
                      const std::function<void(const std::string&)>& log_fn) {
  validate(cfg);
  const auto wall0 = std::chrono::steady_clock::now();
  auto log = [&](const std::string& s) {
    if (log_fn) log_fn(s);
  };
  WorldResult res;
  const double fs = cfg.rate_hz;
  const phonemes::Profile profile = phonemes::profile_by_name(cfg.profile);
  direction::ArrayGeometry geo = direction::ArrayGeometry::square(cfg.array_side_m);

  audio::RoomConfig rc;
  rc.size_m = {cfg.room_x_m, cfg.room_y_m, cfg.room_z_m};
  rc.rt60_s = cfg.rt60_s;
  rc.seed = cfg.seed;
  const audio::ShoeboxRoom room(rc);
  const audio::Vec3 speaker{cfg.caller_x_m, cfg.caller_y_m, cfg.speaker_height_m};

  phonemes::Message msg;
  msg.from = static_cast<std::uint8_t>(cfg.from);
  msg.to = static_cast<std::uint8_t>(cfg.to);
  msg.text = cfg.text;
  const audio::Buffer call = phonemes::synthesize(profile, msg, fs);
  const double airtime = call.duration_s();
  const double noise_sigma = std::sqrt(
      audio::noise_variance_for_snr(audio::active_power(call.channel[0], fs), cfg.snr_db));

  // B's calibration of A's voice: the level its array measures 1 m from A in the open (robots
  // of one team know each other's speaker level), so each bearing's level gives a rough range.
  double level_1m_db = 0;
  {
    const motion::Pose at{speaker.x, speaker.y - 1.0, kPi / 2};
    const audio::Buffer b = room.render(call, speaker, mic_positions(geo, at, cfg.mic_height_m));
    direction::Cue cue;
    cue.first_frame = 0;
    cue.end_frame = static_cast<std::int64_t>(b.frames());
    cue.sample_rate_hz = fs;
    cue.band_low_hz = profile.band_low_hz();
    cue.band_high_hz = profile.band_high_hz();
    if (auto e = direction::locate_cue(b, cue, geo)) level_1m_db = e->level_db;
  }

  // B's on-board network: hearing node (1) -> motion-control node (2) over a loopback link.
  boost::asio::io_context io;
  auto links = sensornet::LoopbackLink::make_pair(io, 64, "B-onboard");
  sensornet::NodeConfig hcfg;
  hcfg.address = sensornet::Address::node(1);
  hcfg.heartbeat_period = std::chrono::milliseconds(0);
  hcfg.stale_after = std::chrono::microseconds(5'000'000);
  sensornet::NodeConfig mcfg = hcfg;
  mcfg.address = sensornet::Address::node(2);
  sensornet::Node hearing_bus(io, hcfg), motion_bus(io, mcfg);
  hearing_bus.add_link(*links.first);
  motion_bus.add_link(*links.second);
  hearing_bus.start();
  motion_bus.start();

  HearingNode hearing(profile, fs, geo, static_cast<std::uint8_t>(cfg.to));
  hearing.attach_bus(hearing_bus, mcfg.address);

  motion::SeekingConfig sc;
  sc.geometry = {0.05, 0.15};
  sc.limits = {20};
  sc.cruise_m_s = 0.3;
  sc.stop_distance_m = cfg.stop_distance_m;
  sc.max_age_s = airtime + 1.5;  // a call's bearing is known only once the call has ended
  if (cfg.ranging) sc.source_level_db = level_1m_db;
  auto seeker = std::make_unique<motion::SoundSeeking>(sc);
  int restarts = 0;
  int quiet_bearings_while_stopped = 0;
  unsigned replans_before_restart = 0;  // re-plans of the seekers replaced by restarts  // bearings heard after stopping that gave no restart
  const double dt = sc.control_period_s;
  const auto hop = static_cast<std::size_t>(std::lround(dt * fs));

  // the closed loop: commands -> wheels (right radius off by radius_error) -> truth; odometry
  // from the wheel angles with the nominal geometry
  motion::Pose truth = cfg.start;
  motion::Odometry odo(sc.geometry, cfg.start);
  double phi_l = 0, phi_r = 0;
  std::vector<std::pair<double, motion::Pose>> odo_hist{{0.0, cfg.start}};
  auto odo_at = [&](double t) {
    auto it = std::lower_bound(odo_hist.begin(), odo_hist.end(), t,
                               [](const auto& a, double x) { return a.first < x; });
    if (it == odo_hist.end()) return odo_hist.back().second;
    return it->second;
  };
  auto truth_hist = std::vector<std::pair<double, motion::Pose>>{{0.0, cfg.start}};
  auto truth_at = [&](double t) {
    auto it = std::lower_bound(truth_hist.begin(), truth_hist.end(), t,
                               [](const auto& a, double x) { return a.first < x; });
    if (it == truth_hist.end()) return truth_hist.back().second;
    return it->second;
  };
  double now = 0;
  auto dist_to_a = [&](const motion::Pose& p) {
    return std::hypot(cfg.caller_x_m - p.x_m, cfg.caller_y_m - p.y_m);
  };

  std::vector<double> said_at;
  motion_bus.subscribe(kSubjectHeard, [&](const sensornet::Delivery& d,
                                          std::span<const std::byte> payload) {
    const auto m = phonemes::decode(payload);
    res.bus_frames += 1;
    res.bus_bytes += payload.size();
    res.bus_max_latency_us = std::max(res.bus_max_latency_us, static_cast<double>(d.age.count()));
    if (!m) {
      log("bus: undecodable message payload dropped");
      return;
    }
    log(format("bus: message -> motion (%zu bytes, %lld us): '%.*s' from %u", payload.size(),
               static_cast<long long>(d.age.count()), static_cast<int>(m->length),
               m->text_bytes.data(), m->from));
  });
  unsigned replans_seen = 0;
  motion_bus.subscribe(kSubjectBearing, [&](const sensornet::Delivery& d,
                                            std::span<const std::byte> payload) {
    const auto ev = direction::decode(payload);
    res.bus_frames += 1;
    res.bus_bytes += payload.size();
    res.bus_max_latency_us = std::max(res.bus_max_latency_us, static_cast<double>(d.age.count()));
    if (!ev) {
      log("bus: undecodable bearing payload dropped");
      return;
    }
    log(format("bus: bearing event -> motion (%zu bytes, %lld us)", payload.size(),
               static_cast<long long>(d.age.count())));
    const motion::Pose at = odo_at(ev->time_s());
    if (seeker->phase() == motion::SeekPhase::arrived) {
      // B stopped, yet A still calls: if A sounds farther than the stand-off (range from the
      // received level, calibrated 1 m from A in this room), seek again from here.
      const double range = std::pow(10.0, (level_1m_db - ev->level_db) / 20.0);
      if (range > cfg.stop_distance_m + 0.4) {
        ++restarts;
        log(format("t=%.2f s motion: A still calls, about %.1f m away by its level: seeking again",
                   now, range));
        replans_before_restart += seeker->counters().replans;
        seeker = std::make_unique<motion::SoundSeeking>(sc);
        replans_seen = 0;
      } else {
        ++quiet_bearings_while_stopped;
      }
    }
    (void)seeker->update(*ev, at, now);
    const motion::Pose tr = truth_at(ev->time_s());
    const double true_az = motion::wrap_angle_rad(
        std::atan2(cfg.caller_y_m - tr.y_m, cfg.caller_x_m - tr.x_m) - tr.theta_rad);
    res.bearing_log.push_back({now, ev->time_s(), deg(ev->azimuth_robot_rad),
                               static_cast<double>(ev->confidence), deg(true_az), tr});
    ++res.bearings;
    if (seeker->counters().replans != replans_seen) {
      replans_seen = seeker->counters().replans;
      if (auto e = seeker->source_estimate())
        log(format("t=%.2f s motion: caller estimated at (%.2f, %.2f) m; new path, %.2f s", now,
                   e->x_m, e->y_m, seeker->plan().duration_s()));
    }
  });

  hearing.on_heard = [&](const HeardReport& r) {
    const phonemes::Frame& f = r.frame;
    if (!f.ok) {
      ++res.messages_damaged;
      log(format("t=%.2f s B heard a damaged frame (SNR %.1f dB): ignored", now,
                 static_cast<double>(f.snr_db)));
      return;
    }
    ++res.messages_ok;
    const std::string text(f.text());
    const double said = said_at.empty() ? 0 : said_at.back();
    res.messages.push_back({said, now, text, f.from, f.to, static_cast<double>(f.snr_db), true});
    if (!r.for_us) {
      log(format("t=%.2f s B heard '%s' from %u to %u: not for B", now, text.c_str(), f.from,
                 f.to));
      return;
    }
    res.decoded = true;
    if (r.bearing)
      log(format("t=%.2f s B heard '%s' from %u, SNR %.1f dB; bearing %.1f deg (conf %.2f)", now,
                 text.c_str(), f.from, static_cast<double>(f.snr_db),
                 deg(r.bearing->azimuth_robot_rad), static_cast<double>(r.bearing->confidence)));
    else
      log(format("t=%.2f s B heard '%s' from %u, SNR %.1f dB; no bearing", now, text.c_str(),
                 f.from, static_cast<double>(f.snr_db)));
  };

  audio::Buffer& tl = res.heard;
  tl = audio::Buffer(geo.size(), 0, fs);
  std::mt19937_64 rng(cfg.seed * 7919 + 1);
  std::normal_distribution<float> gauss(0.0f, static_cast<float>(noise_sigma));
  // (a standard deviation of 0 is outside normal_distribution's domain: take 1e-9 deg)
  std::normal_distribution<double> bearing_noise(0.0,
                                                 std::max(cfg.fast_noise_deg, 1e-9) * kPi / 180);
  std::vector<const float*> ptr(geo.size());
  std::size_t fed = 0;
  std::vector<double> fast_due;  // --fast: calls whose bearing is due at the call's end
  double next_call = cfg.first_call_s, next_progress = 0;
  motion::WheelCommand cmd{};
  const double r_left = sc.geometry.wheel_radius_m;
  const double r_right = sc.geometry.wheel_radius_m * (1 + cfg.radius_error);
  const double a = sc.geometry.half_track_m;
  bool stopped = false;
  double stopped_at = 0;
  bool timed_out = false;

  for (long k = 0;; ++k) {
    now = static_cast<double>(k) * static_cast<double>(hop) / fs;
    if (now > cfg.max_time_s) {
      timed_out = true;
      break;
    }
    if (now >= next_call && (cfg.max_calls == 0 || res.calls < cfg.max_calls)) {
      ++res.calls;
      said_at.push_back(now);
      log(format("t=%.2f s robot A says '%s' (from %d to %d, %.2f s of tones); B is %.2f m away",
                 now, cfg.text.c_str(), cfg.from, cfg.to, airtime, dist_to_a(truth)));
      if (!cfg.fast) {
        const audio::Buffer heard =
            room.render(call, speaker, mic_positions(geo, truth, cfg.mic_height_m));
        audio::mix_into(tl, heard, static_cast<std::size_t>(std::llround(now * fs)));
      } else {
        fast_due.push_back(now);
      }
      next_call += cfg.call_period_s;
    }
    if (!cfg.fast) {
      const std::size_t need = fed + hop;
      if (tl.frames() < need)
        for (auto& c : tl.channel) c.resize(need, 0.0f);
      for (auto& c : tl.channel)
        for (std::size_t i = fed; i < need; ++i) c[i] += gauss(rng);
      for (std::size_t c = 0; c < ptr.size(); ++c) ptr[c] = tl.channel[c].data() + fed;
      audio::BlockView v;
      v.channel = std::span<const float* const>(ptr.data(), ptr.size());
      v.frames = hop;
      v.sample_rate_hz = fs;
      v.first_frame = static_cast<std::int64_t>(fed);
      fed = need;
      hearing.process(v);
    } else {
      while (!fast_due.empty() && now >= fast_due.front() + airtime) {
        const double t_ev = fast_due.front();
        fast_due.erase(fast_due.begin());
        const motion::Pose tr = truth_at(t_ev);
        direction::BearingEvent ev;
        ev.sample_rate_hz = fs;
        ev.first_frame = static_cast<std::int64_t>(std::llround(t_ev * fs));
        const double az =
            std::atan2(cfg.caller_y_m - tr.y_m, cfg.caller_x_m - tr.x_m) - tr.theta_rad;
        ev.azimuth_robot_rad = static_cast<float>(motion::wrap_angle_rad(az + bearing_noise(rng)));
        ev.azimuth_array_rad = ev.azimuth_robot_rad;
        ev.confidence = 0.9f;
        ev.track = static_cast<std::uint8_t>(cfg.from);
        ev.level_db = static_cast<float>(level_1m_db - 20 * std::log10(dist_to_a(tr)));
        res.decoded = true;
        log(format("t=%.2f s B's bearing model: %.1f deg (noise %.1f deg)", now,
                   deg(ev.azimuth_robot_rad), cfg.fast_noise_deg));
        std::array<std::byte, direction::kBearingWireSize> b{};
        const std::size_t n = direction::encode(ev, b);
        (void)hearing_bus.publish(kSubjectBearing, std::span<const std::byte>(b.data(), n),
                                  sensornet::PublishOptions{.dst = mcfg.address});
      }
    }
    io.poll();
    io.restart();

    cmd = seeker->step(odo.pose(), now);
    res.path.push_back({now, truth, odo.pose(), cmd.wheels.left_rad_s, cmd.wheels.right_rad_s,
                        static_cast<int>(seeker->phase())});
    if (now >= next_progress && seeker->phase() != motion::SeekPhase::waiting && !stopped) {
      const motion::BodyVelocity bv = motion::forward_kinematics(sc.geometry, cmd.wheels);
      log(format("t=%.2f s B drives: %.2f m to go (%.2f m from A), v %.2f m/s", now,
                 std::max(0.0, dist_to_a(truth) - cfg.stop_distance_m), dist_to_a(truth),
                 bv.v_m_s));
      next_progress = now + 2.0;
    }
    if (cmd.stop && !stopped) {
      stopped = true;
      stopped_at = now;
      quiet_bearings_while_stopped = 0;
      log(format("t=%.2f s B stops %.2f m from A (stop distance %.2f m); listening for A", now,
                 dist_to_a(truth), cfg.stop_distance_m));
    } else if (!cmd.stop && stopped) {
      stopped = false;
    }
    // arrived: stopped, and the next call heard out without a reason to move again
    if (stopped && now > stopped_at + cfg.call_period_s + airtime + 0.5) {
      // the simulation's judge: B must really be near A, not just believe it
      res.arrived = std::abs(dist_to_a(truth) - cfg.stop_distance_m) <= cfg.arrival_tolerance_m;
      res.time_s = stopped_at;
      log(format(res.arrived ? "t=%.2f s B arrived %.2f m from A"
                             : "t=%.2f s B gave up %.2f m from A: not there",
                 stopped_at, dist_to_a(truth)));
      break;
    }
    // plant
    const double wl = cmd.wheels.left_rad_s, wr = cmd.wheels.right_rad_s;
    truth = motion::integrate_constant({1.0, a}, truth, {r_left * wl, r_right * wr}, dt);
    phi_l += wl * dt;
    phi_r += wr * dt;
    odo.update(phi_l, phi_r);
    odo_hist.push_back({now + dt, odo.pose()});
    truth_hist.push_back({now + dt, truth});
  }
  if (!cfg.fast) hearing.flush();
  // The time limit fell inside the confirmation wait: B has stopped and A's calls heard since
  // gave no reason to move again. Judge on the true pose, as above.
  if (timed_out && stopped && quiet_bearings_while_stopped > 0) {
    res.arrived = std::abs(dist_to_a(truth) - cfg.stop_distance_m) <= cfg.arrival_tolerance_m;
    res.time_s = stopped_at;
    log(format(res.arrived ? "t=%.2f s time limit: B stopped at t=%.2f s, %.2f m from A, and A's "
                             "calls since gave no reason to move: arrived"
                           : "t=%.2f s time limit: B stopped at t=%.2f s, %.2f m from A: not there",
               now, stopped_at, dist_to_a(truth)));
  }
  if (!res.arrived) res.time_s = now;
  res.final_distance_m = dist_to_a(truth);
  if (auto e = seeker->source_estimate()) {
    res.estimate_x_m = e->x_m;
    res.estimate_y_m = e->y_m;
  }
  res.replans = replans_before_restart + seeker->counters().replans;
  const auto& sc_c = seeker->counters();
  res.rejected_bearings = sc_c.stale + sc_c.low_confidence + sc_c.contradictory;
  if (!cfg.keep_audio || cfg.fast) res.heard = audio::Buffer();
  hearing_bus.stop();
  motion_bus.stop();
  res.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return res;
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
