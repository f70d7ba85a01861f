// CAN on a real SocketCAN stack (vcan, or the emulated SJA1000 controllers under qemu; run by
// can_qemu.sh). Two CanLinks over SocketCanMedia: one on --tx, one on --rx (the same vcan, or
// two controllers on one bus).
//   flat out: --frames N CAN frames (N/4 link frames of a 4-byte payload, 4 segments each) are
//   pushed as fast as the link accepts them (try_again_later = ENOBUFS back-pressure: wait and
//   push again). Every link frame must be delivered once, or its loss must be counted
//   (rx_overflow from SO_RXQ_OVFL / controller overruns, aborted transfers, tx drops, the rx
//   interface's kernel drop statistics): never silent.
//   --busoff: a third socket injects a bus-off error frame on --tx while a frame is sent every
//   millisecond; 100 ms later it injects "restarted" (what the kernel's restart-ms sends). The
//   tx link must report down, and frames must reach the receiver again. With --bench (the
//   documented benchmark run) the report must come within 5 ms and traffic within 200 ms of the
//   restart; the ctest run allows 100 ms and 1 s, since it shares a loaded machine inside a
//   software-emulated guest (a 10.4 ms report was seen there under load), and prints the times.
// Prints "can_socket: key=value ..." lines and "can_socket: RESULT ok|fail ..."; exit 0 = ok.
#include <linux/can.h>
#include <linux/can/error.h>
#include <net/if.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include <boost/asio/io_context.hpp>

#include "argonaut/sensornet.hpp"

using namespace argonaut::sensornet;
using namespace std::chrono_literals;
using SteadyClock = std::chrono::steady_clock;

