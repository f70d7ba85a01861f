// Interferers: tone sweeps, espeak-ng speech babble, music-like tones.
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "argonaut/audio/channel_sim.hpp"
#include "argonaut/audio/file.hpp"
#include "argonaut/audio/resample.hpp"
#include "dsp.hpp"

extern char** environ;

namespace argonaut::audio {
namespace {

std::size_t frames_for(double duration_s, double rate_hz) {
  if (!(duration_s >= 0) || !(rate_hz > 0) || !std::isfinite(duration_s))
    throw std::invalid_argument("interferer: duration must be >= 0 and rate > 0");
  return static_cast<std::size_t>(std::llround(duration_s * rate_hz));
}

struct Voice {
  const char* name;
  const char* language;
};

constexpr std::array<Voice, 8> kVoices{{{"en+m1", "en"},
                                        {"en+f2", "en"},
                                        {"en+m3", "en"},
                                        {"en+f4", "en"},
                                        {"de", "de"},
                                        {"fr", "fr"},
                                        {"ru", "ru"},
                                        {"es", "es"}}};

const std::vector<std::string>& sentences(const std::string& language) {
  static const std::vector<std::string> en{
      "The robot crossed the hall and waited by the door.",
      "Please bring the blue box to the second table.",
      "We measured the battery twice before the test started.",
      "Nobody expected the meeting to run for three hours.",
      "Turn left at the corner, then follow the yellow line.",
      "The coffee machine on the fourth floor is broken again.",
      "She counted seven boxes and one empty crate.",
      "Our train leaves at half past nine tomorrow morning."};
  static const std::vector<std::string> de{"Der Roboter wartet neben der Tür auf das Signal.",
                                           "Bitte bring die Kiste in das zweite Zimmer.",
                                           "Wir haben die Messung am Morgen wiederholt."};
  static const std::vector<std::string> fr{"Le robot attend devant la porte du laboratoire.",
                                           "Nous avons mesuré la batterie deux fois ce matin.",
                                           "Tourne à gauche puis suis la ligne jaune."};
  static const std::vector<std::string> ru{"Робот ждёт у двери лаборатории.",
                                           "Мы измерили батарею два раза утром.",
                                           "Поверни налево и иди по жёлтой линии."};
  static const std::vector<std::string> es{"El robot espera junto a la puerta del laboratorio.",
                                           "Medimos la batería dos veces esta mañana."};
  if (language == "de") return de;
  if (language == "fr") return fr;
  if (language == "ru") return ru;
  if (language == "es") return es;
  return en;
}

// Runs espeak-ng (no shell) writing a WAV; returns its exit status, 127 if it could not start.
int run_espeak(const std::vector<std::string>& args) {
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, "/dev/null", O_WRONLY, 0);
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) return 127;
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return 127;
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128;
}

Buffer speak(const Voice& voice, int speed_wpm, int pitch, const std::string& text) {
  std::string tmpl =
      (std::filesystem::temp_directory_path() / "argonaut_babble_XXXXXX.wav").string();
  const int fd = mkstemps(tmpl.data(), 4);
  if (fd < 0) throw std::runtime_error("speech_babble: cannot create a temporary file");
  close(fd);
  const std::vector<std::string> args{
      "espeak-ng",           "-v", voice.name, "-s", std::to_string(speed_wpm), "-p",
      std::to_string(pitch), "-w", tmpl,       text};
  const int status = run_espeak(args);
  if (status != 0) {
    std::remove(tmpl.c_str());
    throw std::runtime_error(
        status == 127 ? "speech_babble: cannot run espeak-ng (is it installed and on PATH?)"
                      : "speech_babble: espeak-ng -v " + std::string(voice.name) +
                            " failed with status " + std::to_string(status));
  }
  Buffer b;
  try {
    b = read_file(tmpl);
  } catch (...) {
    std::remove(tmpl.c_str());
    throw;
  }
  std::remove(tmpl.c_str());
  return b;
}

}  // namespace

