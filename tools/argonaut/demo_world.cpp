#include "demo_world.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <memory>
#include <stdexcept>

#include <argonaut/motion.hpp>
#include <argonaut/phonemes.hpp>

namespace argonaut::tools {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr std::size_t kA = 0, kB = 1;
constexpr std::uint8_t kAddrA = 1, kAddrB = 2;
// A robot's or a cart's body: a disc of this radius around its axle midpoint (as drawn).
constexpr double kBodyRadiusM = 0.18;
// Stage 5: B's odometry must put it this close to its start (its controller's own accuracy;
// the true miss adds the odometry's drift, judged by home_tolerance_m).
constexpr double kOdometryHomeM = 0.15;
// Stage 5 begins with B backing straight away from A by this much (by its odometry): stage 3
// may leave it as near as 0.1 m (stop 0.5 m - the judge's 0.4 m), two bodies need 0.36 m, and
// the way out passes A at about sin(60 deg) of the gap, with the error of B's estimate of A.
constexpr double kBackOffM = 0.4;

std::string format(const char* fmt, auto... args) {
  char buf[600];
  std::snprintf(buf, sizeof buf, fmt, args...);
  return buf;
}

double deg(double rad) {
  return rad * 180.0 / kPi;
}

void in_range(double x, double lo, double hi, const char* what) {
  if (!(x >= lo && x <= hi))
    throw std::invalid_argument(format("%s must be in [%g, %g], got %g", what, lo, hi, x));
}

double distance_to_polyline(double x, double y, const std::vector<motion::Point>& line) {
  double best = 1e300;
  for (std::size_t i = 0; i + 1 < line.size(); ++i) {
    const double ax = line[i].x_m, ay = line[i].y_m;
    const double dx = line[i + 1].x_m - ax, dy = line[i + 1].y_m - ay;
    const double l2 = dx * dx + dy * dy;
    const double u = l2 > 0 ? std::clamp(((x - ax) * dx + (y - ay) * dy) / l2, 0.0, 1.0) : 0.0;
    best = std::min(best, std::hypot(x - ax - u * dx, y - ay - u * dy));
  }
  if (line.size() == 1) best = std::hypot(x - line[0].x_m, y - line[0].y_m);
  return best;
}

enum class Stage { call, answer, homing, arrival, home, done };

const char* const kCall = "B, come here";
const char* const kAnswer = "A, coming";
const char* const kHoming = "B, come to me";
const char* const kArrived = "A, I am beside you";

}  // namespace

void DemoConfig::validate() const {
  in_range(rt60_s, 0, 2, "--rt60 (s)");
  in_range(snr_db, -30, 100, "--snr (dB)");
  in_range(call_period_s, 1, 30, "--period (s)");
  in_range(stop_distance_m, 0.2, 3, "--stop (m)");
  in_range(arrival_tolerance_m, 0.05, 2, "the arrival tolerance (m)");
  in_range(home_tolerance_m, 0.05, 2, "the home tolerance (m)");
  in_range(max_time_s, 1, 300, "--max-time (s)");
  if (carts > 20) throw std::invalid_argument("at most 20 carts");
  if (std::hypot(a.x_m - b.x_m, a.y_m - b.y_m) <= stop_distance_m + 0.2)
    throw std::invalid_argument("B starts within the stop distance of A (plus 0.2 m)");
}

