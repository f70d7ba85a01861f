// Consumer of argonaut::sensornet alone: COBS, CRC and a node on a ManualClock (Boost.Asio headers
// come with the target).
#include <argonaut/sensornet.hpp>

#include <array>
#include <cstddef>
#include <cstdio>

int main() {
  using namespace argonaut::sensornet;
  const std::array<std::byte, 4> in{std::byte{1}, std::byte{0}, std::byte{2}, std::byte{3}};
  std::array<std::byte, 16> coded{}, back{};
  const std::size_t n = cobs_encode(in, coded);
  const std::size_t m = cobs_decode(std::span<const std::byte>(coded.data(), n), back);
  if (m != in.size() || back[2] != std::byte{2}) return 1;
  if (crc32c(in) == crc32c(std::span<const std::byte>(back.data(), 3))) return 1;
  boost::asio::io_context io;
  auto [a, b] = LoopbackLink::make_pair(io);
  if (!a || !b) return 1;
  // The clock seam: a node on a ManualClock, stepped by poll() (steady_time() is the default).
  ManualClock clock;
  NodeConfig c;
  c.tick = std::chrono::microseconds{0};
  c.clock = &clock;
  Node node(io, c);
  node.add_link(*a);
  node.start();
  clock.advance(std::chrono::seconds(1));
  node.poll(clock.now());  // sends the first heartbeat
  if (a->counters().frames_tx != 1 || steady_time().now() == Clock::time_point{}) return 1;
  std::puts("consumer_sensornet: ok");
  return 0;
}
