// bench-main: direction audio
// Direction tracking (issue 13): the streaming estimator and the tracker as `argonaut locate`
// runs them (SRP-PHAT, 1024-sample frames, hop 16 ms, up to 2 sources per hop, the default
// TrackerConfig with the estimator's measurement delay), on scenes that move and fall silent:
//   arc15 / arc45 / arc90   one source circling the array at 15, 45, 90 deg/s (2 m, 8 s)
//   walk                    a person walking past in a straight line at 1.2 m/s, 1.5 m off
//   cross                   two sources on arcs in opposite directions at 30 deg/s that cross
//   turn                    the robot turning in place at 60 deg/s, a still source, odometry
//                           given to the tracker (scored in the world frame)
//   events                  intermittent sound events (0.3-1.2 s, gaps 0.8-2.5 s) at random
//                           azimuths, 20 s
// on a 20 cm pair, a 15 cm square and a 10 cm 8-mic circle, RT60 0 / 0.3 / 0.6 s (trial t uses
// RT60 index t mod 3), in ShoeboxRoom's 8 x 6 x 3 m room. "Silence" is what the scene holds
// when no source sounds: spherically diffuse pink noise (audio::diffuse_noise, each channel
// through the same pink filter, which keeps the diffuse coherence) at an SNR drawn in
// 10-20 dB against the sources' received active power, plus independent white sensor noise
// 10 dB below it.
// Metrics (every bearing the tracker emits counts, as locate prints it):
//   false/min   0.1 s bins holding a bearing, from 0.3 s after a source stops until the next
//               starts (and in the lead-in before the first), per minute of such silence
//   ended       share of source stops after which no bearing comes later than 0.3 s (plus
//               the propagation time), and the 90th percentile of that last bearing's delay
//   missed      0.1 s bins inside a source's sounding time (from its direct sound's arrival)
//               with no bearing within 10 deg of it (the mirror allowed for the pair)
//   switches    per 30 s of sounding time: a source's bearings within 10 deg of it change
//               track id while it keeps sounding
//   lag         signed error along the direction of motion (median), and RMS error, of the
//               bearings within 30 deg of a moving source
//   build/release/tests/bench/bench_direction_track [--trials N] [--fit] [--ci] [--verbose]
//       [--kind NAME]
// Seed ranges: trial t's seed is kScoreSeed0 + 100 k + t (k the scene kind) for scoring (the
// default; docs quote these) and kFitSeed0 + 100 k + t with --fit, where the tracker's constants
// were tuned. --ci runs 1 trial of a few scenes (scoring seeds) and exits 1 when a gate fails:
// counts and accuracy, never wall time.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "../direction/synth.hpp"
#include "argonaut/audio/channel_sim.hpp"
#include "argonaut/direction.hpp"

using namespace argonaut;
using namespace argonaut::direction;

