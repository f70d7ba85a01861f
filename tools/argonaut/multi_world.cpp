#include "multi_world.hpp"

#include "seek_world.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <set>
#include <stdexcept>

#include <fftw3.h>

#include <argonaut/audio/channel_sim.hpp>
#include <argonaut/direction.hpp>
#include <argonaut/motion.hpp>
#include <argonaut/phonemes.hpp>

namespace argonaut::tools {

namespace {

std::string format(const char* fmt, auto... args) {
  char buf[512];
  std::snprintf(buf, sizeof buf, fmt, args...);
  return buf;
}

void in_range(double x, double lo, double hi, const char* what) {
  if (!(x >= lo && x <= hi))
    throw std::invalid_argument(format("%s must be in [%g, %g], got %g", what, lo, hi, x));
}

// Carrier sense: the robot's receiver is in the middle of a frame in its band.
bool channel_busy(const HearingPipeline& p) {
  return p.receiver() != nullptr && p.receiver()->in_reception();
}

// The prediction step of an utterance's rendered path (s): 50 ms moves a robot at cruise speed
// 15 mm, well inside the linear interpolation render_moving does between waypoints.
constexpr double kPathStepS = 0.05;
// Consumed microphone audio kept before the timeline is trimmed (samples are dropped in
// chunks of this many seconds, so a trim is rare).
constexpr double kTrimS = 4.0;

}  // namespace

void MultiWorldConfig::validate() const {
  if (!(room_x_m > 1 && room_y_m > 1 && room_z_m > 1 && room_x_m <= 50 && room_y_m <= 50 &&
        room_z_m <= 20))
    throw std::invalid_argument("the room must be 1 to 50 m wide and 1 to 20 m high");
  in_range(rt60_s, 0, 2, "the RT60 (s)");
  in_range(snr_db, -30, 120, "the SNR (dB)");
  in_range(rate_hz, 8000, 96000, "the sample rate (Hz)");
  in_range(array_side_m, 0.02, 0.5, "the array side (m)");
  in_range(mic_height_m, 0.1, room_z_m - 0.1, "the microphones' height (m)");
  in_range(speaker_height_m, 0.1, room_z_m - 0.1, "the speaker's height (m)");
  in_range(control_period_s, 0.001, 0.1, "the control period (s)");
  in_range(radius_error, -0.5, 0.5, "the wheel radius error");
  in_range(robot_radius_m, 0, 0.3, "the robot's radius (m)");
  geometry.validate();
  if (robots.empty() || robots.size() > 8)
    throw std::invalid_argument(format("a world holds 1 to 8 robots, got %zu", robots.size()));
  std::set<std::uint8_t> addresses;
  for (std::size_t i = 0; i < robots.size(); ++i) {
    const RobotSpec& r = robots[i];
    motion::validate_pose(r.start, "a robot's start pose");
    if (!(r.start.x_m > 0.3 && r.start.x_m < room_x_m - 0.3 && r.start.y_m > 0.3 &&
          r.start.y_m < room_y_m - 0.3))
      throw std::invalid_argument(
          format("robot %s must start inside the room, 0.3 m from the "
                 "walls, got (%g, %g)",
                 r.name.c_str(), r.start.x_m, r.start.y_m));
    if (r.address == phonemes::kBroadcast || !addresses.insert(r.address).second)
      throw std::invalid_argument(
          format("robot %s: address %u is the broadcast address or "
                 "another robot's",
                 r.name.c_str(), r.address));
    for (std::size_t j = 0; j < i; ++j)
      if (std::hypot(r.start.x_m - robots[j].start.x_m, r.start.y_m - robots[j].start.y_m) < 0.4)
        throw std::invalid_argument(format("robots %s and %s start closer than 0.4 m",
                                           robots[j].name.c_str(), r.name.c_str()));
  }
  link.validate();
}

// The room's impulse responses from one robot's speaker to another's microphones, for the
// poses they were built at.
struct ResponseCache {
  motion::Pose speaker, listener;
  std::vector<std::vector<float>> h;
};

// What every robot shares: the room, the voice, the array's shape, the noise level.
struct MultiWorld::Shared {
  explicit Shared(const MultiWorldConfig& c)
      : profile(phonemes::profile_by_name(c.profile)),
        geometry(direction::ArrayGeometry::square(c.array_side_m)),
        room(room_config(c)) {
    phonemes::Message reference;
    reference.from = 1;
    reference.to = 2;
    reference.text = "reference level";
    const audio::Buffer call = phonemes::synthesize(profile, reference, c.rate_hz);
    noise_sigma = std::sqrt(
        audio::noise_variance_for_snr(audio::active_power(call.channel[0], c.rate_hz), c.snr_db));
  }
  static audio::RoomConfig room_config(const MultiWorldConfig& c) {
    audio::RoomConfig rc;
    rc.size_m = {c.room_x_m, c.room_y_m, c.room_z_m};
    rc.rt60_s = c.rt60_s;
    rc.seed = c.seed;
    return rc;
  }
  const phonemes::Profile profile;
  const direction::ArrayGeometry geometry;
  const audio::ShoeboxRoom room;
  double noise_sigma = 0;
  std::vector<ResponseCache> responses;  ///< [speaker * robots + listener]
};

struct MultiWorld::Robot {
  RobotSpec spec;
  std::unique_ptr<phonemes::Link> link;
  std::unique_ptr<HearingPipeline> pipeline;
  // The microphones' future: tl[c][i] is stream sample base + i; [base, fed) was heard.
  std::vector<std::vector<float>> tl;
  std::int64_t base = 0, fed = 0;
  std::vector<const float*> ptr;
  std::mt19937_64 rng;
  std::normal_distribution<float> gauss{0.0f, 1.0f};
  motion::Pose truth{};
  std::unique_ptr<motion::Odometry> odo;
  double phi_l = 0, phi_r = 0;
  motion::WheelSpeeds wheels{};
  std::vector<TrackPoint> track;
  std::optional<motion::RobotTrain> train;
  std::vector<std::vector<motion::Pose>> train_track;
  bool heard_now = false;             // a frame came out of the receiver in this period
  std::optional<double> bumped_at_s;  // when its bumper first met a wall
};

MultiWorld::MultiWorld(const MultiWorldConfig& config) : config_(config) {
  config_.validate();
  shared_ = std::make_unique<Shared>(config_);
  shared_->responses.resize(config_.robots.size() * config_.robots.size());
  hop_ = static_cast<std::size_t>(std::lround(config_.control_period_s * config_.rate_hz));
  if (hop_ == 0) throw std::invalid_argument("the control period is shorter than a sample");
  const std::size_t mics = shared_->geometry.size();
  for (std::size_t i = 0; i < config_.robots.size(); ++i) {
    auto r = std::make_unique<Robot>();
    r->spec = config_.robots[i];
    phonemes::LinkConfig lc = config_.link;
    lc.address = r->spec.address;
    lc.seed = config_.seed * 1000003ULL + 17 * i + 1;
    r->link = std::make_unique<phonemes::Link>(shared_->profile, lc);
    HearingConfig hc;
    hc.address = r->spec.address;
    hc.locate = LocateFrames::addressed;
    hc.history_s = 8;  // a frame's span and its echo: the longest frame is ~6 s
    r->pipeline =
        std::make_unique<HearingPipeline>(shared_->profile, config_.rate_hz, shared_->geometry, hc);
    Robot* rp = r.get();
    r->pipeline->on_heard = [this, rp, i](const HeardEvent& ev) {
      rp->heard_now = true;
      rp->link->on_frame(ev.frame, rp->pipeline->now_s());
      if (on_heard) on_heard(i, ev);
    };
    r->tl.assign(mics, {});
    r->ptr.resize(mics);
    r->rng.seed(config_.seed * 7919 + 31 * i + 1);
    r->gauss = std::normal_distribution<float>(0.0f, static_cast<float>(shared_->noise_sigma));
    r->truth = r->spec.start;
    r->odo = std::make_unique<motion::Odometry>(config_.geometry, r->spec.start);
    r->track.push_back({0.0, r->truth, r->truth});
    robots_.push_back(std::move(r));
  }
}

MultiWorld::~MultiWorld() = default;

std::size_t MultiWorld::size() const noexcept {
  return robots_.size();
}
const phonemes::Profile& MultiWorld::profile() const noexcept {
  return shared_->profile;
}

namespace {
void check_index(std::size_t i, std::size_t n) {
  if (i >= n) throw std::out_of_range(format("robot %zu: the world has %zu", i, n));
}
motion::Pose pose_at(const std::vector<TrackPoint>& track, double t, bool truth) {
  auto it = std::lower_bound(track.begin(), track.end(), t,
                             [](const TrackPoint& p, double x) { return p.t_s < x; });
  if (it == track.end()) --it;
  return truth ? it->truth : it->odometry;
}
}  // namespace

phonemes::Link& MultiWorld::link(std::size_t i) {
  check_index(i, robots_.size());
  return *robots_[i]->link;
}
const HearingPipeline& MultiWorld::hearing(std::size_t i) const {
  check_index(i, robots_.size());
  return *robots_[i]->pipeline;
}
const motion::Pose& MultiWorld::pose(std::size_t i) const {
  check_index(i, robots_.size());
  return robots_[i]->truth;
}
const motion::Pose& MultiWorld::odometry(std::size_t i) const {
  check_index(i, robots_.size());
  return robots_[i]->odo->pose();
}
motion::Pose MultiWorld::odometry_at(std::size_t i, double t_s) const {
  check_index(i, robots_.size());
  return pose_at(robots_[i]->track, t_s, false);
}
motion::Pose MultiWorld::truth_at(std::size_t i, double t_s) const {
  check_index(i, robots_.size());
  return pose_at(robots_[i]->track, t_s, true);
}
void MultiWorld::command(std::size_t i, const motion::WheelSpeeds& wheels) {
  check_index(i, robots_.size());
  if (!std::isfinite(wheels.left_rad_s) || !std::isfinite(wheels.right_rad_s))
    throw std::invalid_argument("a wheel command must be finite");
  robots_[i]->wheels = wheels;
}
void MultiWorld::attach_train(std::size_t i, const motion::TrainGeometry& g) {
  check_index(i, robots_.size());
  Robot& r = *robots_[i];
  r.train.emplace(g, r.truth);
  r.train_track.push_back(r.train->poses());
}
std::optional<double> MultiWorld::bumped_at_s(std::size_t i) const {
  check_index(i, robots_.size());
  return robots_[i]->bumped_at_s;
}
const std::vector<TrackPoint>& MultiWorld::track(std::size_t i) const {
  check_index(i, robots_.size());
  return robots_[i]->track;
}
const std::vector<std::vector<motion::Pose>>& MultiWorld::train_track(std::size_t i) const {
  check_index(i, robots_.size());
  return robots_[i]->train_track;
}

void MultiWorld::step() {
  now_s_ = static_cast<double>(period_) * static_cast<double>(hop_) / config_.rate_hz;
  for (std::size_t i = 0; i < robots_.size(); ++i)
    if (auto m = robots_[i]->link->poll(now_s_)) speak(i, *m);
  for (std::size_t i = 0; i < robots_.size(); ++i) hear(i);
  for (std::size_t i = 0; i < robots_.size(); ++i) move(i);
  ++period_;
  now_s_ = static_cast<double>(period_) * static_cast<double>(hop_) / config_.rate_hz;
}

namespace {

// FFT convolution of one signal with several responses (what ShoeboxRoom::render does after
// building the responses; here the responses of robots standing still are built once).
audio::Buffer convolve(const std::vector<float>& x, const std::vector<std::vector<float>>& h,
                       double fs) {
  std::size_t longest = 0;
  for (const auto& r : h) longest = std::max(longest, r.size());
  const std::size_t frames = x.size() + longest - 1;
  std::size_t n = 1;
  while (n < frames) n *= 2;
  const std::size_t bins = n / 2 + 1;
  float* re = fftwf_alloc_real(n);
  fftwf_complex* sx = fftwf_alloc_complex(bins);
  fftwf_complex* sh = fftwf_alloc_complex(bins);
  if (re == nullptr || sx == nullptr || sh == nullptr) {
    fftwf_free(re);
    fftwf_free(sx);
    fftwf_free(sh);
    throw std::bad_alloc();
  }
  const int ni = static_cast<int>(n);
  fftwf_plan fwd_x = fftwf_plan_dft_r2c_1d(ni, re, sx, FFTW_ESTIMATE);
  fftwf_plan fwd_h = fftwf_plan_dft_r2c_1d(ni, re, sh, FFTW_ESTIMATE);
  fftwf_plan inv = fftwf_plan_dft_c2r_1d(ni, sh, re, FFTW_ESTIMATE);
  std::fill(re, re + n, 0.0f);
  std::copy(x.begin(), x.end(), re);
  fftwf_execute(fwd_x);
  audio::Buffer out(h.size(), frames, fs);
  const float scale = 1.0f / static_cast<float>(n);
  for (std::size_t m = 0; m < h.size(); ++m) {
    std::fill(re, re + n, 0.0f);
    std::copy(h[m].begin(), h[m].end(), re);
    fftwf_execute(fwd_h);
    for (std::size_t b = 0; b < bins; ++b) {
      const float ar = sx[b][0], ai = sx[b][1], br = sh[b][0], bi = sh[b][1];
      sh[b][0] = ar * br - ai * bi;
      sh[b][1] = ar * bi + ai * br;
    }
    fftwf_execute(inv);
    const std::size_t len = x.size() + h[m].size() - 1;
    for (std::size_t i = 0; i < len; ++i) out.channel[m][i] = re[i] * scale;
  }
  fftwf_destroy_plan(fwd_x);
  fftwf_destroy_plan(fwd_h);
  fftwf_destroy_plan(inv);
  fftwf_free(re);
  fftwf_free(sx);
  fftwf_free(sh);
  return out;
}

bool same_pose(const motion::Pose& a, const motion::Pose& b) {
  return a.x_m == b.x_m && a.y_m == b.y_m && a.theta_rad == b.theta_rad;
}

audio::Vec3 speaker_at(const motion::Pose& p, double height) {
  return {p.x_m, p.y_m, height};
}

bool moving(const motion::WheelSpeeds& w) {
  return w.left_rad_s != 0 || w.right_rad_s != 0;
}

}  // namespace

// Renders the utterance from robot s to every robot's microphones and mixes it into their
// futures from now on.
void MultiWorld::speak(std::size_t s, const phonemes::Message& message) {
  const auto wall0 = std::chrono::steady_clock::now();
  Robot& sp = *robots_[s];
  const audio::Buffer sound = phonemes::synthesize(shared_->profile, message, config_.rate_hz);
  const double start = now_s_, end = now_s_ + sound.duration_s();
  sp.link->transmitted(start, end);
  said_.push_back({s, start, end, message});
  if (on_utterance) on_utterance(said_.back());
  const double fs = config_.rate_hz;
  const double a = config_.geometry.half_track_m;
  const double r_l = config_.geometry.wheel_radius_m,
               r_r = config_.geometry.wheel_radius_m * (1 + config_.radius_error);
  // The true plant's motion over the utterance at the wheel speeds commanded now.
  auto predict = [&](const Robot& r, double t) {
    return motion::integrate_constant({1.0, a}, r.truth,
                                      {r_l * r.wheels.left_rad_s, r_r * r.wheels.right_rad_s}, t);
  };
  const double margin = 0.05;
  auto clamp_inside = [&](audio::Vec3 p) {
    p.x = std::clamp(p.x, margin, config_.room_x_m - margin);
    p.y = std::clamp(p.y, margin, config_.room_y_m - margin);
    return p;
  };
  for (std::size_t l = 0; l < robots_.size(); ++l) {
    Robot& li = *robots_[l];
    const std::vector<audio::Vec3> mics =
        mic_positions(shared_->geometry, li.truth, config_.mic_height_m);
    audio::Buffer heard;
    // Its own speaker rides with the robot: no relative motion (its own reflections are taken
    // from where it starts speaking).
    if (l == s || (!moving(sp.wheels) && !moving(li.wheels))) {
      // Both still (or the robot itself): the responses depend only on the two poses, so they
      // are built once per pair and pose (most utterances are said and heard standing still).
      ResponseCache& rc = shared_->responses[s * robots_.size() + l];
      if (rc.h.empty() || !same_pose(rc.speaker, sp.truth) || !same_pose(rc.listener, li.truth)) {
        rc.h = shared_->room.impulse_responses(speaker_at(sp.truth, config_.speaker_height_m), mics,
                                               fs);
        rc.speaker = sp.truth;
        rc.listener = li.truth;
      }
      heard = convolve(sound.channel[0], rc.h, fs);
    } else {
      // Relative motion: the source where it is in the listener's own frame at each instant,
      // placed back around the listener's pose at the start (the microphones stay there). Exact
      // for the direct path's length and direction under the listener's translation and
      // rotation (a robot turning while it listens hears the source swing round), approximate
      // for the reflections.
      std::vector<audio::Waypoint> path;
      const double dur = sound.duration_s();
      for (double t = 0;; t += kPathStepS) {
        const double tt = std::min(t, dur);
        const motion::Pose ps = predict(sp, tt), pl = predict(li, tt);
        const audio::Vec3 q = speaker_at(ps, config_.speaker_height_m);
        const double turned_rad = pl.theta_rad - li.truth.theta_rad;
        const double c = std::cos(turned_rad), sn = std::sin(turned_rad);
        const double dx = q.x - pl.x_m, dy = q.y - pl.y_m;
        audio::Vec3 p = q;
        p.x = li.truth.x_m + c * dx + sn * dy;  // R(-turned) (q - listener now)
        p.y = li.truth.y_m - sn * dx + c * dy;
        path.push_back({tt, clamp_inside(p)});
        if (tt >= dur) break;
      }
      heard = shared_->room.render_moving(sound, path, mics);
    }
    const std::int64_t at = static_cast<std::int64_t>(std::llround(start * fs)) - li.base;
    const std::size_t need = static_cast<std::size_t>(at) + heard.frames();
    for (std::size_t c = 0; c < li.tl.size(); ++c) {
      if (li.tl[c].size() < need) li.tl[c].resize(need, 0.0f);
      float* y = li.tl[c].data() + at;
      const std::vector<float>& x = heard.channel[c];
      for (std::size_t k = 0; k < x.size(); ++k) y[k] += x[k];
    }
  }
  render_wall_s_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
}

void MultiWorld::hear(std::size_t i) {
  Robot& r = *robots_[i];
  const std::size_t from = static_cast<std::size_t>(r.fed - r.base);
  const std::size_t need = from + hop_;
  for (auto& c : r.tl) {
    if (c.size() < need) c.resize(need, 0.0f);
    for (std::size_t k = from; k < need; ++k) c[k] += r.gauss(r.rng);
  }
  for (std::size_t c = 0; c < r.ptr.size(); ++c) r.ptr[c] = r.tl[c].data() + from;
  audio::BlockView v;
  v.channel = std::span<const float* const>(r.ptr.data(), r.ptr.size());
  v.frames = hop_;
  v.sample_rate_hz = config_.rate_hz;
  v.first_frame = r.fed;
  r.heard_now = false;
  r.pipeline->process(v);
  if (on_audio) on_audio(i, v);
  r.fed += static_cast<std::int64_t>(hop_);
  const double t_end = r.pipeline->now_s();
  r.link->set_channel_busy(channel_busy(*r.pipeline), t_end);
  while (auto e = r.link->next_event())
    if (on_link_event) on_link_event(i, *e);
  const auto trim = static_cast<std::size_t>(kTrimS * config_.rate_hz);
  const auto heard = static_cast<std::size_t>(r.fed - r.base);
  if (heard > trim) {
    for (auto& c : r.tl) c.erase(c.begin(), c.begin() + static_cast<std::ptrdiff_t>(heard));
    r.base = r.fed;
  }
}

void MultiWorld::move(std::size_t i) {
  Robot& r = *robots_[i];
  const double dt = static_cast<double>(hop_) / config_.rate_hz;
  const double a = config_.geometry.half_track_m;
  const double r_l = config_.geometry.wheel_radius_m,
               r_r = config_.geometry.wheel_radius_m * (1 + config_.radius_error);
  const motion::WheelSpeeds w = r.wheels;
  const motion::Pose before = r.truth;
  const motion::Pose moved =
      motion::integrate_constant({1.0, a}, before, {r_l * w.left_rad_s, r_r * w.right_rad_s}, dt);
  // The bumper: a move that takes the footprint (robot_radius_m, or the array's half diagonal
  // if larger) nearer a wall it already touches is not made (the wheels slip; the odometry
  // still counts them), and the robot is marked bumped. Moving away is allowed.
  const double rr = std::max(config_.robot_radius_m, config_.array_side_m * 0.7072 + 0.01);
  auto gaps = [&](const motion::Pose& p) {
    return std::array<double, 4>{p.x_m, p.y_m, config_.room_x_m - p.x_m, config_.room_y_m - p.y_m};
  };
  const auto g0 = gaps(before), g1 = gaps(moved);
  bool blocked = false;
  for (std::size_t k = 0; k < 4; ++k) blocked = blocked || (g1[k] < rr && g1[k] < g0[k]);
  if (blocked) {
    if (!r.bumped_at_s) r.bumped_at_s = now_s_;
  } else {
    r.truth = moved;
  }
  r.phi_l += w.left_rad_s * dt;
  r.phi_r += w.right_rad_s * dt;
  r.odo->update(r.phi_l, r.phi_r);
  r.track.push_back({now_s_ + dt, r.truth, r.odo->pose()});
  if (!r.train) return;
  // The carts follow the lead's true motion by the hinge kinematics: the followers' headings
  // integrated in sub-steps (explicit midpoint), their positions rebuilt from the hinges.
  const motion::BodyVelocity lead{(r_l * w.left_rad_s + r_r * w.right_rad_s) / 2,
                                  (r_r * w.right_rad_s - r_l * w.left_rad_s) / (2 * a)};
  constexpr int kSub = 4;
  const double h = dt / kSub;
  std::vector<motion::BodyVelocity> v1, v2;
  for (int k = 0; k < kSub; ++k) {
    const motion::Pose lead_mid = motion::integrate_constant(
        {1.0, a}, before, {r_l * w.left_rad_s, r_r * w.right_rad_s}, h * (k + 0.5));
    const motion::Pose lead1 = motion::integrate_constant(
        {1.0, a}, before, {r_l * w.left_rad_s, r_r * w.right_rad_s}, h * (k + 1));
    const std::vector<motion::Pose> p0 = r.train->poses();
    r.train->velocities(lead, v1);
    std::vector<double> mid(p0.size());
    mid[0] = lead_mid.theta_rad;
    for (std::size_t c = 1; c < p0.size(); ++c)
      mid[c] = p0[c].theta_rad + v1[c].omega_rad_s * h / 2;
    const motion::RobotTrain at_mid(r.train->geometry(), lead_mid, mid);
    at_mid.velocities(lead, v2);
    std::vector<double> next(p0.size());
    next[0] = lead1.theta_rad;
    for (std::size_t c = 1; c < p0.size(); ++c) next[c] = p0[c].theta_rad + v2[c].omega_rad_s * h;
    r.train.emplace(r.train->geometry(), lead1, next);
  }
  r.train_track.push_back(r.train->poses());
}

std::optional<double> MultiWorld::calibrate_level_db(std::size_t s,
                                                     const phonemes::Message& message,
                                                     double distance_m) const {
  check_index(s, robots_.size());
  const motion::Pose sp = robots_[s]->truth;
  // The listening point: toward the room's centre from the speaker, facing it.
  const double to_centre = std::atan2(config_.room_y_m / 2 - sp.y_m, config_.room_x_m / 2 - sp.x_m);
  const motion::Pose at{sp.x_m + distance_m * std::cos(to_centre),
                        sp.y_m + distance_m * std::sin(to_centre),
                        to_centre + 3.14159265358979323846};
  const audio::Buffer sound = phonemes::synthesize(shared_->profile, message, config_.rate_hz);
  audio::Buffer heard =
      shared_->room.render(sound, speaker_at(sp, config_.speaker_height_m),
                           mic_positions(shared_->geometry, at, config_.mic_height_m));
  for (auto& c : heard.channel)
    c.resize(c.size() + static_cast<std::size_t>(config_.rate_hz / 2), 0.0f);
  HearingConfig hc;
  hc.address = message.to;
  HearingPipeline p(shared_->profile, config_.rate_hz, shared_->geometry, hc);
  std::optional<double> level;
  p.on_heard = [&](const HeardEvent& ev) {
    if (ev.frame.ok && ev.where.bearing && !level) level = ev.where.bearing->level_db;
  };
  audio::BlockCutter cut(heard);
  while (const audio::BlockView* v = cut.next(hop_)) p.process(*v);
  p.flush();
  return level;
}

AirtimeStats airtime_stats(const std::vector<Utterance>& said) {
  AirtimeStats st;
  std::vector<std::pair<double, int>> ev;
  for (const Utterance& u : said) {
    ev.push_back({u.start_s, +1});
    ev.push_back({u.end_s, -1});
  }
  std::sort(ev.begin(), ev.end());  // at equal times an end (-1) sorts before a start
  int on = 0;
  double last = 0;
  for (const auto& [t, d] : ev) {
    if (on >= 1) st.busy_s += t - last;
    if (on >= 2) st.collided_s += t - last;
    on += d;
    last = t;
  }
  for (std::size_t i = 0; i < said.size(); ++i)
    for (std::size_t j = 0; j < said.size(); ++j)
      if (i != j && said[i].start_s < said[j].end_s && said[j].start_s < said[i].end_s) {
        ++st.collided_utterances;
        break;
      }
  return st;
}

}  // namespace argonaut::tools
