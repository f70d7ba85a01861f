// fuzz: sensornet
// Frame decoders: COBS, frame v2, path addresses, CAN reassembly.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "argonaut/sensornet.hpp"

using namespace argonaut::sensornet;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::byte> in(reinterpret_cast<const std::byte*>(data), size);
  std::array<std::byte, 4096> out{};
  const std::size_t n = cobs_decode(in, out);
  FrameView v;
  (void)decode_frame({out.data(), n}, v);
  (void)decode_frame(in, v);
  (void)Address::parse(std::string_view(reinterpret_cast<const char*>(data), size));
  static CanReassembler r;
  for (std::size_t i = 0; i + 9 <= size; i += 9) {
    CanFrame f;
    f.id = data[i];
    f.len = static_cast<std::uint8_t>(data[i + 1] % 9);
    for (int k = 0; k < 7; ++k) f.data[static_cast<std::size_t>(k)] = data[i + 2 + static_cast<std::size_t>(k)];
    (void)r.feed(f);
  }
  return 0;
}