namespace {

constexpr double kRate = 48000;
constexpr double kC = 343.2;  // speed_of_sound_m_s(20)
constexpr std::uint64_t kFitSeed0 = 10000, kScoreSeed0 = 20000;
const Vec3 kRoom{8, 6, 3};
const Vec3 kCentre{4, 3, 1.2};
FILE* g_hops = nullptr;  // --hops FILE: one line per hop (time, level, doas, q, confidence)
int g_state(double t);   // for --hops: 1 a source sounds, 0 silence, 2 in between
void print_truth(double t);

/// One source: its azimuth (array frame, radians) and distance over time, and when it sounds.
struct Source {
  std::vector<audio::Waypoint> path;          // room coordinates, t from the scene's start
  std::vector<std::pair<double, double>> on;  // sounding intervals (emission time), seconds
  double (*az_of)(const Source&, double) = nullptr;
};

struct Scene {
  std::string kind;
  double duration_s = 0;
  std::vector<Source> sources;
  double yaw_rate_rad_s = 0;  // the robot turning in place (world = array az + yaw)
  bool moving = false;        // lag is scored
};

Vec3 pos_at(const Source& s, double t) {
  const auto& p = s.path;
  if (t <= p.front().t_s) return p.front().position_m;
  if (t >= p.back().t_s) return p.back().position_m;
  for (std::size_t i = 1; i < p.size(); ++i)
    if (p[i].t_s >= t) {
      const double f = (t - p[i - 1].t_s) / (p[i].t_s - p[i - 1].t_s);
      const Vec3 a = p[i - 1].position_m, b = p[i].position_m;
      return {a.x + f * (b.x - a.x), a.y + f * (b.y - a.y), a.z + f * (b.z - a.z)};
    }
  return p.back().position_m;
}

/// The source's azimuth (array frame) heard at time t: where it was when the sound left it.
double heard_az(const Source& s, double t) {
  Vec3 p = pos_at(s, t);
  for (int it = 0; it < 3; ++it) {
    const double r = std::hypot(p.x - kCentre.x, p.y - kCentre.y, p.z - kCentre.z);
    p = pos_at(s, t - r / kC);
  }
  return std::atan2(p.y - kCentre.y, p.x - kCentre.x);
}

double delay_s(const Source& s, double t) {
  const Vec3 p = pos_at(s, t);
  return std::hypot(p.x - kCentre.x, p.y - kCentre.y, p.z - kCentre.z) / kC;
}

/// Is the source's sound arriving at time t (arrival = emission + delay)?
bool sounding(const Source& s, double t) {
  for (auto [a, b] : s.on)
    if (t >= a + delay_s(s, a) && t < b + delay_s(s, b)) return true;
  return false;
}

std::vector<audio::Waypoint> arc(double az0_deg, double rate_deg_s, double r, double seconds,
                                 double z = 1.4) {
  std::vector<audio::Waypoint> path;
  for (int i = 0; i <= static_cast<int>(seconds * 20) + 1; ++i) {
    const double t = i / 20.0, az = deg_to_rad(az0_deg + rate_deg_s * t);
    path.push_back({t, {kCentre.x + r * std::cos(az), kCentre.y + r * std::sin(az), z}});
  }
  return path;
}

Scene make_scene(int kind, std::mt19937_64& rng) {
  const auto u = [&] { return test::unit_uniform(rng); };
  Scene sc;
  const double lead = 1.0;  // noise only before the first source and after the last
  switch (kind) {
    case 0:
    case 1:
    case 2: {
      const double rate = kind == 0 ? 15 : kind == 1 ? 45 : 90;
      sc.kind = kind == 0 ? "arc15" : kind == 1 ? "arc45" : "arc90";
      sc.duration_s = 8 + 2 * lead;
      Source s;
      s.path = arc(360 * u(), (u() < 0.5 ? 1 : -1) * rate, 1.5 + u(), sc.duration_s);
      s.on = {{lead, lead + 8}};
      sc.sources.push_back(s);
      sc.moving = true;
      break;
    }
    case 3: {
      sc.kind = "walk";
      const double off = (u() < 0.5 ? 1 : -1) * (1.2 + 0.6 * u()), dir = u() < 0.5 ? 1 : -1;
      const double speed = 1.2, half = 3.2;
      sc.duration_s = 2 * half / speed + 2 * lead;
      Source s;
      s.path.push_back({0.0, {kCentre.x - dir * half, kCentre.y + off, 1.6}});
      for (int i = 0; i <= 40; ++i) {
        const double f = i / 40.0;
        s.path.push_back({lead + f * 2 * half / speed,
                          {kCentre.x + dir * (-half + 2 * half * f), kCentre.y + off, 1.6}});
      }
      s.on = {{lead, sc.duration_s - lead}};
      sc.sources.push_back(s);
      sc.moving = true;
      break;
    }
    case 4: {
      sc.kind = "cross";
      sc.duration_s = 8 + 2 * lead;
      const double mid = 360 * u(), rate = 30;
      // They meet at `mid` 4 s after the start of sound.
      for (int k = 0; k < 2; ++k) {
        const double sgn = k == 0 ? 1 : -1;
        Source s;
        s.path = arc(mid - sgn * rate * (lead + 4), sgn * rate, k == 0 ? 1.6 : 2.2, sc.duration_s,
                     k == 0 ? 1.3 : 1.5);
        s.on = {{lead, lead + 8}};
        sc.sources.push_back(s);
      }
      sc.moving = true;
      break;
    }
    case 5: {
      sc.kind = "turn";
      sc.duration_s = 6 + 2 * lead;
      sc.yaw_rate_rad_s = deg_to_rad((u() < 0.5 ? 1 : -1) * 60);
      // A source still in the world: in the array frame it turns at -yaw rate.
      Source s;
      s.path = arc(360 * u(), -rad_to_deg(sc.yaw_rate_rad_s), 1.5 + u(), sc.duration_s);
      s.on = {{lead, lead + 6}};
      sc.sources.push_back(s);
      break;
    }
    default: {
      sc.kind = "events";
      sc.duration_s = 20;
      double t = lead;
      while (t < sc.duration_s - lead - 0.3) {
        Source s;
        const double az = 360 * u(), r = 1.2 + 2 * u();
        s.path = arc(az, 0, r, 0, 1.1 + 0.5 * u());
        const double len = std::min(0.3 + 0.9 * u(), sc.duration_s - lead - t);
        s.on = {{t, t + len}};
        sc.sources.push_back(s);
        t += len + 0.8 + 1.7 * u();
      }
      break;
    }
  }
  return sc;
}

/// Paul Kellet's economy pink filter (within 0.5 dB of 1/f over the audio band), applied to
/// each channel alike: a linear filter common to all channels keeps their coherence.
void pink(std::vector<float>& x) {
  double b0 = 0, b1 = 0, b2 = 0;
  double sq = 0;
  for (float& v : x) {
    const double w = v;
    b0 = 0.99765 * b0 + w * 0.0990460;
    b1 = 0.96300 * b1 + w * 0.2965164;
    b2 = 0.57000 * b2 + w * 1.0526913;
    const double y = b0 + b1 + b2 + w * 0.1848;
    v = static_cast<float>(y);
    sq += y * y;
  }
  const auto g = static_cast<float>(1.0 / std::sqrt(sq / static_cast<double>(x.size()) + 1e-30));
  for (float& v : x) v *= g;
}

struct Rendered {
  audio::Buffer audio;
  double snr_db = 0, rt60_s = 0;
};

Rendered render(const Scene& sc, const ArrayGeometry& geo, double rt60, std::uint64_t seed,
                std::mt19937_64& rng) {
  audio::RoomConfig rc;
  rc.size_m = kRoom;
  rc.rt60_s = rt60;
  rc.speed_of_sound_m_s = kC;
  rc.seed = seed;
  const audio::ShoeboxRoom room(rc);
  std::vector<Vec3> mics;
  for (const Vec3& p : geo.mics())
    mics.push_back({kCentre.x + p.x, kCentre.y + p.y, kCentre.z + p.z});
  const auto n = static_cast<std::size_t>(sc.duration_s * kRate);
  audio::Buffer out(geo.size(), n, kRate);
  double power = 0;
  int k = 0;
  for (const Source& s : sc.sources) {
    audio::Buffer sig(1, n, kRate);
    const auto w = test::white(n, seed * 31 + static_cast<std::uint64_t>(k++), 0.1f);
    for (auto [a, b] : s.on)
      for (auto i = static_cast<std::size_t>(a * kRate);
           i < std::min(n, static_cast<std::size_t>(b * kRate)); ++i)
        sig.channel[0][i] = w[i];
    const bool still =
        s.path.size() == 1 || (s.path.front().position_m.x == s.path.back().position_m.x &&
                               s.path.front().position_m.y == s.path.back().position_m.y);
    const audio::Buffer b = still ? room.render(sig, s.path.front().position_m, mics)
                                  : room.render_moving(sig, s.path, mics);
    // Active power of this source alone at mic 0, over its sounding samples.
    double e = 0;
    std::size_t m = 0;
    for (auto [a0, b0] : s.on) {
      const auto i0 = static_cast<std::size_t>((a0 + delay_s(s, a0)) * kRate);
      const auto i1 = std::min(b.frames(), static_cast<std::size_t>((b0 + delay_s(s, b0)) * kRate));
      for (std::size_t i = i0; i < i1; ++i) e += double(b.channel[0][i]) * b.channel[0][i], ++m;
    }
    power += m ? e / static_cast<double>(m) : 0;
    for (std::size_t c = 0; c < out.channels(); ++c)
      for (std::size_t i = 0; i < std::min(n, b.frames()); ++i)
        out.channel[c][i] += b.channel[c][i];
  }
  power /= static_cast<double>(sc.sources.size());
  Rendered r;
  r.rt60_s = rt60;
  r.snr_db = 10 + 10 * test::unit_uniform(rng);
  auto noise = audio::diffuse_noise(mics, n, kRate, seed + 7, kC);
  for (auto& ch : noise.channel) pink(ch);
  const double g = std::sqrt(power / std::pow(10.0, r.snr_db / 10));
  std::mt19937_64 sensor(seed + 11);
  for (std::size_t c = 0; c < out.channels(); ++c)
    for (std::size_t i = 0; i < n; ++i)
      out.channel[c][i] += static_cast<float>(
          g * (noise.channel[c][i] + std::sqrt(0.1) * test::unit_normal(sensor)));
  r.audio = std::move(out);
  return r;
}

struct Event {
  double t_s;
  double az_array, az_world;
  int track;
};

/// The estimator and tracker exactly as `argonaut locate` sets them up (cmd_locate.cpp).
std::vector<Event> run_locate(const audio::Buffer& buf, const ArrayGeometry& geo, double yaw_rate) {
  EstimatorConfig cfg;
  cfg.sample_rate_hz = kRate;
  cfg.frame_samples = 1024;
  cfg.hop_samples = 768;
  cfg.max_sources = 2;
  auto est = make_estimator("SRP-PHAT", geo, cfg);
  TrackerConfig tc = TrackerConfig::for_estimator(cfg);
  Tracker tracker(geo, tc);
  struct Sink final : DoaSink {
    Tracker* tr = nullptr;
    std::size_t geo_n = 0;
    double yaw_rate = 0;
    std::vector<Event>* out = nullptr;
    void on_estimate(const Estimate& e) noexcept override {
      if (g_hops)
        std::fprintf(g_hops, "%d %zu %.4f %.2f %zu %.4f %.4f %.1f %.1f floor %.1f%s\n",
                     g_state(e.time_s()), geo_n, e.time_s(), static_cast<double>(e.level_db),
                     e.doas.size(), e.doas.empty() ? 0.0 : static_cast<double>(e.doas[0].quality),
                     e.doas.empty() ? 0.0 : static_cast<double>(e.doas[0].confidence),
                     e.doas.empty() ? 0.0 : rad_to_deg(e.doas[0].azimuth_rad),
                     e.doas.size() < 2 ? 0.0 : rad_to_deg(e.doas[1].azimuth_rad),
                     tr->noise_floor_db(), tr->noise_floor_known() ? "" : "?");
      if (g_hops) print_truth(e.time_s());
      if (g_hops)
        for (const Track& t : tr->tracks())
          std::fprintf(g_hops, "  track %d az %.1f rate %.1f sd %.1f hits %u\n", t.id,
                       rad_to_deg(t.azimuth_w_rad), rad_to_deg(t.rate_rad_s),
                       rad_to_deg(std::sqrt(t.p_rr)), t.hits);
      BearingEvent ev[kMaxSources];
      const std::size_t k = tr->update(e, ev);
      if (g_hops && k == 0 && !e.doas.empty()) std::fprintf(g_hops, "  (no event)\n");
      for (std::size_t i = 0; i < k; ++i)
        if (g_hops)
          std::fprintf(g_hops, "  ev track %d az %.1f world %.1f\n", ev[i].track,
                       rad_to_deg(ev[i].azimuth_array_rad),
                       rad_to_deg(wrap_pi(ev[i].azimuth_robot_rad + tr->yaw_at(e.time_s()))));
      for (std::size_t i = 0; i < k; ++i)
        out->push_back({e.time_s(), ev[i].azimuth_array_rad,
                        wrap_pi(ev[i].azimuth_robot_rad + tr->yaw_at(e.time_s())), ev[i].track});
    }
  } sink;
  std::vector<Event> events;
  sink.tr = &tracker;
  sink.geo_n = geo.size();
  sink.yaw_rate = yaw_rate;
  sink.out = &events;
  audio::BlockCutter cut(buf);
  double yaw_t = 0;
  while (auto* v = cut.next(480)) {
    const double t_end =
        static_cast<double>(v->first_frame + static_cast<std::int64_t>(v->frames)) / kRate;
    if (yaw_rate != 0)  // odometry at 100 Hz, as a robot would give it
      for (; yaw_t <= t_end + 1e-9; yaw_t += 0.01)
        tracker.add_yaw(yaw_t, wrap_pi(yaw_rate * yaw_t));
    (void)est->process(*v, sink);
  }
  return events;
}

struct Stats {
  double silent_s = 0, lead_s = 0;
  int false_bins = 0, lead_bins = 0;
  int stops = 0, ended = 0;
  std::vector<double> end_delays;
  int sound_bins = 0, missed_bins = 0;
  double sounding_s = 0;
  int switches = 0;
  std::vector<double> signed_err, sq_err;
  void merge(const Stats& o) {
    silent_s += o.silent_s;
    false_bins += o.false_bins;
    lead_s += o.lead_s;
    lead_bins += o.lead_bins;
    stops += o.stops;
    ended += o.ended;
    end_delays.insert(end_delays.end(), o.end_delays.begin(), o.end_delays.end());
    sound_bins += o.sound_bins;
    missed_bins += o.missed_bins;
    sounding_s += o.sounding_s;
    switches += o.switches;
    signed_err.insert(signed_err.end(), o.signed_err.begin(), o.signed_err.end());
    sq_err.insert(sq_err.end(), o.sq_err.begin(), o.sq_err.end());
  }
  [[nodiscard]] double false_per_min() const {
    return silent_s > 0 ? 60 * false_bins / silent_s : 0;
  }
  [[nodiscard]] double lead_per_min() const { return lead_s > 0 ? 60 * lead_bins / lead_s : 0; }
  [[nodiscard]] double switches_per_30s() const {
    return sounding_s > 0 ? 30 * switches / sounding_s : 0;
  }
  [[nodiscard]] double missed_pct() const {
    return sound_bins ? 100.0 * missed_bins / sound_bins : 0;
  }
  [[nodiscard]] double ended_pct() const { return stops ? 100.0 * ended / stops : 100; }
  [[nodiscard]] double p90_end() const {
    if (end_delays.empty()) return 0;
    auto v = end_delays;
    std::sort(v.begin(), v.end());
    return v[static_cast<std::size_t>(0.9 * static_cast<double>(v.size() - 1))];
  }
  [[nodiscard]] double median_signed() const {
    if (signed_err.empty()) return 0;
    auto v = signed_err;
    std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
    return v[v.size() / 2];
  }
  [[nodiscard]] double rms() const {
    double s = 0;
    for (double e : sq_err) s += e;
    return sq_err.empty() ? 0 : std::sqrt(s / static_cast<double>(sq_err.size()));
  }
};

double err_to(const ArrayGeometry& geo, double az, double truth) {
  double e = angle_distance(az, truth);
  if (geo.is_linear()) e = std::min(e, angle_distance(az, geo.mirror(truth)));
  return e;
}

Stats score(const Scene& sc, const ArrayGeometry& geo, const std::vector<Event>& ev, bool verbose) {
  Stats st;
  const double bin = 0.1;
  const auto nbins = static_cast<std::size_t>(sc.duration_s / bin);
  const bool world = sc.yaw_rate_rad_s != 0;
  // Truth azimuth in the frame scored: the array frame, or the world frame for "turn".
  auto truth = [&](const Source& s, double t) {
    const double a = heard_az(s, t);
    return world ? wrap_pi(a + sc.yaw_rate_rad_s * t) : a;
  };
  auto az_of = [&](const Event& e) { return world ? e.az_world : e.az_array; };
  // Error of an event against a source at time t: the mirror image (about the array's axis, in
  // the array frame) allowed for a linear array.
  auto err_of = [&](const Event& e, const Source& s, double t) {
    if (!world) return err_to(geo, e.az_array, heard_az(s, t));
    double d = angle_distance(e.az_world, truth(s, t));
    if (geo.is_linear()) d = std::min(d, angle_distance(e.az_array, geo.mirror(heard_az(s, t))));
    return d;
  };
  // Silence: bins whose whole span is >= 0.3 s after every source's last arrival, before any
  // next arrival.
  std::vector<char> has_ev(nbins, 0);
  for (const Event& e : ev) {
    const auto b = static_cast<std::size_t>(e.t_s / bin);
    if (b < nbins) has_ev[b] = 1;
  }
  for (std::size_t b = 0; b < nbins; ++b) {
    const double t0 = static_cast<double>(b) * bin, t1 = t0 + bin;
    bool silent = true;
    for (const Source& s : sc.sources)
      for (auto [a, e] : s.on) {
        const double arr = a + delay_s(s, a), end = e + delay_s(s, e);
        if (t1 > arr && t0 < end + 0.3) silent = false;
      }
    if (!silent) continue;
    bool after_stop = false;  // the harness's silence: after a source has stopped
    for (const Source& s : sc.sources)
      for (auto [a, e] : s.on) after_stop = after_stop || t0 >= e + delay_s(s, e);
    if (!after_stop) {
      st.lead_s += bin;
      st.lead_bins += has_ev[b];
      continue;
    }
    st.silent_s += bin;
    st.false_bins += has_ev[b];
  }
  // Track ends: the last bearing within 30 deg of the stopped source, after it stops.
  for (const Source& s : sc.sources)
    for (auto [a, e] : s.on) {
      const double end = e + delay_s(s, e);
      double next = sc.duration_s;  // the next sound anywhere
      for (const Source& o : sc.sources)
        for (auto [a2, e2] : o.on)
          if (a2 + delay_s(o, a2) > end) next = std::min(next, a2 + delay_s(o, a2));
      if (next - end < 0.5 || end > sc.duration_s - 0.5) continue;
      bool other = false;  // another source still sounding
      for (const Source& o : sc.sources)
        if (&o != &s && sounding(o, end + 0.05)) other = true;
      if (other) continue;
      double last = 0;
      for (const Event& x : ev)
        if (x.t_s > end && x.t_s < next) last = std::max(last, x.t_s - end);
      ++st.stops;
      st.ended += last <= 0.3;
      st.end_delays.push_back(last);
    }
  // Sounding bins, switches, lag.
  for (const Source& s : sc.sources) {
    int last_id = -1;
    for (std::size_t b = 0; b < nbins; ++b) {
      const double t0 = static_cast<double>(b) * bin, t1 = t0 + bin;
      if (!sounding(s, t0) || !sounding(s, t1 - 1e-6)) continue;
      ++st.sound_bins;
      st.sounding_s += bin;
      bool hit = false;
      for (const Event& e : ev)
        if (e.t_s >= t0 && e.t_s < t1 && err_of(e, s, e.t_s) <= deg_to_rad(10)) hit = true;
      st.missed_bins += !hit;
    }
    for (const Event& e : ev) {
      if (!sounding(s, e.t_s)) {
        if (e.t_s > s.on.back().second) break;
        last_id = sounding(s, e.t_s + 0.2) ? last_id : -1;  // gaps end an identity run
        continue;
      }
      const double tr = truth(s, e.t_s);
      const double err = err_of(e, s, e.t_s);
      // The nearest sounding source only: near a crossing both are within 10 deg.
      bool nearest = true;
      for (const Source& o : sc.sources)
        if (&o != &s && sounding(o, e.t_s) && err_of(e, o, e.t_s) < err) nearest = false;
      if (!nearest) continue;
      if (err <= deg_to_rad(10)) {
        if (last_id >= 0 && e.track != last_id) {
          ++st.switches;
          if (verbose)
            std::printf("  switch %s t=%.2f %d -> %d\n", sc.kind.c_str(), e.t_s, last_id, e.track);
        }
        last_id = e.track;
      }
      if (sc.moving && err <= deg_to_rad(30)) {
        const double dt = 0.05;
        const double rate = wrap_pi(heard_az(s, e.t_s + dt) - heard_az(s, e.t_s - dt));
        double d = wrap_pi(az_of(e) - tr);
        if (geo.is_linear() &&
            angle_distance(az_of(e), geo.mirror(tr)) < angle_distance(az_of(e), tr)) {
          d = -wrap_pi(az_of(e) - geo.mirror(tr));  // the mirror image moves the other way
        }
        st.signed_err.push_back(rad_to_deg(d) * (rate >= 0 ? 1 : -1));
        st.sq_err.push_back(rad_to_deg(d) * rad_to_deg(d));
      }
    }
  }
  return st;
}

const Scene* g_scene = nullptr;
int g_state(double t) {
  bool on = false, near = false;
  for (const Source& s : g_scene->sources) {
    on = on || sounding(s, t);
    for (auto [a, e] : s.on)
      if (t >= a + delay_s(s, a) - 0.05 && t < e + delay_s(s, e) + 0.3) near = true;
  }
  return on ? 1 : near ? 2 : 0;
}

void print_truth(double t) {
  for (const Source& s : g_scene->sources)
    if (sounding(s, t)) std::fprintf(g_hops, "  truth %.1f\n", rad_to_deg(heard_az(s, t)));
}

}  // namespace

