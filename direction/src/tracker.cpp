#include "argonaut/direction/tracker.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace argonaut::direction {

namespace {
constexpr std::uint32_t kYoungHits = 10;  // detections before a track's rate is trusted
constexpr double kUnresolvedRad = 20 * std::numbers::pi / 180;       // the estimator's separation
constexpr double kUnresolvedSigmaRad = 10 * std::numbers::pi / 180;  // one peak for two tracks
constexpr std::uint32_t kDominantHits = 3;  // an unresolved peak goes to a track this much older
constexpr double kSureMarginDb = 2.0;       // sure_confidence counts this far above the floor
constexpr double kMovingRadS = 10 * std::numbers::pi / 180;  // a track faster than this coasts
}  // namespace

TrackerConfig TrackerConfig::for_estimator(const EstimatorConfig& estimator) {
  TrackerConfig c;
  // The covariance is cov = a cov + new each hop, a = exp(-hop / integration): hop k back
  // weighs a^k (1 - a), so its mean age is hop a / (1 - a).
  if (estimator.sample_rate_hz > 0 && estimator.integration_s > 0 && estimator.hop_samples > 0) {
    const double hop_s = static_cast<double>(estimator.hop_samples) / estimator.sample_rate_hz;
    const double a = std::exp(-hop_s / estimator.integration_s);
    c.measurement_delay_s = hop_s * a / (1 - a);
  }
  return c;
}

Tracker::Tracker(const ArrayGeometry& geometry, const TrackerConfig& config)
    : config_(config),
      mount_(geometry.mount()),
      linear_(geometry.is_linear()),
      axis_a_rad_(geometry.axis_rad()) {
  if (config.max_tracks == 0 || config.max_tracks > kMaxTracks)
    throw std::invalid_argument("max_tracks " + std::to_string(config.max_tracks) +
                                " is outside [1, " + std::to_string(kMaxTracks) + "]");
}

void Tracker::reset() noexcept {
  count_ = 0;
  have_t_ = false;
  have_floor_ = false;
  floor_known_ = false;
  yaw_n_ = 0;
  yaw_head_ = 0;
}

void Tracker::add_yaw(double t_s, double yaw_rad) noexcept {
  if (!std::isfinite(t_s) || !std::isfinite(yaw_rad)) return;
  double v = yaw_rad;
  if (yaw_n_ > 0) {
    const std::size_t last = (yaw_head_ + kYawSamples - 1) % kYawSamples;
    if (t_s < yaw_t_[last]) return;  // out of order: ignored
    v = yaw_v_[last] + wrap_pi(yaw_rad - yaw_v_[last]);
  }
  yaw_t_[yaw_head_] = t_s;
  yaw_v_[yaw_head_] = v;
  yaw_head_ = (yaw_head_ + 1) % kYawSamples;
  yaw_n_ = std::min(yaw_n_ + 1, kYawSamples);
}

double Tracker::yaw_at(double t) const noexcept {
  if (yaw_n_ == 0) return 0;
  const std::size_t first = (yaw_head_ + kYawSamples - yaw_n_) % kYawSamples;
  const std::size_t last = (yaw_head_ + kYawSamples - 1) % kYawSamples;
  if (t <= yaw_t_[first]) return wrap_pi(yaw_v_[first]);
  if (t >= yaw_t_[last]) return wrap_pi(yaw_v_[last]);
  for (std::size_t k = 1; k < yaw_n_; ++k) {
    const std::size_t i = (first + k) % kYawSamples, h = (first + k - 1) % kYawSamples;
    if (yaw_t_[i] >= t) {
      const double span = yaw_t_[i] - yaw_t_[h];
      const double f = span > 0 ? (t - yaw_t_[h]) / span : 1.0;
      return wrap_pi(yaw_v_[h] + f * (yaw_v_[i] - yaw_v_[h]));
    }
  }
  return wrap_pi(yaw_v_[last]);
}

double Tracker::robot_azimuth(const Track& track, double t_s) const noexcept {
  return wrap_pi(track.azimuth_w_rad - yaw_at(t_s));
}
double Tracker::array_azimuth(const Track& track, double t_s) const noexcept {
  return robot_to_array(robot_azimuth(track, t_s), mount_);
}