namespace {
struct Options {
  std::string tx = "vcan0", rx = "vcan0";
  std::size_t frames = 100000;  // CAN frames
  bool busoff = false;
  bool bench = false;  // --bench: the benchmark's latency bounds
};

std::uint64_t sysfs_stat(const std::string& ifname, const char* name) {
  std::ifstream f("/sys/class/net/" + ifname + "/statistics/" + name);
  std::uint64_t v = 0;
  f >> v;
  return v;
}

std::uint64_t kernel_rx_drops(const std::string& ifname) {
  return sysfs_stat(ifname, "rx_dropped") + sysfs_stat(ifname, "rx_over_errors") +
         sysfs_stat(ifname, "rx_fifo_errors");
}

int inject_socket(const std::string& ifname) {
  const int fd = ::socket(PF_CAN, SOCK_RAW, CAN_RAW);
  sockaddr_can a{};
  a.can_family = AF_CAN;
  a.can_ifindex = static_cast<int>(::if_nametoindex(ifname.c_str()));
  if (fd < 0 || ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) return -1;
  return fd;
}

bool inject(int fd, std::uint32_t err_class) {
  can_frame k{};
  k.can_id = CAN_ERR_FLAG | err_class;
  k.can_dlc = CAN_ERR_DLC;
  return ::write(fd, &k, sizeof k) == static_cast<ssize_t>(sizeof k);
}

double ms_since(SteadyClock::time_point t0) {
  return std::chrono::duration<double, std::milli>(SteadyClock::now() - t0).count();
}

struct Pair {
  boost::asio::io_context io;
  SocketCanMedia mtx, mrx;
  CanLink ltx, lrx;
  std::vector<std::uint8_t> seen;
  std::uint64_t delivered = 0, duplicates = 0, bad = 0;
  std::uint32_t max_seq = 0;
  SteadyClock::time_point last_rx = SteadyClock::now();
  Pair(const Options& o, std::size_t link_frames)
      : mtx(io, o.tx),
        mrx(io, o.rx),
        ltx(io, "can-tx", mtx, CanLink::Config{1, 4, 1024, 100ms}),
        lrx(io, "can-rx", mrx, CanLink::Config{2, 4, 1024, 100ms}),
        seen(link_frames, 0) {
    lrx.on_frame([this](std::span<const std::byte> f) {
      FrameView v;
      if (decode_frame(f, v) || v.payload.size() != 4) {
        ++bad;
        return;
      }
      std::uint32_t s = 0;
      std::memcpy(&s, v.payload.data(), 4);
      last_rx = SteadyClock::now();
      if (s >= seen.size()) {
        ++bad;
        return;
      }
      if (seen[s]++) {
        ++duplicates;
        return;
      }
      ++delivered;
      max_seq = std::max(max_seq, s);
    });
  }
  std::size_t encode(std::uint32_t seq, std::array<std::byte, 64>& buf) {
    FrameHeader h;
    h.src = Address::node(1);
    h.subject = 0x42;
    h.seq = static_cast<std::uint16_t>(seq);
    std::array<std::byte, 4> p{};
    std::memcpy(p.data(), &seq, 4);
    return encode_frame(h, p, buf);
  }
};

void print_counters(const char* who, const LinkCounters& c) {
  std::printf(
      "can_socket: %s frames_tx=%llu frames_rx=%llu tx_would_block=%llu tx_dropped=%llu "
      "rx_overflow=%llu framing_errors=%llu crc_errors=%llu error_frames=%llu bus_off=%llu "
      "disconnects=%llu reconnects=%llu\n",
      who, static_cast<unsigned long long>(c.frames_tx),
      static_cast<unsigned long long>(c.frames_rx),
      static_cast<unsigned long long>(c.tx_would_block),
      static_cast<unsigned long long>(c.tx_dropped),
      static_cast<unsigned long long>(c.rx_overflow),
      static_cast<unsigned long long>(c.framing_errors),
      static_cast<unsigned long long>(c.crc_errors),
      static_cast<unsigned long long>(c.error_frames),
      static_cast<unsigned long long>(c.bus_off), static_cast<unsigned long long>(c.disconnects),
      static_cast<unsigned long long>(c.reconnects));
}

bool flat_out(const Options& o) {
  const std::size_t link_frames = (o.frames + 3) / 4;
  Pair p(o, link_frames);
  const std::uint64_t kdrops0 = kernel_rx_drops(o.rx);
  std::array<std::byte, 64> buf{};
  const auto t0 = SteadyClock::now();
  std::uint64_t refused = 0;
  for (std::uint32_t seq = 0; seq < link_frames;) {
    const std::size_t n = p.encode(seq, buf);
    const PushResult r = p.ltx.push({buf.data(), n});
    if (r == PushResult::accepted) {
      ++seq;
      if ((seq & 15) == 0) p.io.poll();
    } else {
      ++refused;
      p.io.run_one_for(1ms);  // back-pressure: let the retry timer and the receiver run
    }
  }
  const double send_ms = ms_since(t0);
  // Drain: until everything arrived or nothing arrived for 500 ms.
  while (p.delivered < link_frames && SteadyClock::now() - p.last_rx < 500ms &&
         ms_since(t0) < 120'000)
    p.io.run_for(5ms);
  const double total_ms = ms_since(t0);
  const std::uint64_t kdrops = kernel_rx_drops(o.rx) - kdrops0;
  const auto& tc = p.ltx.counters();
  const auto& rc = p.lrx.counters();
  const std::uint64_t missing = link_frames - p.delivered;
  // Each lost CAN segment costs at most one link frame.
  const std::uint64_t counted = rc.rx_overflow + tc.tx_dropped + kdrops + rc.crc_errors;
  const std::uint64_t silent = missing > counted ? missing - counted : 0;
  print_counters("tx", tc);
  print_counters("rx", rc);
  std::printf(
      "can_socket: flat tx=%s rx=%s can_frames=%zu link_frames=%zu delivered=%llu missing=%llu "
      "counted_losses=%llu kernel_rx_drops=%llu duplicates=%llu bad=%llu silent=%llu "
      "refused_pushes=%llu send_ms=%.0f total_ms=%.0f can_frames_per_s=%.0f\n",
      o.tx.c_str(), o.rx.c_str(), link_frames * 4, link_frames,
      static_cast<unsigned long long>(p.delivered), static_cast<unsigned long long>(missing),
      static_cast<unsigned long long>(counted), static_cast<unsigned long long>(kdrops),
      static_cast<unsigned long long>(p.duplicates), static_cast<unsigned long long>(p.bad),
      static_cast<unsigned long long>(silent), static_cast<unsigned long long>(refused), send_ms,
      total_ms, 4.0 * static_cast<double>(p.delivered) / (total_ms / 1000.0));
  // Nothing delivered means the bus never worked: a failure, even if every loss was counted.
  return silent == 0 && p.delivered > 0 && p.duplicates == 0 && p.bad == 0 && rc.crc_errors == 0;
}

bool busoff(const Options& o) {
  Pair p(o, 100000);
  const int inj = inject_socket(o.tx);
  if (inj < 0) {
    std::printf("can_socket: RESULT fail cannot open an injection socket on %s\n", o.tx.c_str());
    return false;
  }
  SteadyClock::time_point t_inject{}, t_down{}, t_restart{}, t_back{};
  std::uint32_t first_after_up = 0;
  bool down = false, up_again = false;
  p.ltx.on_state([&](LinkState s) {
    if (s == LinkState::down && !down) {
      down = true;
      t_down = SteadyClock::now();
    } else if (s == LinkState::up && down) {
      up_again = true;
    }
  });
  std::array<std::byte, 64> buf{};
  std::uint32_t seq = 0;
  const auto t0 = SteadyClock::now();
  bool injected = false, restarted = false;
  while (ms_since(t0) < 1500 && t_back == SteadyClock::time_point{}) {
    const std::size_t n = p.encode(seq, buf);
    if (p.ltx.push({buf.data(), n}) == PushResult::accepted) {
      if (up_again && first_after_up == 0) first_after_up = seq;
      ++seq;
    }
    p.io.run_for(1ms);
    if (!injected && ms_since(t0) > 50) {
      injected = true;
      t_inject = SteadyClock::now();
      if (!inject(inj, CAN_ERR_BUSOFF)) std::printf("can_socket: bus-off injection failed\n");
      p.io.run_for(2ms);
    }
    if (injected && !restarted && ms_since(t_inject) > 100) {
      restarted = true;
      t_restart = SteadyClock::now();
      if (!inject(inj, CAN_ERR_RESTARTED)) std::printf("can_socket: restart injection failed\n");
    }
    if (first_after_up != 0 && p.max_seq >= first_after_up) t_back = SteadyClock::now();
  }
  ::close(inj);
  auto ms = [](SteadyClock::time_point a, SteadyClock::time_point b) {
    return std::chrono::duration<double, std::milli>(b - a).count();
  };
  const bool got_down = down, got_back = t_back != SteadyClock::time_point{};
  const double report_ms = got_down ? ms(t_inject, t_down) : -1;
  const double back_ms = got_back ? ms(t_restart, t_back) : -1;
  print_counters("busoff-tx", p.ltx.counters());
  std::printf(
      "can_socket: busoff tx=%s reported=%d report_ms=%.3f back=%d back_after_restart_ms=%.1f "
      "back_after_busoff_ms=%.1f\n",
      o.tx.c_str(), got_down, report_ms, got_back, back_ms,
      got_back ? ms(t_inject, t_back) : -1.0);
  const double report_limit_ms = o.bench ? 5 : 100, back_limit_ms = o.bench ? 200 : 1000;
  return got_down && report_ms < report_limit_ms && got_back && back_ms < back_limit_ms;
}
}  // namespace

int main(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "can_socket: %s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--tx")
      o.tx = next();
    else if (a == "--rx")
      o.rx = next();
    else if (a == "--frames")
      o.frames = std::stoul(next());
    else if (a == "--busoff")
      o.busoff = true;
    else if (a == "--bench")
      o.bench = true;
    else {
      std::fprintf(stderr,
                   "usage: sensornet_can_socket [--tx IF] [--rx IF] [--frames N] [--busoff] [--bench]\n");
      return 2;
    }
  }
  try {
    const bool ok = o.busoff ? busoff(o) : flat_out(o);
    std::printf("can_socket: RESULT %s %s tx=%s rx=%s\n", ok ? "ok" : "fail",
                o.busoff ? "busoff" : "flat", o.tx.c_str(), o.rx.c_str());
    std::fflush(stdout);
    return ok ? 0 : 1;
  } catch (const std::exception& e) {
    std::printf("can_socket: RESULT fail %s\n", e.what());
    return 1;
  }
}