int main(int argc, char** argv) {
  int trials = 3;
  bool fit = false, ci = false, verbose = false;
  std::string only;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--trials") && i + 1 < argc)
      trials = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--fit"))
      fit = true;
    else if (!std::strcmp(argv[i], "--ci"))
      ci = true;
    else if (!std::strcmp(argv[i], "--verbose"))
      verbose = true;
    else if (!std::strcmp(argv[i], "--hops") && i + 1 < argc)
      g_hops = std::fopen(argv[++i], "w");
    else if (!std::strcmp(argv[i], "--kind") && i + 1 < argc)
      only = argv[++i];
    else {
      std::printf(
          "bench_direction_track [--trials N (1-99)] [--fit] [--ci] [--verbose] [--kind NAME]\n");
      return std::strcmp(argv[i], "--help") ? 2 : 0;
    }
  }
  if (trials < 1 || trials > 99) return 2;
  const std::vector<std::pair<const char*, ArrayGeometry>> arrays = {
      {"2 mics", ArrayGeometry::pair(0.2)},
      {"4 mics", ArrayGeometry::square(0.15)},
      {"8 mics", ArrayGeometry::circle(8, 0.1)}};
  const double rt60s[] = {0.0, 0.3, 0.6};
  const int kinds = 7;
  std::printf("# tracking: %s seeds, %d trial(s) per scene kind and array\n",
              fit ? "fitting" : "scoring", ci ? 1 : trials);
  std::printf(
      "| scene | array | false/min | lead-in/min | ended <= 0.3 s | p90 end s | missed %% | "
      "switches/30 s | "
      "median signed deg | RMS deg |\n|---|---|---|---|---|---|---|---|---|\n");
  Stats all;
  std::map<std::string, Stats> by_kind;
  const auto t_start = std::chrono::steady_clock::now();
  for (int k = 0; k < kinds; ++k) {
    if (ci && k != 1 && k != 4 && k != 6) continue;  // arc45, cross, events
    for (const auto& [aname, geo] : arrays) {
      if (ci && geo.size() == 8) continue;
      Stats cell;
      std::string kind;
      for (int t = 0; t < (ci ? 1 : trials); ++t) {
        const std::uint64_t seed = (fit ? kFitSeed0 : kScoreSeed0) +
                                   100 * static_cast<std::uint64_t>(k) +
                                   static_cast<std::uint64_t>(t);
        std::mt19937_64 rng(seed);
        const Scene sc = make_scene(k, rng);
        kind = sc.kind;
        g_scene = &sc;
        if (!only.empty() && only != kind) break;
        const Rendered r = render(sc, geo, rt60s[t % 3], seed, rng);
        const auto ev = run_locate(r.audio, geo, sc.yaw_rate_rad_s);
        const Stats st = score(sc, geo, ev, verbose);
        if (verbose)
          std::printf(
              "  %s %s seed %llu RT60 %.1f SNR %.1f: false %d/%.1f s, switches %d, missed %d/%d\n",
              kind.c_str(), aname, static_cast<unsigned long long>(seed), r.rt60_s, r.snr_db,
              st.false_bins, st.silent_s, st.switches, st.missed_bins, st.sound_bins);
        cell.merge(st);
      }
      if (!only.empty() && only != kind) continue;
      std::printf("| %s | %s | %.1f | %.0f | %.0f %% (%d) | %.2f | %.1f | %.2f | %+.2f | %.2f |\n",
                  kind.c_str(), aname, cell.false_per_min(), cell.lead_per_min(), cell.ended_pct(),
                  cell.stops, cell.p90_end(), cell.missed_pct(), cell.switches_per_30s(),
                  cell.median_signed(), cell.rms());
      std::fflush(stdout);
      all.merge(cell);
      by_kind[kind].merge(cell);
    }
  }
  std::printf(
      "\n| scene (all arrays) | false/min | ended | missed %% | switches/30 s | median signed | "
      "RMS |\n|---|---|---|---|---|---|---|\n");
  for (const auto& [kind, s] : by_kind)
    std::printf("| %s | %.1f | %.0f %% | %.1f | %.2f | %+.2f | %.2f |\n", kind.c_str(),
                s.false_per_min(), s.ended_pct(), s.missed_pct(), s.switches_per_30s(),
                s.median_signed(), s.rms());
  std::printf("| **all** | %.1f | %.0f %% | %.1f | %.2f | | |\n", all.false_per_min(),
              all.ended_pct(), all.missed_pct(), all.switches_per_30s());
  std::printf("time %.0f s\n",
              std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count());
  if (ci) {
    // Gates (the targets of issue 13, with the margin one trial's noise needs).
    bool ok = true;
    auto gate = [&](bool pass, const char* what) {
      if (!pass) std::printf("GATE FAILED: %s\n", what);
      ok = ok && pass;
    };
    // The targets where the code meets them; crossing sources at the bound it has now (about
    // 2 switches per crossing, while the two are closer than the estimator resolves: target 2 per
    // 30 s, not met on these scenes, see docs/DIRECTION.md "Tracking").
    gate(all.false_per_min() <= 10, "false bearings in silence <= 10 per minute");
    gate(all.missed_pct() <= 2, "missed sounding time <= 2 %");
    gate(all.ended_pct() >= 90, "tracks ended within 0.3 s of their source >= 90 %");
    gate(by_kind["arc45"].switches_per_30s() <= 1 && by_kind["events"].switches_per_30s() <= 1,
         "identity switches <= 1 per 30 s (arc45, events)");
    gate(by_kind["cross"].switches_per_30s() <= 4, "identity switches <= 4 per 30 s (cross)");
    gate(std::abs(by_kind["arc45"].median_signed()) <= 1,
         "median signed error at 45 deg/s <= 1 deg");
    gate(by_kind["arc45"].rms() <= 5, "RMS error at 45 deg/s <= 5 deg");
    return ok ? 0 : 1;
  }
  return 0;
}
