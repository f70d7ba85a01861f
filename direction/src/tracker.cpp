#include "argonaut/direction/tracker.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace argonaut::direction {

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

std::size_t Tracker::update(const Estimate& e, std::span<BearingEvent> out) noexcept {
  const double t = e.time_s();
  const double dt = have_t_ ? t - last_t_ : 0.0;
  have_t_ = true;
  last_t_ = t;
  for (std::size_t i = 0; i < count_; ++i) predict(tracks_[i], dt);
  // End stale tracks.
  std::size_t kept = 0;
  for (std::size_t i = 0; i < count_; ++i)
    if (t - tracks_[i].last_s <= config_.max_silence_s) tracks_[kept++] = tracks_[i];
  count_ = kept;

  const double yaw = yaw_at(t);
  bool used[kMaxTracks] = {};
  std::size_t emitted = 0;
  for (const Doa& d : e.doas) {
    if (!(d.confidence >= config_.min_confidence_update) || !std::isfinite(d.azimuth_rad)) continue;
    const double z_b = array_to_robot(d.azimuth_rad, mount_);
    double cand[2] = {wrap_pi(z_b + yaw), 0};
    std::size_t n_cand = 1;
    if (d.mirrored && linear_) {
      const double axis_w = axis_a_rad_ + mount_.yaw_rad + yaw;
      cand[1] = wrap_pi(2 * axis_w - cand[0]);
      n_cand = 2;
    }
    // Nearest unused track inside its gate.
    std::size_t best = count_;
    double best_d = 1e9, best_z = cand[0];
    for (std::size_t i = 0; i < count_; ++i) {
      if (used[i]) continue;
      const double gate = config_.gate_rad + 3 * std::sqrt(std::max(tracks_[i].p_aa, 0.0));
      for (std::size_t c = 0; c < n_cand; ++c) {
        const double dist = angle_distance(cand[c], tracks_[i].azimuth_w_rad);
        if (dist <= gate && dist < best_d) best = i, best_d = dist, best_z = cand[c];
      }
    }
    const double sigma = config_.angle_noise_rad / std::max(0.1, static_cast<double>(d.confidence));
    if (best == count_) {
      if (!(d.confidence >= config_.min_confidence_start) || count_ >= config_.max_tracks) continue;
      Track nt;
      nt.id = next_id_;
      next_id_ = static_cast<std::uint8_t>(next_id_ == 255 ? 1 : next_id_ + 1);
      ++started_;
      nt.azimuth_w_rad = cand[0];
      nt.p_aa = sigma * sigma;
      nt.p_rr = 1.0;  // (rad/s)^2: a source may move at up to ~60 deg/s
      nt.first_s = t;
      best = count_++;
      tracks_[best] = nt;
    } else {
      correct(tracks_[best], best_z, sigma);
    }
    Track& tr = tracks_[best];
    used[best] = true;
    tr.last_s = t;
    ++tr.hits;
    tr.confidence = d.confidence;
    tr.mean_confidence += (d.confidence - tr.mean_confidence) / static_cast<float>(tr.hits);
    tr.mirrored = d.mirrored;
    if (tr.hits >= config_.hits_to_confirm && emitted < out.size()) {
      BearingEvent ev;
      ev.first_frame = e.first_frame;
      ev.sample_rate_hz = e.sample_rate_hz;
      ev.azimuth_robot_rad = static_cast<float>(wrap_pi(tr.azimuth_w_rad - yaw));
      ev.azimuth_array_rad =
          static_cast<float>(robot_to_array(wrap_pi(tr.azimuth_w_rad - yaw), mount_));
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
