// The link benchmarks of issue 14 in the multi-robot world (multi_world.hpp), shared by the
// bench driver (tests/bench/bench_world.cpp, the figures in docs/PERFORMANCE.md) and the short
// forms in CI (tests/tools/multi_world_test.cpp):
//   - pair: two robots in one room exchange acknowledged messages, one at a time, the sender
//     alternating; every message must be delivered once and never taken by its sender from its
//     own speaker;
//   - crowd: several robots send acknowledged messages to random peers at random (Poisson)
//     times; every message must end delivered or reported failed, and the airtime lost to
//     collisions (from the ground truth of who spoke when) is measured.
// The robots see only their microphones: the ground truth is used to score, never to decide.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "multi_world.hpp"

namespace argonaut::tools {

struct PairConfig {
  int messages = 100;
  double snr_db = 0, rt60_s = 0.5;
  std::uint64_t seed = 1;
  double distance_m = 2.5;  ///< between the two robots
  double max_time_s = 0;    ///< 0: 30 s per message
};

struct LinkScore {
  int sent = 0;               ///< messages handed to the links
  int delivered = 0;          ///< delivered events at the senders
  int failed = 0;             ///< failed events at the senders
  int unreported = 0;         ///< neither delivered nor failed by the end
  int received_once = 0;      ///< messages their addressee received exactly once
  int received_twice = 0;     ///< messages an addressee received more than once
  int never_received = 0;     ///< messages their addressee never received
  int self_decoded = 0;       ///< a robot received a message it had sent itself
  int misdelivered = 0;       ///< received by a robot it was not addressed to
  int delivered_unheard = 0;  ///< delivered at the sender but never received (a false ack)
  std::uint64_t transmissions = 0, retries = 0, self_heard = 0, deferred_busy = 0;
  AirtimeStats airtime;
  double simulated_s = 0, wall_s = 0, render_wall_s = 0;
  /// One line of figures.
  [[nodiscard]] std::string summary() const;
};

/// @throws std::invalid_argument for a bad configuration.
[[nodiscard]] LinkScore run_pair(const PairConfig& config,
                                 const std::function<void(const std::string&)>& log = {});

struct CrowdConfig {
  int robots = 3;
  int messages = 60;            ///< in all, spread over the robots
  double mean_interval_s = 15;  ///< per robot, between its sends (exponential)
  double snr_db = 20, rt60_s = 0.4;
  std::uint64_t seed = 1;
  double radius_m = 1.5;  ///< robots on a circle of this radius in the room's middle
  /// The most simulated time after the last send for the links to settle (each message ends
  /// delivered or failed; queued messages wait their turn, so a backlog takes long to drain).
  double drain_s = 300;
};

[[nodiscard]] LinkScore run_crowd(const CrowdConfig& config,
                                  const std::function<void(const std::string&)>& log = {});

}  // namespace argonaut::tools
