// bench-main: audio phonemes direction motion
// The multi-robot link benchmarks of issue 14 (tools/argonaut/world_bench.hpp; figures and
// commands in docs/PERFORMANCE.md, "Robots that talk"):
//   bench_world pair  [--messages 100] [--snr 0] [--rt60 0.5] [--seed 1] [--verbose]
//   bench_world crowd [--robots 3] [--messages 60] [--interval 15] [--snr 20] [--rt60 0.4]
//                     [--seed 1] [--verbose]
// Targets: pair: every message delivered, none received twice, none taken by its sender from
// its own speaker; crowd: no message lost without a delivery-failed report, airtime lost to
// collisions <= 10 %. Exit 0 when the targets are met, 1 when not, 2 on bad arguments.
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <stdexcept>
#include <string>

#include "world_bench.hpp"

namespace {

int usage() {
  std::fprintf(stderr,
               "usage: bench_world pair [--messages N] [--snr DB] [--rt60 S] [--seed N] "
               "[--verbose]\n"
               "       bench_world crowd [--robots N] [--messages N] [--interval S] [--snr DB] "
               "[--rt60 S] [--seed N] [--verbose]\n");
  return 2;
}

bool number(const char* s, double& out) {
  char* end = nullptr;
  out = std::strtod(s, &end);
  return end != s && *end == '\0' && out == out;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace argonaut::tools;
  if (argc < 2) return usage();
  const std::string what = argv[1];
  if (what != "pair" && what != "crowd") return usage();
  PairConfig pair;
  CrowdConfig crowd;
  bool verbose = false;
  for (int i = 2; i < argc; ++i) {
    const std::string o = argv[i];
    if (o == "--verbose") {
      verbose = true;
      continue;
    }
    double v = 0;
    if (i + 1 >= argc || !number(argv[i + 1], v)) return usage();
    ++i;
    if (o == "--messages")
      pair.messages = crowd.messages = static_cast<int>(v);
    else if (o == "--snr")
      pair.snr_db = crowd.snr_db = v;
    else if (o == "--rt60")
      pair.rt60_s = crowd.rt60_s = v;
    else if (o == "--seed")
      pair.seed = crowd.seed = static_cast<std::uint64_t>(v);
    else if (o == "--robots" && what == "crowd")
      crowd.robots = static_cast<int>(v);
    else if (o == "--interval" && what == "crowd")
      crowd.mean_interval_s = v;
    else
      return usage();
  }
  const auto log = [](const std::string& s) { std::printf("%s\n", s.c_str()); };
  try {
    if (what == "pair") {
      std::printf(
          "bench_world pair: 2 robots %.1f m apart, %d acknowledged messages, SNR %g dB, "
          "RT60 %g s, seed %llu\n",
          pair.distance_m, pair.messages, pair.snr_db, pair.rt60_s,
          static_cast<unsigned long long>(pair.seed));
      const LinkScore s = run_pair(pair, verbose ? log : std::function<void(const std::string&)>{});
      std::printf("%s\n", s.summary().c_str());
      const bool ok = s.delivered == s.sent && s.received_twice == 0 && s.self_decoded == 0 &&
                      s.received_once == s.sent && s.misdelivered == 0;
      std::printf("target (all delivered once, none self-decoded): %s\n", ok ? "met" : "MISSED");
      return ok ? 0 : 1;
    }
    std::printf(
        "bench_world crowd: %d robots, %d acknowledged messages at random (mean %g s "
        "per robot), SNR %g dB, RT60 %g s, seed %llu\n",
        crowd.robots, crowd.messages, crowd.mean_interval_s, crowd.snr_db, crowd.rt60_s,
        static_cast<unsigned long long>(crowd.seed));
    const LinkScore s = run_crowd(crowd, verbose ? log : std::function<void(const std::string&)>{});
    std::printf("%s\n", s.summary().c_str());
    const bool ok = s.unreported == 0 && s.received_twice == 0 && s.self_decoded == 0 &&
                    s.delivered_unheard == 0 && s.airtime.lost_fraction() <= 0.10;
    std::printf("target (none lost unreported, collisions <= 10 %% of airtime): %s\n",
                ok ? "met" : "MISSED");
    return ok ? 0 : 1;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "bench_world: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_world: %s\n", e.what());
    return 1;
  }
}