void Tracker::predict(Track& t, double dt) const noexcept {
  if (dt <= 0) return;
  t.azimuth_w_rad = wrap_pi(t.azimuth_w_rad + t.rate_rad_s * dt);
  const double q = config_.accel_noise_rad_s2 * config_.accel_noise_rad_s2;
  const double paa = t.p_aa + dt * (2 * t.p_ar + dt * t.p_rr) + q * dt * dt * dt * dt / 4;
  const double par = t.p_ar + dt * t.p_rr + q * dt * dt * dt / 2;
  const double prr = t.p_rr + q * dt * dt;
  t.p_aa = paa, t.p_ar = par, t.p_rr = prr;
}

void Tracker::correct(Track& t, double z, double sigma) const noexcept {
  const double y = wrap_pi(z - t.azimuth_w_rad);
  const double s = t.p_aa + sigma * sigma;
  const double ka = t.p_aa / s, kr = t.p_ar / s;
  t.azimuth_w_rad = wrap_pi(t.azimuth_w_rad + ka * y);
  t.rate_rad_s += kr * y;
  const double paa = (1 - ka) * t.p_aa, par = (1 - ka) * t.p_ar, prr = t.p_rr - kr * t.p_ar;
  t.p_aa = paa, t.p_ar = par, t.p_rr = prr;
}

bool Tracker::level_gate(double level, double t, bool sure) noexcept {
  if (!(config_.detect_margin_db > 0) || !std::isfinite(level)) return true;
  const double dt = have_floor_ ? std::max(0.0, t - last_level_t_) : 0.0;
  last_level_t_ = t;
  if (!have_floor_) {
    have_floor_ = true;
    floor_db_ = floor_first_db_ = level;
  }
  const double margin = config_.detect_margin_db;
  const bool loud = level >= floor_db_ + margin;
  // Known once the level has moved by the margin: up from a floor heard first (noise, then a
  // sound), or down below the first level (a sound first, then the quiet after it).
  if (loud || floor_db_ <= floor_first_db_ - margin) floor_known_ = true;
  // A confident direction counts a little above the floor (a steady source the floor has crept
  // towards), not at it: there, confidence comes from the covariance's memory of a sound that
  // has just stopped.
  const bool pass = !floor_known_ || loud || (sure && level >= floor_db_ + kSureMarginDb);
  if (level < floor_db_) {
    floor_db_ += 0.5 * (level - floor_db_);  // down at once (a quieter hop is closer to the floor)
  } else if (!loud) {
    floor_db_ += (1 - std::exp(-dt / config_.floor_time_constant_s)) * (level - floor_db_);
  } else {
    floor_db_ = std::min(level, floor_db_ + config_.floor_rise_db_s * dt);
  }
  return pass;
}