Buffer tone_sweep(double f0_hz, double f1_hz, double period_s, double duration_s,
                  double sample_rate_hz, double amplitude) {
  if (!(period_s > 0)) throw std::invalid_argument("tone_sweep: period_s must be > 0");
  const std::size_t n = frames_for(duration_s, sample_rate_hz);
  Buffer out(1, n, sample_rate_hz);
  double phase = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) / sample_rate_hz;
    const double u = std::fmod(t, period_s) / period_s;  // 0..1 over an up-down cycle
    const double tri = u < 0.5 ? 2 * u : 2 * (1 - u);
    const double f = f0_hz + (f1_hz - f0_hz) * tri;
    out.channel[0][i] = static_cast<float>(amplitude * std::sin(phase));
    phase += 2 * std::numbers::pi * f / sample_rate_hz;
    if (phase > 2 * std::numbers::pi) phase -= 2 * std::numbers::pi;
  }
  return out;
}

Buffer speech_babble(int talkers, double duration_s, double sample_rate_hz, std::uint64_t seed) {
  if (talkers < 1) throw std::invalid_argument("speech_babble: talkers must be >= 1");
  const std::size_t n = frames_for(duration_s, sample_rate_hz);
  Buffer out(1, n, sample_rate_hz);
  std::mt19937_64 rng(seed);
  for (int t = 0; t < talkers; ++t) {
    const Voice& voice =
        kVoices[static_cast<std::size_t>(t + static_cast<int>(rng() % 3)) % kVoices.size()];
    const int speed = 130 + static_cast<int>(rng() % 70);
    const int pitch = 25 + static_cast<int>(rng() % 50);
    const auto& pool = sentences(voice.language);
    // Enough words for the duration: ~2.5 words/s at these speeds, plus some.
    std::string text;
    const auto sentences_needed = static_cast<std::size_t>(duration_s / 2.5) + 1;
    for (std::size_t s = 0; s < sentences_needed; ++s) text += pool[rng() % pool.size()] + " ";
    Buffer clip = speak(voice, speed, pitch, text);
    if (clip.frames() == 0) continue;
    if (clip.sample_rate_hz != sample_rate_hz) clip = resample(clip, sample_rate_hz);
    const std::vector<float>& x = clip.channel[0];
    // Each talker at the same active level, starting at a random point of its speech, looping.
    const double p = active_power(x, sample_rate_hz);
    const double g = p > 0 ? 0.1 / std::sqrt(p) : 0.0;
    std::size_t pos = static_cast<std::size_t>(rng() % x.size());
    for (std::size_t i = 0; i < n; ++i) {
      out.channel[0][i] += static_cast<float>(g * x[pos]);
      if (++pos == x.size()) pos = 0;
    }
  }
  const double scale = 1.0 / std::sqrt(static_cast<double>(talkers));
  for (float& v : out.channel[0]) v = static_cast<float>(v * scale);
  return out;
}

Buffer music_tones(double duration_s, double sample_rate_hz, std::uint64_t seed) {
  const std::size_t n = frames_for(duration_s, sample_rate_hz);
  Buffer out(1, n, sample_rate_hz);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> chord_len(0.25, 0.9);
  std::uniform_int_distribution<int> root(48, 72);  // MIDI C3..C5
  constexpr std::array<std::array<int, 3>, 4> kChords{
      {{0, 4, 7}, {0, 3, 7}, {0, 5, 9}, {0, 4, 10}}};
  double t0 = 0;
  while (t0 < duration_s) {
    const double len = chord_len(rng);
    const int r = root(rng);
    const auto& chord = kChords[rng() % kChords.size()];
    const auto b = static_cast<std::size_t>(t0 * sample_rate_hz);
    const auto e = std::min(n, static_cast<std::size_t>((t0 + len * 1.5) * sample_rate_hz));
    for (int note : chord) {
      const double f = 440.0 * std::pow(2.0, (r + note - 69) / 12.0);
      for (std::size_t i = b; i < e; ++i) {
        const double t = static_cast<double>(i - b) / sample_rate_hz;
        const double env = std::min(1.0, t / 0.01) * std::exp(-t / (0.4 * len));
        double v = 0;
        for (int h = 1; h <= 5 && f * h < 0.45 * sample_rate_hz; ++h)
          v += std::sin(2 * std::numbers::pi * f * h * t) / h;
        out.channel[0][i] += static_cast<float>(0.08 * env * v);
      }
    }
    t0 += len;
  }
  return out;
}

}  // namespace argonaut::audio