DemoResult run_demo_world(
    const DemoConfig& cfg, const std::function<void(const std::string&)>& log_fn, bool verbose,
    const std::function<void(std::size_t, const audio::BlockView&)>& on_audio) {
  cfg.validate();
  const auto wall0 = std::chrono::steady_clock::now();
  auto log = [&](const std::string& s) {
    if (log_fn) log_fn(s);
  };
  MultiWorldConfig wc;
  wc.room_x_m = cfg.room_x_m;
  wc.room_y_m = cfg.room_y_m;
  wc.room_z_m = cfg.room_z_m;
  wc.rt60_s = cfg.rt60_s;
  wc.snr_db = cfg.snr_db;
  wc.seed = cfg.seed;
  wc.profile = cfg.profile;
  wc.robots = {{"A", kAddrA, cfg.a}, {"B", kAddrB, cfg.b}};
  MultiWorld w(wc);
  const char* names[] = {"A", "B"};
  DemoResult res;

  Stage stage = Stage::call;
  std::deque<std::pair<std::size_t, phonemes::LinkEvent>> events;
  w.on_audio = on_audio;
  w.on_link_event = [&](std::size_t i, const phonemes::LinkEvent& e) {
    events.emplace_back(i, e);
    if (!verbose) return;
    static const char* kinds[] = {"received", "delivered", "failed", "sent"};
    const auto k = static_cast<std::size_t>(e.kind);
    log(format("t=%.2f s %s's link: %s '%s' (%s %u, id %u, %d attempt(s))", e.time_s, names[i],
               k < 4 ? kinds[k] : "event", e.text.c_str(),
               e.kind == phonemes::LinkEventKind::received ? "from" : "to", e.peer, e.message_id,
               e.attempts));
  };
  w.on_utterance = [&](const Utterance& u) {
    if (!verbose) return;
    log(format("t=%.2f s %s speaks to %u: %.2f s of tones", u.start_s, names[u.robot], u.message.to,
               u.end_s - u.start_s));
  };

  // Stage 3's seeker on B's bearings of A.
  motion::SeekingConfig sc;
  sc.geometry = wc.geometry;
  sc.limits = {20};
  sc.cruise_m_s = 0.3;
  sc.stop_distance_m = cfg.stop_distance_m;
  sc.control_period_s = wc.control_period_s;
  // A call's bearing is known once the call has been heard out (its airtime with the link
  // header, 8 bytes of room) and decoded.
  sc.max_age_s = phonemes::airtime_s(w.profile(), std::string(kHoming).size() + 8) + 1.5;
  std::unique_ptr<motion::SoundSeeking> seeker;
  bool seek_moved = false;
  double last_az_a = 0;  // the latest bearing of A that B heard (robot frame)
  // Bearing-only triangulation can stop short (docs/MOTION.md): once stopped, B listens to the
  // next call, and if A's level says it is still farther than the stand-off, seeks again from
  // there (as seek_world does). The level at 1 m is calibrated in the same room.
  bool stopped = false;
  double stopped_at = 0;
  int restarts = 0;
  constexpr int kMaxRestarts = 4;
  std::optional<double> level_after_stop;
  phonemes::Message calibration;
  calibration.from = kAddrA;
  calibration.to = kAddrB;
  calibration.text = kHoming;
  const std::optional<double> level_1m_db = w.calibrate_level_db(kA, calibration, 1.0);
  w.on_heard = [&](std::size_t i, const HeardEvent& ev) {
    if (i != kB || !ev.frame.ok || ev.frame.from != kAddrA) return;
    if (!ev.where.bearing) {
      if (verbose) log(format("t=%.2f s B heard A: no bearing", w.now_s()));
      return;
    }
    const direction::BearingEvent& be = *ev.where.bearing;
    // The bearing is measured over the whole frame: it belongs to B's pose at the frame's
    // middle (B turns and drives while it listens), not at its first sample.
    const double mid_s = ev.cue.sample_rate_hz > 0
                             ? 0.5 * static_cast<double>(ev.cue.first_frame + ev.cue.end_frame) /
                                   ev.cue.sample_rate_hz
                             : be.time_s();
    const motion::Pose tr = w.truth_at(kB, mid_s);
    const double true_az =
        motion::wrap_angle_rad(std::atan2(cfg.a.y_m - tr.y_m, cfg.a.x_m - tr.x_m) - tr.theta_rad);
    res.bearings.push_back({w.now_s(), be.time_s(), deg(be.azimuth_robot_rad), deg(true_az),
                            static_cast<double>(be.confidence), tr});
    if (verbose)
      log(format("t=%.2f s B heard A (SNR %.1f dB): bearing %.1f deg (true %.1f, conf %.2f)",
                 w.now_s(), static_cast<double>(ev.frame.snr_db), deg(be.azimuth_robot_rad),
                 deg(true_az), static_cast<double>(be.confidence)));
    last_az_a = be.azimuth_robot_rad;
    if (stage != Stage::homing || !seeker) return;
    if (stopped && be.time_s() > stopped_at) level_after_stop = be.level_db;
    (void)seeker->update(be, w.odometry_at(kB, mid_s), w.now_s());
  };

  auto finish_stage = [&](const char* name, bool ok, const std::string& what) {
    const int n = static_cast<int>(res.stages.size()) + 1;
    DemoStage s{name, ok, w.now_s(),
                format("stage %d of 5 %s (t=%.1f s): %s", n, ok ? "ok" : "FAILED", w.now_s(),
                       what.c_str())};
    log(s.line);
    res.stages.push_back(std::move(s));
  };

  // Per stage: what has happened.
  std::uint16_t msg_id = 0;
  bool sent = false, acked = false, heard_by_peer = false, failed = false;
  int attempts = 0, heard_count = 0;
  double heard_at = 0, next_call = 0, stage_t0 = 0;
  auto reset = [&] {
    sent = acked = heard_by_peer = failed = false;
    attempts = heard_count = 0;
    stage_t0 = w.now_s();
  };
  // One acknowledged message from `from` to `to` with `text`: true once settled (delivered and
  // heard, or failed).
  auto exchange = [&](std::size_t from, std::size_t to, const char* text) {
    if (!sent) {
      msg_id = w.link(from).send(to == kA ? kAddrA : kAddrB, text, w.now_s());
      sent = true;
    }
    for (const auto& [i, e] : events) {
      if (i == from && e.message_id == msg_id && e.kind == phonemes::LinkEventKind::delivered) {
        acked = true;
        attempts = e.attempts;
      } else if (i == from && e.message_id == msg_id && e.kind == phonemes::LinkEventKind::failed) {
        failed = true;
        attempts = e.attempts;
      } else if (i == to && e.kind == phonemes::LinkEventKind::received && e.text == text) {
        heard_by_peer = true;
        ++heard_count;
        heard_at = e.time_s;
      }
    }
    return failed || (acked && heard_by_peer);
  };
  auto exchange_line = [&](const char* who, const char* to, const char* text) {
    if (failed)
      return format("%s's '%s' to %s: no acknowledgement after %d attempt(s)%s", who, text, to,
                    attempts, heard_by_peer ? " (yet it was heard)" : "");
    return format(
        "%s says '%s' to %s; %s heard it at t=%.1f s%s, acknowledged after %d "
        "attempt(s)",
        who, text, to, to, heard_at, heard_count > 1 ? " (more than once!)" : "", attempts);
  };
  auto exchange_ok = [&] { return !failed && acked && heard_count == 1; };

  // Stage 5.
  motion::PathPlan home_plan;
  std::unique_ptr<motion::TrackingController> tracker;
  double home_t0 = 0, path_t0 = 0, turn_to = 0, turn_sign = 1;
  bool turning = false, backing = false;
  motion::Pose back_from{};
  std::vector<motion::Point> lead_path;

  const double first_call_s = 0.5;
  while (stage != Stage::done) {
    if (w.now_s() > cfg.max_time_s) {
      const char* names_of[] = {"call", "answer", "homing", "arrival", "home"};
      finish_stage(names_of[static_cast<int>(stage)], false,
                   format("the time limit (%.0f s of simulated time) came first", cfg.max_time_s));
      break;
    }
    try {
      w.step();
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error(std::string("the world failed: ") + e.what());
    }
    const double now = w.now_s();
    if (auto bump = w.bumped_at_s(kB)) {
      // B must never drive into a wall: the world's bumper stopped it; the stage fails.
      w.command(kB, {});
      const char* names_of[] = {"call", "answer", "homing", "arrival", "home"};
      const motion::Pose p = w.pose(kB);
      finish_stage(names_of[static_cast<int>(stage)], false,
                   format("B's bumper met a wall at t=%.1f s at (%.2f, %.2f) m: it stopped there",
                          *bump, p.x_m, p.y_m));
      break;
    }
    switch (stage) {
      case Stage::call:
        if (now < first_call_s) break;
        if (exchange(kA, kB, kCall)) {
          finish_stage("call", exchange_ok(), exchange_line("A", "B", kCall));
          stage = exchange_ok() ? Stage::answer : Stage::done;
          reset();
        }
        break;
      case Stage::answer:
        if (exchange(kB, kA, kAnswer)) {
          finish_stage("answer", exchange_ok(), exchange_line("B", "A", kAnswer));
          stage = exchange_ok() ? Stage::homing : Stage::done;
          reset();
          seeker = std::make_unique<motion::SoundSeeking>(sc);
          next_call = now + 0.5;
        }
        break;
      case Stage::homing: {
        if (now >= next_call) {
          (void)w.link(kA).send(phonemes::kBroadcast, kHoming, now);
          next_call += cfg.call_period_s;
        }
        const motion::WheelCommand cmd = seeker->step(w.odometry(kB), now);
        w.command(kB, cmd.wheels);
        if (!cmd.stop) seek_moved = true;
        if (!stopped && seek_moved && cmd.stop && seeker->phase() == motion::SeekPhase::arrived) {
          stopped = true;
          stopped_at = now;
          level_after_stop.reset();
          if (verbose)
            log(format("t=%.2f s B stops %.2f m from A; listening for A's next call", now,
                       std::hypot(cfg.a.x_m - w.pose(kB).x_m, cfg.a.y_m - w.pose(kB).y_m)));
        }
        if (stopped && level_after_stop && level_1m_db) {
          const double range_m = std::pow(10.0, (*level_1m_db - *level_after_stop) / 20.0);
          level_after_stop.reset();
          // A stop on fewer than three bearings is no fix (two rays always cross, near B
          // too): seek again whatever the level says (demo seed 15 stopped 4 m short on two,
          // and one level reading said near).
          const bool on_two = seeker->counters().accepted < 3;
          if ((range_m > cfg.stop_distance_m + 0.4 || on_two) && restarts < kMaxRestarts) {
            ++restarts;
            if (verbose)
              log(
                  format("t=%.2f s B: A still calls, about %.1f m away by its level: seeking "
                         "again",
                         now, range_m));
            seeker = std::make_unique<motion::SoundSeeking>(sc);
            stopped = seek_moved = false;
            break;
          }
          stopped_at = -1e9;  // heard out: judge now
        }
        const double wait_s = cfg.call_period_s + sc.max_age_s + 1.0;
        if (stopped && now > stopped_at + wait_s && seeker->counters().accepted < 3 &&
            restarts < kMaxRestarts) {
          // heard out with no call since, and the stop was on fewer than three bearings: no
          // fix, seek again (as above)
          ++restarts;
          if (verbose)
            log(format("t=%.2f s B: stopped on %u bearing(s): seeking again", now,
                       seeker->counters().accepted));
          seeker = std::make_unique<motion::SoundSeeking>(sc);
          stopped = seek_moved = false;
          break;
        }
        if (stopped && now > stopped_at + wait_s) {
          w.command(kB, {});
          const motion::Pose p = w.pose(kB);
          res.final_distance_m = std::hypot(cfg.a.x_m - p.x_m, cfg.a.y_m - p.y_m);
          const bool ok =
              std::abs(res.final_distance_m - cfg.stop_distance_m) <= cfg.arrival_tolerance_m;
          const auto n_bearings = static_cast<std::size_t>(
              std::count_if(res.bearings.begin(), res.bearings.end(),
                            [&](const BearingLog& b) { return b.t_s >= stage_t0; }));
          finish_stage("homing", ok,
                       format("B drove to A on %zu bearing(s) of A's calls and stopped %.2f m "
                              "from A (stop distance %.2f m) after %.1f s%s",
                              n_bearings, res.final_distance_m, cfg.stop_distance_m, now - stage_t0,
                              restarts > 0 ? format(" (%d restart(s))", restarts).c_str() : ""));
          if (auto e = seeker->source_estimate()) {
            res.estimate_x_m = e->x_m;
            res.estimate_y_m = e->y_m;
          }
          stage = ok ? Stage::arrival : Stage::done;
          reset();
        }
        break;
      }
      case Stage::arrival:
        if (exchange(kB, kA, kArrived)) {
          finish_stage("arrival", exchange_ok(),
                       exchange_ok()
                           ? format("B says '%s'; A heard it at t=%.1f s and acknowledged "
                                    "(after %d attempt(s))",
                                    kArrived, heard_at, attempts)
                           : exchange_line("B", "A", kArrived));
          stage = exchange_ok() ? Stage::home : Stage::done;
          reset();
          if (stage == Stage::home) {
            // B faces A, as near as stage 3's judge lets it stop (0.1 m for the default stop of
            // 0.5 m) and its estimate of A cannot tell how near (the estimate is what it
            // stopped by): it backs straight away first, kBackOffM along its own approach,
            // the way it came (free of walls), so that the turn and the train have room.
            backing = true;
            back_from = w.odometry(kB);
            home_t0 = now;
            if (verbose) log(format("t=%.2f s B backs away from A by %.2f m", now, kBackOffM));
          }
        }
        break;
      case Stage::home: {
        if (backing) {
          const motion::Pose o = w.odometry(kB);
          if (std::hypot(o.x_m - back_from.x_m, o.y_m - back_from.y_m) < kBackOffM) {
            w.command(kB, motion::inverse_kinematics(wc.geometry, {-0.15, 0.0}));
            break;
          }
          backing = false;
          w.command(kB, {});
          {
            // Then it turns on the spot to face across A's direction, on the side
            // of its start (driving forward from facing A would run into it), then follows a
            // planned path home.
            // Where A is: B's estimate of it (triangulated from the bearings of the approach,
            // in B's odometry frame, so consistent with B's pose however far the odometry has
            // drifted), else the last bearing (a bearing heard from 0.3 m is off by up to 50
            // degrees: the near field). B turns until A is 60 degrees off its nose on the far
            // side from its start: the carts hitched straight behind then point away from A
            // (A in B's front half) with room for a 30 degree error, and B's way forward bends
            // away from A toward the start. Where the start is, only the odometry knows.
            const motion::Pose from = w.odometry(kB);
            const double to_start = std::atan2(cfg.b.y_m - from.y_m, cfg.b.x_m - from.x_m);
            const double a_dir = res.estimate_x_m ? std::atan2(*res.estimate_y_m - from.y_m,
                                                               *res.estimate_x_m - from.x_m)
                                                  : from.theta_rad + last_az_a;
            const double side = motion::wrap_angle_rad(to_start - a_dir) >= 0 ? 1 : -1;
            turn_to = motion::wrap_angle_rad(a_dir + side * kPi / 3);
            // The carts are hitched straight behind B, a train of carts x 0.4 m: near a wall
            // (A may stand 1.5 m from two), the heading above can put them into it. Of the
            // headings that keep A at least 60 degrees off the nose, the one nearest it whose
            // train line keeps a body and 0.15 m from every wall and two bodies from A (as B
            // knows them: the room's size and its estimate of A, in its odometry frame).
            const motion::TrainGeometry hitch{wc.geometry, cfg.carts + 1};
            const double train_m =
                static_cast<double>(cfg.carts) * (hitch.hinge_behind_m + hitch.axle_behind_hinge_m);
            const double ax = res.estimate_x_m
                                  ? *res.estimate_x_m
                                  : from.x_m + std::cos(a_dir) * (cfg.stop_distance_m + kBackOffM);
            const double ay = res.estimate_y_m
                                  ? *res.estimate_y_m
                                  : from.y_m + std::sin(a_dir) * (cfg.stop_distance_m + kBackOffM);
            auto clear = [&](double th) {
              if (std::abs(motion::wrap_angle_rad(a_dir - th)) < kPi / 3 - 1e-9) return false;
              for (double d = 0; d <= train_m + 1e-9; d += 0.1) {
                const double x = from.x_m - d * std::cos(th), y = from.y_m - d * std::sin(th);
                const double wall = std::min({x, y, cfg.room_x_m - x, cfg.room_y_m - y});
                if (wall < kBodyRadiusM + 0.15) return false;
                if (d > 0 && std::hypot(x - ax, y - ay) < 2 * kBodyRadiusM + 0.05) return false;
              }
              return true;
            };
            for (int k = 0; k <= 36; ++k) {
              const double d1 = turn_to + k * kPi / 36, d2 = turn_to - k * kPi / 36;
              if (clear(d1)) {
                turn_to = motion::wrap_angle_rad(d1);
                break;
              }
              if (clear(d2)) {
                turn_to = motion::wrap_angle_rad(d2);
                break;
              }
            }
            turn_sign = motion::wrap_angle_rad(turn_to - from.theta_rad) >= 0 ? 1 : -1;
            turning = true;
            if (verbose)
              log(format("t=%.2f s B turns on the spot to leave A 60 degrees off its nose", now));
          }
        }
        if (turning) {
          const double err = motion::wrap_angle_rad(turn_to - w.odometry(kB).theta_rad);
          if (std::abs(err) > 0.02) {
            const double omega = turn_sign * std::clamp(std::abs(err) * 2.0, 0.1, 0.8);
            w.command(kB, motion::inverse_kinematics(wc.geometry, {0.0, omega}));
            break;
          }
          turning = false;
          w.command(kB, {});
          // Turned to leave, B hitches the carts: straight behind it, so along the circle
          // around A rather than toward it.
          motion::TrainGeometry tg;
          tg.drive = wc.geometry;
          tg.carts = cfg.carts + 1;
          w.attach_train(kB, tg);
          res.home_start_sample = w.track(kB).size() - 1;
          const motion::Pose from = w.odometry(kB);
          const motion::Pose goal{cfg.b.x_m, cfg.b.y_m,
                                  std::atan2(cfg.b.y_m - from.y_m, cfg.b.x_m - from.x_m)};
          motion::SolverOptions opt;
          opt.limits = sc.limits;
          home_plan = motion::plan_through(wc.geometry, from, {}, std::span(&goal, 1), 0.25, opt);
          if (!home_plan.ok()) {
            finish_stage("home", false,
                         format("no path home: %s", motion::to_string(home_plan.reason)));
            stage = Stage::done;
            break;
          }
          tracker = std::make_unique<motion::TrackingController>(
              wc.geometry, sc.limits, motion::ControllerConfig{}, wc.control_period_s);
          path_t0 = now;
          if (verbose)
            log(
                format("t=%.2f s B has turned (%.1f s) and hitched %zu cart(s); a %.1f s path "
                       "home",
                       now, now - home_t0, cfg.carts, home_plan.trajectory.duration_s()));
        }
        const double t = now - path_t0;
        const motion::WheelCommand cmd = tracker->step(home_plan.trajectory, t, w.odometry(kB));
        w.command(kB, cmd.stop ? motion::WheelSpeeds{} : cmd.wheels);
        if (t > home_plan.trajectory.duration_s() + 0.5) {
          w.command(kB, {});
          const motion::Pose p = w.pose(kB);
          res.home_miss_m = std::hypot(cfg.b.x_m - p.x_m, cfg.b.y_m - p.y_m);
          // B's path, from the end of the train as it was hitched (straight behind B) on.
          const auto& hitched = w.train_track(kB).front();
          for (std::size_t c = hitched.size(); c-- > 1;)
            lead_path.push_back({hitched[c].x_m, hitched[c].y_m});
          const auto& tr = w.track(kB);
          for (std::size_t k = res.home_start_sample; k < tr.size(); ++k)
            lead_path.push_back({tr[k].truth.x_m, tr[k].truth.y_m});
          for (const auto& carts : w.train_track(kB))
            for (std::size_t c = 1; c < carts.size(); ++c)
              res.max_offtrack_m = std::max(
                  res.max_offtrack_m, distance_to_polyline(carts[c].x_m, carts[c].y_m, lead_path));
          // Clearances on the true poses, over the whole stage: B and every cart from A (two
          // bodies of kBodyRadiusM) and from the walls.
          res.min_clearance_a_m = 1e9;
          res.min_wall_clearance_m = 1e9;
          for (const auto& carts : w.train_track(kB))
            for (const motion::Pose& q : carts) {
              res.min_clearance_a_m =
                  std::min(res.min_clearance_a_m, std::hypot(q.x_m - cfg.a.x_m, q.y_m - cfg.a.y_m));
              res.min_wall_clearance_m = std::min({res.min_wall_clearance_m, q.x_m, q.y_m,
                                                   cfg.room_x_m - q.x_m, cfg.room_y_m - q.y_m});
            }
          const motion::Pose po = w.odometry(kB);
          res.home_odometry_miss_m = std::hypot(cfg.b.x_m - po.x_m, cfg.b.y_m - po.y_m);
          // The way home must not run into A: no closer than two bodies, or than B stood
          // when the stage began if stage 3 (whose judge allows it) left it closer.
          const double start_gap =
              std::hypot(cfg.a.x_m - hitched.front().x_m, cfg.a.y_m - hitched.front().y_m);
          const bool ok = res.home_miss_m <= cfg.home_tolerance_m &&
                          res.home_odometry_miss_m <= kOdometryHomeM &&
                          res.min_clearance_a_m >= std::min(2 * kBodyRadiusM, start_gap) - 0.01 &&
                          res.min_wall_clearance_m >= kBodyRadiusM;
          finish_stage("home", ok,
                       format("B towed %zu cart(s) back to its start in %.1f s: it stopped %.2f m "
                              "from it (%.2f m by its odometry); the carts kept within %.2f m of "
                              "B's path; the train came no closer than %.2f m to A and %.2f m to "
                              "a wall",
                              cfg.carts, now - home_t0, res.home_miss_m, res.home_odometry_miss_m,
                              res.max_offtrack_m, res.min_clearance_a_m, res.min_wall_clearance_m));
          stage = Stage::done;
        }
        break;
      }
      case Stage::done:
        break;
    }
    events.clear();
  }
  res.ok = res.stages.size() == 5 && std::all_of(res.stages.begin(), res.stages.end(),
                                                 [](const DemoStage& s) { return s.ok; });
  res.said = w.utterances();
  res.tracks = {w.track(kA), w.track(kB)};
  res.carts = w.train_track(kB);
  res.link_a = w.link(kA).counters();
  res.link_b = w.link(kB).counters();
  res.time_s = w.now_s();
  res.render_wall_s = w.render_wall_s();
  res.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return res;
}

}  // namespace argonaut::tools
