// bench-main: phonemes audio
// The phoneme benchmark: message success through simulated channels (the targets),
// false messages in long stretches of noise, speech and music, speed and memory.
//   bench_phonemes [--trials N] [--section NAME[,NAME...]] [--seed S] [--condition TEXT] [--fit]
//                  [--counters]   (the receivers' counters per condition, summed over its trials)
// Sections: noise room drift interference jammers two false speed oneshot memory (default: all).
// --condition runs only the conditions whose name contains TEXT.
// A message counts only if recovered exactly; a wrong accepted message is reported loudly.
//
// Seeds are portable: a condition's trials come from mt19937_64 seeded with the bench seed and
// the FNV-1a hash of the condition's name, and uniform numbers are drawn from the raw 64-bit
// output, so that any standard library gives the same tables (std::hash and the <random>
// distributions differ between libstdc++ and libc++; the noise inside audio::simulate is the
// audio module's).
//
// Fitted constants and their seed ranges (the figures in docs are from the scoring range only):
// - kReverberantKnownGainShare (phonemes/src/receiver_impl.hpp, 0.5) was chosen on the room
//   section's "RT60 1.0 s, no direct path" rows, 40 trials, bench seed 1. Fitting range: bench
//   seeds 1 to 999 with --fit. Scoring range: the room section by default adds kScoringSeedOffset
//   to the bench seed (seeds 1000001 and up), which no fitting run uses.
// - The jammed-symbol model (receiver_impl.hpp: kJamLitShare 0.5, kJamLogRange 13.8; the gain
//   estimate's cap at twice the median peak; the timing fit's one vote per symbol) was chosen
//   on the jammers section with --fit (bench seed 1, 10-20 trials) and the noise section.
//   Scoring range: the jammers section adds kScoringSeedOffset as the room section does.
#include <malloc.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include <argonaut/audio/channel_sim.hpp>
#include <argonaut/phonemes.hpp>

using namespace argonaut;
using namespace argonaut::phonemes;

namespace {

int g_trials = 20;
std::uint64_t g_seed = 1;
long g_wrong = 0;                // wrong messages accepted: must stay 0
std::string g_condition_filter;  // --condition: run only conditions whose name contains it

// The room section scores with these seeds unless --fit asks for the fitting range.
constexpr std::uint64_t kScoringSeedOffset = 1000000;
constexpr std::uint64_t kMaxFittingSeed = 999;
bool g_fit = false;
bool g_counters = false;           // --counters: print the receivers' counters per condition
ReceiverCounters g_counts;         // summed over the current condition's trials
std::uint64_t g_section_seed = 1;  // the seed of the section being run

// FNV-1a, 64 bit: a hash that is the same on every platform and standard library.
std::uint64_t fnv1a(std::string_view text) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (const char ch : text) {
    h ^= static_cast<unsigned char>(ch);
    h *= 0x100000001b3ull;
  }
  return h;
}

// Uniform in [0, 1) from 53 bits of the generator (std::uniform_real_distribution's algorithm
// differs between standard libraries).
double unit(std::mt19937_64& rng) {
  return static_cast<double>(rng() >> 11) * 0x1p-53;
}

