// fuzz: sensornet
// Modbus RTU frame decoders: the slave's framer (length from the function code, CRC-16, scan
// for a frame after garbage, discard at t3.5 of silence) and request handler over a register
// bank, and the master's response parser for each request kind.
//   input[0]      : bits 0..1 master request kind (read holding/input, write single/multiple),
//                   bit 2 = master (else slave), bits 3..7 = number of chunks - 1
//   input[1..]    : bytes fed in chunks; a silence follows every odd chunk (slave)
#include <sys/socket.h>
#include <unistd.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>

#include <boost/asio/io_context.hpp>

#include "argonaut/sensornet.hpp"

using namespace argonaut::sensornet;

namespace {
struct Fixture {
  boost::asio::io_context io;
  RegisterBank bank{64, 64};
  int slave_peer = -1, master_peer = -1;
  std::unique_ptr<ModbusRtuSlave> slave;
  std::unique_ptr<ModbusRtuMaster> master;
  Fixture() {
    int a[2], b[2];
    if (::socketpair(AF_UNIX, SOCK_STREAM, 0, a) != 0 || ::socketpair(AF_UNIX, SOCK_STREAM, 0, b))
      __builtin_trap();
    ModbusConfig sc;
    sc.fd = a[0];
    sc.unit = 7;
    slave_peer = a[1];
    slave = std::make_unique<ModbusRtuSlave>(io, sc, bank);
    ModbusConfig mc;
    mc.fd = b[0];
    mc.response_timeout = std::chrono::microseconds(0);
    master_peer = b[1];
    master = std::make_unique<ModbusRtuMaster>(io, mc);
  }
  void drain() {  // discard what the slave/master wrote so the socket buffers never fill
    std::array<char, 4096> junk{};
    io.poll();
    while (::recv(slave_peer, junk.data(), junk.size(), MSG_DONTWAIT) > 0) {
    }
    while (::recv(master_peer, junk.data(), junk.size(), MSG_DONTWAIT) > 0) {
    }
  }
};
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static Fixture fx;
  if (size < 1) return 0;
  const std::uint8_t ctl = data[0];
  const std::span<const std::byte> in(reinterpret_cast<const std::byte*>(data + 1), size - 1);
  const std::size_t chunks = 1u + (ctl >> 3);
  const std::size_t step = in.size() / chunks + 1;
  if (ctl & 4) {
    const std::array<std::uint16_t, 3> values{1, 2, 3};
    std::error_code ec;
    auto cb = [](std::error_code, std::span<const std::uint16_t>) {};
    switch (ctl & 3) {
      case 0: ec = fx.master->read_holding(7, 0, 4, cb); break;
      case 1: ec = fx.master->read_input(7, 2, 125, cb); break;
      case 2: ec = fx.master->write_single(7, 1, 9, cb); break;
      default: ec = fx.master->write_multiple(7, 3, values, cb); break;
    }
    (void)ec;
    for (std::size_t off = 0; off < in.size(); off += step)
      fx.master->feed(in.subspan(off, std::min(step, in.size() - off)));
    // The master's response timeout is 0: polling ends an unanswered request (errc::timeout).
    for (int i = 0; i < 100 && fx.master->busy(); ++i) fx.io.poll();
  } else {
    std::size_t k = 0;
    for (std::size_t off = 0; off < in.size(); off += step, ++k) {
      fx.slave->feed(in.subspan(off, std::min(step, in.size() - off)));
      if (k & 1) fx.slave->silence();
    }
    fx.slave->silence();
    fx.slave->silence();  // past the grace period: the framer is empty for the next input
  }
  fx.drain();
  return 0;
}
