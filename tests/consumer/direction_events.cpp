// Consumer of argonaut::direction_events alone (header-only event types, std only).
#include <argonaut/direction/events.hpp>

#include <cstdio>

int main() {
  argonaut::direction::BearingEvent e;
  e.first_frame = 48000;
  e.sample_rate_hz = 48000;
  if (e.time_s() != 1.0) return 1;
  std::puts("consumer_direction_events: ok");
  return 0;
}
