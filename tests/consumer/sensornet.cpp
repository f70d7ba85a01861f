// Consumer of argonaut::sensornet alone: COBS and CRC (Boost.Asio headers come with the target).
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
  std::puts("consumer_sensornet: ok");
  return 0;
}