std::size_t Tracker::update(const Estimate& e, std::span<BearingEvent> out) noexcept {
  const double t_hop = e.time_s();
  const double delay = std::max(0.0, config_.measurement_delay_s);
  const double t = t_hop - delay;  // when the estimate's sound was heard, on average
  const double dt = have_t_ ? t - last_t_ : 0.0;
  have_t_ = true;
  last_t_ = t;
  for (std::size_t i = 0; i < count_; ++i) predict(tracks_[i], dt);
  // End stale tracks (an unconfirmed one sooner).
  std::size_t kept = 0;
  for (std::size_t i = 0; i < count_; ++i) {
    const Track& tr = tracks_[i];
    const bool moving = tr.hits >= kYoungHits && std::abs(tr.rate_rad_s) > kMovingRadS;
    const double limit = tr.hits < config_.hits_to_confirm ? config_.tentative_silence_s
                         : moving ? std::max(config_.max_silence_s, config_.max_coast_s)
                                  : config_.max_silence_s;
    if (t - tr.last_s <= limit + 1e-9) tracks_[kept++] = tr;
  }
  count_ = kept;

  float best_conf = 0;
  for (const Doa& d : e.doas)
    if (std::isfinite(d.azimuth_rad)) best_conf = std::max(best_conf, d.confidence);
  const bool was_known = floor_known_;
  const bool level_ok = level_gate(e.level_db, t, best_conf >= config_.sure_confidence);
  if (floor_known_ && !was_known) {
    // The floor has just become known: tracks born on hops no louder than it were noise.
    std::size_t k2 = 0;
    for (std::size_t i = 0; i < count_; ++i)
      if (tracks_[i].level_db >= floor_db_ + config_.detect_margin_db) tracks_[k2++] = tracks_[i];
    count_ = k2;
  }

  const double yaw = yaw_at(t);
  // The directions taken, with their candidates in W (two for a linear array's mirror pair).
  struct Det {
    const Doa* d;
    double cand[2];
    std::size_t n_cand;
    double sigma;
    std::size_t track;
    double z;
  };
  Det det[kMaxSources];
  std::size_t n_det = 0;
  for (const Doa& d : e.doas) {
    if (n_det == kMaxSources) break;
    if (!(d.confidence >= config_.min_confidence_update) || !std::isfinite(d.azimuth_rad)) continue;
    if (!level_ok) continue;
    Det& x = det[n_det++];
    x.d = &d;
    const double z_b = array_to_robot(d.azimuth_rad, mount_);
    x.cand[0] = wrap_pi(z_b + yaw);
    x.n_cand = 1;
    if (d.mirrored && linear_) {
      const double axis_w = axis_a_rad_ + mount_.yaw_rad + yaw;
      x.cand[1] = wrap_pi(2 * axis_w - x.cand[0]);
      x.n_cand = 2;
    }
    x.sigma = config_.angle_noise_rad / std::max(0.1, static_cast<double>(d.confidence));
    x.track = kMaxTracks;
    x.z = x.cand[0];
  }
  // Association: the closest (direction, track) pairs inside their gates first, each direction
  // and each track once (a greedy global assignment: two sources crossing keep their tracks
  // better than each direction taking its nearest track in turn).
  bool used[kMaxTracks] = {};
  for (;;) {
    double best_d = 1e9;
    std::size_t bi = n_det, bt = count_, bc = 0;
    for (std::size_t i = 0; i < n_det; ++i) {
      if (det[i].track != kMaxTracks) continue;
      for (std::size_t k = 0; k < count_; ++k) {
        if (used[k]) continue;
        const double gate = config_.gate_rad + 3 * std::sqrt(std::max(tracks_[k].p_aa, 0.0));
        for (std::size_t c = 0; c < det[i].n_cand; ++c) {
          const double dist = angle_distance(det[i].cand[c], tracks_[k].azimuth_w_rad);
          if (dist <= gate && dist < best_d) best_d = dist, bi = i, bt = k, bc = c;
        }
      }
    }
    if (bi == n_det) break;
    det[bi].track = bt;
    det[bi].z = det[bi].cand[bc];
    used[bt] = true;
  }
  const std::size_t old_count = count_;
  for (std::size_t i = 0; i < n_det; ++i) {
    Det& x = det[i];
    if (x.track != kMaxTracks) {
      // Two tracks closer than the estimator resolves (crossing sources): the one peak lies
      // between them, so it moves the track it fed only a little and their rates carry them
      // through (a full correction drags both rates to the crossing point, and the tracks
      // then merge or lose their sources).
      // And where one of the two is far older (a source passing a reflection's track), the
      // peak is the older one's: the younger would take its detections in turn, each turn an
      // identity switch.
      double sigma = x.sigma;
      for (std::size_t k = 0; k < count_; ++k) {
        if (k == x.track || tracks_[k].hits < kYoungHits || tracks_[x.track].hits < kYoungHits ||
            !(angle_distance(tracks_[k].azimuth_w_rad, tracks_[x.track].azimuth_w_rad) <
              kUnresolvedRad))
          continue;
        sigma = std::max(sigma, kUnresolvedSigmaRad);
        bool k_free = true;  // the older track did not take a detection of its own this hop
        for (std::size_t j = 0; j < n_det; ++j) k_free = k_free && det[j].track != k;
        if (k_free && tracks_[k].hits >= kDominantHits * tracks_[x.track].hits) {
          x.track = k;
          double best = 1e9;
          for (std::size_t c = 0; c < x.n_cand; ++c) {
            const double dist = angle_distance(x.cand[c], tracks_[k].azimuth_w_rad);
            if (dist < best) best = dist, x.z = x.cand[c];
          }
          break;
        }
      }
      correct(tracks_[x.track], x.z, sigma);
      continue;
    }
    if (!(x.d->confidence >= config_.min_confidence_start) || count_ >= config_.max_tracks)
      continue;
    bool near = false;  // a second peak of a source a live track already took
    for (std::size_t k = 0; k < old_count && !near; ++k)
      for (std::size_t c = 0; c < x.n_cand; ++c)
        near = near ||
               angle_distance(x.cand[c], tracks_[k].azimuth_w_rad) < config_.birth_exclusion_rad;
    if (near) continue;
    Track nt;
    nt.id = next_id_;
    next_id_ = static_cast<std::uint8_t>(next_id_ == 255 ? 1 : next_id_ + 1);
    ++started_;
    nt.azimuth_w_rad = x.cand[0];
    nt.p_aa = x.sigma * x.sigma;
    nt.p_rr = 2.5;  // (rad/s)^2: a source may move at up to ~90 deg/s
    nt.first_s = t;
    x.track = count_++;
    tracks_[x.track] = nt;
  }
  // Two tracks on one source (one born from a second peak or a mirror image, or two that
  // converged) take its detections in turn, and each turn is an identity switch: merge them
  // into the older one. Two tracks close together but moving apart or crossing (rates that
  // differ beyond their uncertainty) are two sources and are kept.
  for (std::size_t a = 0; a < count_; ++a)
    for (std::size_t b = a + 1; b < count_; ++b) {
      Track& ta = tracks_[a];
      Track& tb = tracks_[b];
      // A young track's rate is not known yet (its uncertainty counts); an old one's, coasting
      // through a crossing, grows uncertain too, but it is not a duplicate for that.
      const double young_rr =
          (ta.hits < kYoungHits ? ta.p_rr : 0) + (tb.hits < kYoungHits ? tb.p_rr : 0);
      const double rate_tol = std::max(config_.merge_rate_rad_s, 2 * std::sqrt(young_rr));
      bool same = angle_distance(ta.azimuth_w_rad, tb.azimuth_w_rad) <= config_.merge_rad &&
                  std::abs(ta.rate_rad_s - tb.rate_rad_s) <= rate_tol;
      if (linear_ && !same) {  // mirror images: the image moves the other way
        const double axis_w = axis_a_rad_ + mount_.yaw_rad + yaw;
        same = angle_distance(ta.azimuth_w_rad, wrap_pi(2 * axis_w - tb.azimuth_w_rad)) <=
                   config_.merge_rad &&
               std::abs(ta.rate_rad_s + tb.rate_rad_s) <= rate_tol;
      }
      if (!same) continue;
      const bool keep_a = ta.first_s <= tb.first_s;
      const std::size_t gone = keep_a ? b : a, kept_i = keep_a ? a : b;
      // The detections that fed the track going now feed the one kept.
      for (std::size_t i = 0; i < n_det; ++i)
        if (det[i].track == gone) det[i].track = kept_i;
      if (tracks_[gone].last_s > tracks_[kept_i].last_s)
        tracks_[kept_i].last_s = tracks_[gone].last_s;
      tracks_[kept_i].hits += tracks_[gone].hits;
      for (std::size_t k = gone + 1; k < count_; ++k) tracks_[k - 1] = tracks_[k];
      --count_;
      for (std::size_t i = 0; i < n_det; ++i)
        if (det[i].track != kMaxTracks && det[i].track > gone) --det[i].track;
      b = a;  // start this row again
    }
  // One event per track per hop.
  bool emitted_track[kMaxTracks] = {};
  std::size_t emitted = 0;
  const double yaw_now = yaw_at(t_hop);
  for (std::size_t i = 0; i < n_det; ++i) {
    const Det& x = det[i];
    if (x.track == kMaxTracks || emitted_track[x.track]) continue;
    emitted_track[x.track] = true;
    Track& tr = tracks_[x.track];
    const Doa& d = *x.d;
    tr.last_s = t;
    ++tr.hits;
    tr.confidence = d.confidence;
    tr.mean_confidence += (d.confidence - tr.mean_confidence) / static_cast<float>(tr.hits);
    tr.mirrored = d.mirrored;
    tr.level_db += (e.level_db - tr.level_db) / static_cast<float>(tr.hits);
    if (tr.hits >= config_.hits_to_confirm && emitted < out.size()) {
      // Reported at the hop's own time: the state moved on by the measurement delay.
      const double az_w = wrap_pi(tr.azimuth_w_rad + tr.rate_rad_s * delay);
      BearingEvent ev;
      ev.first_frame = e.first_frame;
      ev.sample_rate_hz = e.sample_rate_hz;
      ev.azimuth_robot_rad = static_cast<float>(wrap_pi(az_w - yaw_now));
      ev.azimuth_array_rad = static_cast<float>(robot_to_array(wrap_pi(az_w - yaw_now), mount_));
      ev.confidence = d.confidence;
      ev.track = tr.id;
      ev.mirrored = d.mirrored;
      ev.level_db = e.level_db;
      out[emitted++] = ev;
    }
  }
  return emitted;
}

}  // namespace argonaut::direction
