// fuzz: tools extsim_protocol.cpp
// The external-simulator protocol's decoder, fed a hostile stream in random-sized pieces: it
// must never crash or read past its input, and every message it accepts must re-encode to the
// very bytes it came from (so nothing is accepted that the format does not allow).
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <vector>

#include "extsim_protocol.hpp"

using namespace argonaut::tools::extsim;

namespace {
std::vector<std::byte> reencode(const Message& m) {
  std::vector<std::byte> out;
  switch (m.type) {
    case Type::hello:
      encode(m.hello, out);
      break;
    case Type::step:
      encode(m.step, out);
      break;
    case Type::estop:
      encode(m.estop, out);
      break;
    case Type::bye:
      encode_bye(out);
      break;
    case Type::welcome:
      encode(m.welcome, out);
      break;
    case Type::reply:
      encode(m.reply, out);
      break;
    case Type::goodbye:
      encode(m.goodbye, out);
      break;
    case Type::error:
      encode(m.error, out);
      break;
  }
  return out;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static Decoder* const decoder = new Decoder();  // 2 MiB of buffers, built once
  decoder->reset();                               // each input is a fresh stream
  const auto* bytes = reinterpret_cast<const std::byte*>(data);
  // The first byte picks the piece size, so partial messages are exercised.
  const std::size_t piece = size > 0 ? 1 + data[0] % 97 : 1;
  std::vector<std::byte> fed;  // everything the decoder took and has not turned into a message
  std::size_t at = size > 0 ? 1 : 0;
  while (at < size) {
    const std::size_t n = std::min(piece, size - at);
    const std::size_t took = decoder->feed(std::span<const std::byte>(bytes + at, n));
    fed.insert(fed.end(), bytes + at, bytes + at + took);
    at += took;
    while (const Message* m = decoder->next()) {
      const auto again = reencode(*m);
      if (again.size() > fed.size() || std::memcmp(again.data(), fed.data(), again.size()) != 0)
        __builtin_trap();
      fed.erase(fed.begin(), fed.begin() + static_cast<std::ptrdiff_t>(again.size()));
    }
    if (decoder->failed()) break;
    if (took == 0) break;  // full with one unparsed message: cannot happen unless failed
  }
  return 0;
}