std::string random_text(std::mt19937_64& rng, std::size_t n) {
  static const char kChars[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789";
  std::string s;
  for (std::size_t i = 0; i < n; ++i) s += kChars[rng() % 62];
  return s;
}

audio::Vec3 random_point(std::mt19937_64& rng, const audio::Vec3& room, double margin) {
  const double ux = unit(rng), uy = unit(rng), uz = unit(rng);  // in this order on every compiler
  return {margin + ux * (room.x - 2 * margin), margin + uy * (room.y - 2 * margin),
          0.3 + uz * (room.z - 0.6)};
}

struct Condition {
  explicit Condition(std::string condition_name, std::string profile_name = "default")
      : name(std::move(condition_name)), profile(std::move(profile_name)) {}
  std::string name;
  std::string profile;
  std::optional<double> snr_db;
  std::optional<double> rt60_s;
  bool direct_path = true;
  double drift = 0;
  std::optional<double> clip_db;
  enum class Interferer { none, babble, sweep, span_sweep, chirps } interferer = Interferer::none;
  double sir_db = 0;
  int talkers = 4;          ///< babble
  double sweep_cycles = 1;  ///< span_sweep: up-down cycles per message span
  double burst_min_s = 0.030, burst_max_s = 0.080, gap_max_s = 0.030;  ///< chirps
  bool sir_over_message_span = false;  ///< interferer power over the message's active span
  bool one_metre = false;              ///< source 1 m from the microphone (rooms)
};

// A pure tone sweeping linearly up and down across the profile's band, one up-down cycle per
// period_s (at least 0.5 s), from a random point of its cycle.
audio::Buffer span_sweep(const Profile& p, double period_s, double seconds, std::mt19937_64& rng) {
  period_s = std::max(0.5, period_s);
  const double lo = p.band_low_hz(), hi = p.band_high_hz();
  audio::Buffer out(1, static_cast<std::size_t>(seconds * 48000), 48000);
  const double u0 = unit(rng);
  double phase = 2 * 3.14159265358979 * unit(rng);
  for (std::size_t k = 0; k < out.channel[0].size(); ++k) {
    const double u = std::fmod(u0 + static_cast<double>(k) / 48000 / period_s, 1.0);
    const double f = lo + (hi - lo) * (u < 0.5 ? 2 * u : 2 * (1 - u));
    out.channel[0][k] = static_cast<float>(0.5 * std::sin(phase));
    phase = std::fmod(phase + 2 * 3.14159265358979 * f / 48000, 2 * 3.14159265358979);
  }
  return out;
}

// Another robot's chirps: a stream of pure-tone bursts of random length (burst_min_s to
// burst_max_s) at random frequencies in the profile's band, with random gaps (0 to gap_max_s),
// each burst with 2 ms raised-cosine ramps.
audio::Buffer robot_chirps(const Profile& p, const Condition& c, double seconds,
                           std::mt19937_64& rng) {
  const double lo = p.band_low_hz(), hi = p.band_high_hz(), rate = 48000;
  audio::Buffer out(1, static_cast<std::size_t>(seconds * rate), rate);
  auto& x = out.channel[0];
  std::size_t at = 0;
  const double ramp = 0.002 * rate;
  while (at < x.size()) {
    const double f = lo + (hi - lo) * unit(rng);
    const auto n = static_cast<std::size_t>(
        (c.burst_min_s + (c.burst_max_s - c.burst_min_s) * unit(rng)) * rate);
    const double phase = 2 * 3.14159265358979 * unit(rng);
    for (std::size_t k = 0; k < n && at + k < x.size(); ++k) {
      const double t = static_cast<double>(k);
      const double edge = std::min(t, static_cast<double>(n) - t);
      const double w = edge < ramp ? 0.5 - 0.5 * std::cos(3.14159265358979 * edge / ramp) : 1.0;
      x[at + k] =
          static_cast<float>(0.5 * w * std::sin(phase + 2 * 3.14159265358979 * f * t / rate));
    }
    at += n + static_cast<std::size_t>(c.gap_max_s * unit(rng) * rate);
  }
  return out;
}

// Runs g_trials random 16-character messages through the condition; returns messages recovered.
int run_condition(const Condition& c) {
  const Profile p = profile_by_name(c.profile);
  std::mt19937_64 rng(g_section_seed * 7919 + fnv1a(c.name));
  int ok = 0;
  for (int t = 0; t < g_trials; ++t) {
    Message m{static_cast<std::uint8_t>(rng() % 255),
              static_cast<std::uint8_t>(rng() % 255),
              random_text(rng, 16),
              {}};
    audio::Emitter e;
    e.signal = synthesize(p, m, 48000);
    e.clock_drift = c.drift;
    audio::ChannelConfig cfg;
    cfg.seed = rng();
    cfg.snr_db = c.snr_db;
    cfg.clip_db_below_peak = c.clip_db;
    cfg.lead_in_s = 0.3 + 0.4 * static_cast<double>(rng() % 1000) / 1000.0;
    if (c.rt60_s) {
      audio::RoomConfig room;
      const double ux = unit(rng), uy = unit(rng), uz = unit(rng);
      room.size_m = {4 + 4 * ux, 3 + 4 * uy, 2.5 + uz};
      room.rt60_s = *c.rt60_s;
      room.direct_path = c.direct_path;
      room.seed = rng();
      cfg.room = room;
      // source and microphone 1 to 4 m apart
      for (int k = 0; k < 100; ++k) {
        e.position_m = random_point(rng, room.size_m, 0.5);
        cfg.mics = {random_point(rng, room.size_m, 0.5)};
        const double dx = e.position_m.x - cfg.mics[0].x, dy = e.position_m.y - cfg.mics[0].y,
                     dz = e.position_m.z - cfg.mics[0].z;
        const double d = std::sqrt(dx * dx + dy * dy + dz * dz);
        if (d >= 1 && d <= 4) break;
      }
      if (c.one_metre) {
        // The microphone 1 m from the source in a random horizontal direction, inside the room.
        e.position_m = {room.size_m.x / 2, room.size_m.y / 2, 1.2};
        const double a = 2 * 3.14159265358979 * static_cast<double>(rng() % 10000) / 10000.0;
        cfg.mics = {{e.position_m.x + std::cos(a), e.position_m.y + std::sin(a), 1.2}};
      }
    } else {
      e.position_m = {1, 1, 1};
      cfg.mics = {{2, 1, 1}};
    }
    std::vector<audio::Emitter> emitters{e};
    if (c.interferer != Condition::Interferer::none) {
      audio::Emitter i;
      const double seconds = e.signal.duration_s() + 2;
      constexpr double kMessageStartS = 0.7;
      switch (c.interferer) {
        case Condition::Interferer::babble:
          i.signal = audio::speech_babble(c.talkers, seconds, 48000, rng());
          break;
        case Condition::Interferer::sweep:
          i.signal = audio::tone_sweep(p.band_low_hz(), p.band_high_hz(), 1.7, seconds, 48000);
          break;
        case Condition::Interferer::span_sweep:
          i.signal = span_sweep(p, e.signal.duration_s() / c.sweep_cycles, seconds, rng);
          break;
        case Condition::Interferer::chirps:
          i.signal = robot_chirps(p, c, seconds, rng);
          break;
        case Condition::Interferer::none:
          break;
      }
      // SIR: the interferer's active power against the clean message's, both as emitted; or
      // (sir_over_message_span) the interferer's mean power over the samples where the
      // message is active.
      const double ps = audio::active_power(e.signal.channel[0], 48000);
      double pi = audio::active_power(i.signal.channel[0], 48000);
      if (c.sir_over_message_span) {
        const audio::SampleSpan span = audio::active_span(e.signal.channel[0], 48000);
        const auto offset = static_cast<std::size_t>(kMessageStartS * 48000);
        double sum = 0;
        for (std::size_t k = span.begin; k < span.end; ++k) {
          const double v = i.signal.channel[0][offset + k];
          sum += v * v;
        }
        pi = sum / static_cast<double>(std::max<std::size_t>(1, span.end - span.begin));
      }
      i.gain = std::sqrt(ps / pi * std::pow(10.0, -c.sir_db / 10));
      // As far from the microphone as the sender (the mirror image through the microphone), so
      // that the SIR at the microphone is the SIR as emitted.
      const auto& mic = cfg.mics[0];
      i.position_m = {2 * mic.x - e.position_m.x, 2 * mic.y - e.position_m.y, e.position_m.z};
      // The interferer starts first and outlasts the message.
      i.start_s = 0;
      emitters[0].start_s = kMessageStartS;
      emitters.push_back(i);
    }
    const audio::Buffer heard = audio::simulate(cfg, emitters);
    bool got = false;
    struct Collect final : FrameSink {
      std::vector<Frame> frames;
      void on_frame(const Frame& f) override { frames.push_back(f); }
    } collect;
    Receiver rx(p, heard.sample_rate_hz);
    audio::BlockCutter cut(heard);
    while (const auto* view = cut.next(4096)) rx.process(*view, collect);
    rx.flush(collect);
    const auto& k = rx.counters();
    g_counts.detections += k.detections;
    g_counts.rejected_detections += k.rejected_detections;
    g_counts.header_failures += k.header_failures;
    g_counts.headers_ok += k.headers_ok;
    g_counts.frames_damaged += k.frames_damaged;
    for (const auto& f : collect.frames) {
      if (!f.ok) continue;
      if (f.text() == m.text && f.from == m.from && f.to == m.to)
        got = true;
      else {
        ++g_wrong;
        std::printf("!! WRONG MESSAGE ACCEPTED in %s: '%.*s'\n", c.name.c_str(),
                    static_cast<int>(f.length), f.payload.data());
      }
    }
    ok += got;
  }
  return ok;
}

void row(const Condition& c) {
  if (c.name.find(g_condition_filter) == std::string::npos) return;
  const auto t0 = std::chrono::steady_clock::now();
  g_counts = {};
  const int ok = run_condition(c);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("| %-44s | %-9s | %2d/%-2d | %5.1f s |", c.name.c_str(), c.profile.c_str(), ok,
              g_trials, s);
  if (g_counters)
    std::printf(" detections %llu, rejected %llu, headers failed %llu / ok %llu, damaged %llu |",
                static_cast<unsigned long long>(g_counts.detections),
                static_cast<unsigned long long>(g_counts.rejected_detections),
                static_cast<unsigned long long>(g_counts.header_failures),
                static_cast<unsigned long long>(g_counts.headers_ok),
                static_cast<unsigned long long>(g_counts.frames_damaged));
  std::printf("\n");
  std::fflush(stdout);
}

void header(const char* title) {
  std::printf("\n### %s\n\n| condition | profile | ok | time |\n|---|---|---|---|\n", title);
}

std::string fmt(const char* f, double v) {
  char b[96];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

void section_noise() {
  header("White noise (SNR over the message's active span, noise flat 0-24 kHz at 48 kHz)");
  for (double snr : {-12.0, -14.0, -15.0, -16.0, -17.0, -18.0}) {
    Condition c{fmt("white noise %.0f dB", snr)};
    c.snr_db = snr;
    row(c);
  }
  for (double snr : {-20.0, -22.0, -23.0, -24.0, -25.0, -26.0}) {
    Condition c{fmt("white noise %.0f dB", snr), "robust"};
    c.snr_db = snr;
    row(c);
  }
  for (double snr : {-8.0, -10.0, -12.0}) {
    Condition c{fmt("white noise %.0f dB", snr), "letters"};
    c.snr_db = snr;
    row(c);
  }
}

void section_room() {
  g_section_seed = g_fit ? g_seed : g_seed + kScoringSeedOffset;
  std::printf("\nroom section: seed %llu (%s range)\n",
              static_cast<unsigned long long>(g_section_seed), g_fit ? "fitting" : "scoring");
  header(g_fit ? "Rooms, FITTING seeds (random shoebox 4-8 x 3-7 x 2.5-3.5 m, source 1-4 m from "
                 "the microphone)"
               : "Rooms (random shoebox 4-8 x 3-7 x 2.5-3.5 m, source 1-4 m from the microphone)");
  for (std::optional<double> snr :
       {std::optional<double>{}, std::optional<double>{0.0}, std::optional<double>{-8.0},
        std::optional<double>{-12.0}, std::optional<double>{-14.0}}) {
    Condition c{"RT60 0.6 s, direct path, " +
                (snr ? fmt("SNR %.0f dB", *snr) : std::string("no noise"))};
    c.rt60_s = 0.6;
    c.snr_db = snr;
    row(c);
  }
  for (std::optional<double> snr :
       {std::optional<double>{}, std::optional<double>{0.0}, std::optional<double>{-6.0}}) {
    Condition c{"RT60 1.0 s, no direct path, " +
                (snr ? fmt("SNR %.0f dB", *snr) : std::string("no noise"))};
    c.rt60_s = 1.0;
    c.direct_path = false;
    c.snr_db = snr;
    row(c);
  }
  Condition r{"RT60 0.6 s, direct path, SNR -20 dB", "robust"};
  r.rt60_s = 0.6;
  r.snr_db = -20;
  row(r);
  for (std::optional<double> snr : {std::optional<double>{}, std::optional<double>{-10.0}}) {
    Condition q{
        "RT60 1.0 s, no direct path, " + (snr ? fmt("SNR %.0f dB", *snr) : std::string("no noise")),
        "robust"};
    q.rt60_s = 1.0;
    q.direct_path = false;
    q.snr_db = snr;
    row(q);
  }
  // One metre from the microphone: the direct sound at its 1 m level, so the threshold compares
  // with plain noise without the distance loss.
  for (double snr : {-10.0, -12.0, -14.0}) {
    Condition m{"RT60 0.6 s, direct path, 1 m, " + fmt("SNR %.0f dB", snr)};
    m.rt60_s = 0.6;
    m.snr_db = snr;
    m.one_metre = true;
    row(m);
  }
  g_section_seed = g_seed;
}

void section_drift() {
  header("Clock drift (sender clock relative to the receiver)");
  for (double drift : {-0.02, -0.01, 0.01, 0.02}) {
    for (double snr : {-14.0, -15.0, -16.0}) {
      Condition c{fmt("drift %+.0f %%, ", drift * 100) + fmt("SNR %.0f dB", snr)};
      c.drift = drift;
      c.snr_db = snr;
      row(c);
    }
  }
}

void section_interference() {
  header("Interference and clipping");
  Condition b{"speech babble (4 talkers) SIR -15 dB"};
  b.interferer = Condition::Interferer::babble;
  b.sir_db = -15;
  row(b);
  Condition s{"in-band tone sweep SIR -10 dB"};
  s.interferer = Condition::Interferer::sweep;
  s.sir_db = -10;
  row(s);
  Condition s2{"in-band tone sweep SIR -15 dB"};
  s2.interferer = Condition::Interferer::sweep;
  s2.sir_db = -15;
  row(s2);
  Condition k{"clipped 20 dB below peak"};
  k.clip_db = 20;
  row(k);
  Condition k2{"clipped 20 dB below peak, SNR -10 dB"};
  k2.clip_db = 20;
  k2.snr_db = -10;
  row(k2);
}

// The independent benchmark's interference conditions as issue 13 words them (SIR over the
// message's active span), and variants of our own (the independent runs use others). Fitting
// range: bench seeds 1 to 999 with --fit; scoring: seed + kScoringSeedOffset (the default).
void section_jammers() {
  g_section_seed = g_fit ? g_seed : g_seed + kScoringSeedOffset;
  std::printf("\njammers section: seed %llu (%s range)\n",
              static_cast<unsigned long long>(g_section_seed), g_fit ? "fitting" : "scoring");
  header("In-band jammers, SIR over the message's active span");
  for (const std::string name : {"robust", "default"}) {
    for (double cycles : {1.0, 0.5, 2.0, 4.0}) {
      for (double sir : {-4.0, -8.0, -10.0, -15.0}) {
        if (cycles != 1.0 && sir != -10.0) continue;
        Condition c{fmt("sweep %.1f cycles/message, ", cycles) + fmt("SIR %.0f dB", sir), name};
        c.interferer = Condition::Interferer::span_sweep;
        c.sweep_cycles = cycles;
        c.sir_db = sir;
        c.sir_over_message_span = true;
        row(c);
      }
    }
    struct Bursts {
      double min_s, max_s, gap_s;
    };
    for (const Bursts b : {Bursts{0.030, 0.080, 0.030}, Bursts{0.010, 0.030, 0.010},
                           Bursts{0.080, 0.200, 0.050}, Bursts{0.030, 0.080, 0.0}}) {
      for (double sir : {-10.0, -15.0}) {
        if (sir != -10.0 && b.min_s != 0.030) continue;
        Condition c{fmt("chirps %.0f-", b.min_s * 1000) + fmt("%.0f ms, ", b.max_s * 1000) +
                        fmt("gaps 0-%.0f ms, ", b.gap_s * 1000) + fmt("SIR %.0f dB", sir),
                    name};
        c.interferer = Condition::Interferer::chirps;
        c.burst_min_s = b.min_s;
        c.burst_max_s = b.max_s;
        c.gap_max_s = b.gap_s;
        c.sir_db = sir;
        c.sir_over_message_span = true;
        row(c);
      }
    }
    for (int talkers : {5, 3, 8}) {
      for (double sir : {-15.0, -18.0}) {
        if (talkers != 5 && sir != -15.0) continue;
        Condition c{fmt("babble %.0f talkers, ", talkers) + fmt("SIR %.0f dB", sir), name};
        c.interferer = Condition::Interferer::babble;
        c.talkers = talkers;
        c.sir_db = sir;
        c.sir_over_message_span = true;
        row(c);
      }
    }
  }
  g_section_seed = g_seed;
}

void section_two() {
  header("Two senders at once on separate bands (default and default@1), overlapping in time");
  std::mt19937_64 rng(g_seed);
  int both = 0;
  const Profile a = profile_by_name("default"), b = profile_by_name("default@1");
  for (int t = 0; t < g_trials; ++t) {
    Message ma{1, 3, random_text(rng, 16), 0}, mb{2, 3, random_text(rng, 16), 0};
    std::vector<audio::Emitter> e(2);
    e[0].signal = synthesize(a, ma, 48000);
    e[1].signal = synthesize(b, mb, 48000);
    e[0].position_m = {1.5, 1.5, 1.2};
    e[1].position_m = {4.5, 3.5, 1.2};
    e[1].start_s = 0.1 + 1.2 * static_cast<double>(rng() % 1000) / 1000.0;
    audio::ChannelConfig cfg;
    cfg.room = audio::RoomConfig{};
    cfg.room->rt60_s = 0.4;
    cfg.room->seed = rng();
    cfg.mics = {{3.0, 2.5, 1.0}};
    cfg.snr_db = -5;
    cfg.seed = rng();
    const audio::Buffer heard = audio::simulate(cfg, e);
    bool got_a = false, got_b = false;
    for (const auto& f : decode_buffer(a, heard)) got_a |= f.ok && f.text() == ma.text;
    for (const auto& f : decode_buffer(b, heard)) got_b |= f.ok && f.text() == mb.text;
    both += got_a && got_b;
  }
  std::printf("| both decoded, RT60 0.4 s, SNR -5 dB | default + default@1 | %d/%d | |\n", both,
              g_trials);
}

void section_false() {
  header("False messages: one hour each of noise, speech babble and music-like tones");
  std::printf(
      "| input | profile | detector firings | headers decoded | header passes | frames accepted "
      "|\n|---|---|---|---|---|---|\n");
  const double rate = 16000;
  for (const std::string kind : {"white noise", "speech babble", "music tones"}) {
    for (const std::string name : {"default", "robust", "letters"}) {
      const Profile p = profile_by_name(name);
      Receiver rx(p, rate);
      struct Count final : FrameSink {
        long ok = 0, damaged = 0;
        void on_frame(const Frame& f) override { (f.ok ? ok : damaged)++; }
      } sink;
      std::mt19937_64 rng(g_seed + 17);
      // 60 different one-minute pieces, each streamed through the same receiver.
      audio::Buffer minute;
      for (int piece = 0; piece < 60; ++piece) {
        if (kind == "white noise") {
          minute = audio::Buffer(1, static_cast<std::size_t>(60 * rate), rate);
          audio::add_noise(minute, 0.05, audio::NoiseColour::white, rng());
        } else if (kind == "speech babble") {
          if (piece % 10 == 0) minute = audio::speech_babble(3, 60, rate, rng());
        } else {
          minute = audio::music_tones(60, rate, rng());
        }
        audio::BlockCutter cut(minute, static_cast<std::int64_t>(piece * 60 * rate));
        while (const auto* v = cut.next(4096)) rx.process(*v, sink);
      }
      rx.flush(sink);
      const auto& k = rx.counters();
      std::printf("| %s | %s | %llu | %llu | %llu | %ld |\n", kind.c_str(), name.c_str(),
                  static_cast<unsigned long long>(k.detections),
                  static_cast<unsigned long long>(k.headers_ok + k.header_failures),
                  static_cast<unsigned long long>(k.headers_ok), sink.ok);
      g_wrong += sink.ok;
      std::fflush(stdout);
    }
  }
}

void section_speed() {
  header("Speed (one core): streaming decode of 10 s at 48 kHz holding one message");
  std::printf("| profile | block | x real time |\n|---|---|---|\n");
  for (const std::string name : {"default", "robust", "letters"}) {
    const Profile p = profile_by_name(name);
    Message m{1, 2, "speed test 12345", {}};
    audio::Buffer sound(1, 48000 * 10, 48000);
    const audio::Buffer msg = synthesize(p, m, 48000);
    audio::mix_into(sound, msg, 48000, 1.0);
    audio::add_noise(sound, 1e-4, audio::NoiseColour::white, 3);
    for (std::size_t block : {256u, 4096u}) {
      Receiver rx(p, 48000);
      struct Count final : FrameSink {
        int ok = 0;
        void on_frame(const Frame& f) override { ok += f.ok; }
      } sink;
      const auto t0 = std::chrono::steady_clock::now();
      audio::BlockCutter cut(sound);
      while (const auto* v = cut.next(block)) rx.process(*v, sink);
      rx.flush(sink);
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::printf("| %s | %zu | %.0f%s |\n", name.c_str(), block, 10.0 / s,
                  sink.ok == 1 ? "" : " (message lost!)");
    }
  }
}

// One-shot decode of 10 s at 48 kHz holding one message, as the Python module's decode() does
// it (a fresh receiver, the whole signal, flush): the receiver's construction counts. Not
// inlined, so that tools/bench-decode-speed.sh can count its instructions alone with
// valgrind --toggle-collect=*decode_once*.
[[gnu::noinline]] int decode_once(const Profile& p, const audio::Buffer& sound) {
  Receiver rx(p, sound.sample_rate_hz);
  struct Count final : FrameSink {
    int ok = 0;
    void on_frame(const Frame& f) override { ok += f.ok; }
  } sink;
  audio::BlockCutter cut(sound);
  while (const auto* v = cut.next(4096)) rx.process(*v, sink);
  rx.flush(sink);
  return sink.ok;
}

void section_oneshot() {
  std::printf("\n### Speed (one core): one-shot decode of 10 s at 48 kHz holding one message\n\n");
  std::printf("| profile | runs | best x real time | messages |\n|---|---|---|---|\n");
  const Profile p = profile_by_name("default");
  audio::Buffer sound(1, 48000 * 10, 48000);
  audio::mix_into(sound, synthesize(p, Message{1, 2, "speed test 12345", {}}, 48000), 48000, 1.0);
  audio::add_noise(sound, 1e-4, audio::NoiseColour::white, 3);
  const int runs = std::max(1, g_trials);
  double best_s = 1e9;
  int ok = 0;
  for (int r = 0; r < runs; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    ok = decode_once(p, sound);
    best_s = std::min(best_s,
                      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  std::printf("| default | %d | %.0f | %d |\n", runs, 10.0 / best_s, ok);
}

void section_memory() {
  header("Memory: the receiver's own state");
  std::printf(
      "mallinfo2 counts blocks in glibc's per-thread cache as in use, so it may overstate;\n"
      "ctest -R phonemes_alloc_test prints the exact figure (every malloc counted).\n\n");
  std::printf("| profile | input rate | measured (mallinfo2 in-use bytes) |\n|---|---|---|\n");
  // FFTW's planner and libsoxr keep process-wide tables after their first use: build one
  // receiver first so that the figures are the receiver's own.
  { Receiver warm_up(profile_by_name("default"), 48000); }
  for (const std::string name : {"default", "robust", "letters"}) {
    for (double rate : {16000.0, 48000.0}) {
      const auto before = mallinfo2();
      auto rx = std::make_unique<Receiver>(profile_by_name(name), rate);
      const auto after = mallinfo2();
      std::printf("| %s | %.0f | %zu |\n", name.c_str(), rate,
                  static_cast<std::size_t>(after.uordblks + after.hblkhd - before.uordblks -
                                           before.hblkhd));
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::set<std::string> sections;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--trials") && i + 1 < argc)
      g_trials = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--seed") && i + 1 < argc)
      g_seed = std::strtoull(argv[++i], nullptr, 10);
    else if (!std::strcmp(argv[i], "--condition") && i + 1 < argc)
      g_condition_filter = argv[++i];
    else if (!std::strcmp(argv[i], "--fit"))
      g_fit = true;
    else if (!std::strcmp(argv[i], "--counters"))
      g_counters = true;
    else if (!std::strcmp(argv[i], "--section") && i + 1 < argc) {
      std::string list = argv[++i];
      std::size_t start = 0;
      while (true) {
        const auto comma = list.find(',', start);
        sections.insert(list.substr(start, comma - start));
        if (comma == std::string::npos) break;
        start = comma + 1;
      }
    } else {
      std::fprintf(stderr,
                   "usage: bench_phonemes [--trials N] [--seed S] [--section "
                   "noise,room,drift,interference,jammers,two,false,speed,oneshot,memory] "
                   "[--condition TEXT] "
                   "[--fit] [--counters]\n");
      return 2;
    }
  }
  if (g_seed == 0 || g_seed > kMaxFittingSeed) {
    std::fprintf(stderr,
                 "bench_phonemes: --seed must be 1 to %llu (the room section adds %llu "
                 "to score on seeds no fit used)\n",
                 static_cast<unsigned long long>(kMaxFittingSeed),
                 static_cast<unsigned long long>(kScoringSeedOffset));
    return 2;
  }
  g_section_seed = g_seed;
  auto want = [&](const char* s) { return sections.empty() || sections.count(s); };
  std::printf("# bench_phonemes: %d trials per condition, seed %llu\n", g_trials,
              static_cast<unsigned long long>(g_seed));
  if (want("memory")) section_memory();
  if (want("speed")) section_speed();
  if (want("oneshot")) section_oneshot();
  if (want("noise")) section_noise();
  if (want("room")) section_room();
  if (want("drift")) section_drift();
  if (want("interference")) section_interference();
  if (want("jammers")) section_jammers();
  if (want("two")) section_two();
  if (want("false")) section_false();
  std::printf("\nwrong messages accepted: %ld\n", g_wrong);
  return g_wrong == 0 ? 0 : 1;
}
