#include "argonaut/sensornet/fault.hpp"

#include <fcntl.h>
#include <pty.h>
#include <termios.h>
#include <unistd.h>

#include <array>
#include <system_error>

#include <boost/asio/write.hpp>

namespace argonaut::sensornet {

Pty Pty::open() {
  Pty p;
  std::array<char, 128> name{};
  termios t{};
  ::cfmakeraw(&t);
  if (::openpty(&p.master, &p.slave, name.data(), &t, nullptr) != 0)
    throw std::system_error(errno, std::generic_category(), "openpty");
  ::fcntl(p.master, F_SETFD, FD_CLOEXEC);
  ::fcntl(p.slave, F_SETFD, FD_CLOEXEC);
  p.slave_path = name.data();
  return p;
}

struct LineSim::Port {
  explicit Port(boost::asio::io_context& io, int fd) : sd(io, fd) {}
  boost::asio::posix::stream_descriptor sd;
  std::array<std::byte, 4096> rx{};
  std::vector<std::byte> frame;    // bytes of the frame being assembled (frame-aware mode)
  std::vector<std::byte> pending;  // waiting to be written
  std::vector<std::byte> inflight;
  bool writing = false, cut = false;
};

LineSim::LineSim(boost::asio::io_context& io, const std::vector<int>& fds,
                 const FaultConfig& faults)
    : faults_(faults), rng_(faults.seed) {
  for (int fd : fds) ports_.push_back(std::make_unique<Port>(io, fd));
}

LineSim::~LineSim() {
  stop();
}

void LineSim::start() {
  running_ = true;
  for (std::size_t i = 0; i < ports_.size(); ++i) read(i);
}

void LineSim::stop() {
  running_ = false;
  for (auto& p : ports_) {
    boost::system::error_code ignored;
    p->sd.cancel(ignored);
  }
}

void LineSim::cut(std::size_t port, bool c) {
  ports_.at(port)->cut = c;
}

void LineSim::read(std::size_t i) {
  Port& p = *ports_[i];
  p.sd.async_read_some(boost::asio::buffer(p.rx),
                       [this, i](const boost::system::error_code& ec, std::size_t n) {
                         if (ec || !running_)
                           return;  // the slave side closed: stop carrying this port
                         Port& q = *ports_[i];
                         if (!q.cut) {
                           if (faults_.frame_aware) {
                             for (std::size_t k = 0; k < n; ++k) {
                               q.frame.push_back(q.rx[k]);
                               if (q.rx[k] == std::byte{0} || q.frame.size() >= 2048) {
                                 emit(i, q.frame.data(), q.frame.size());
                                 q.frame.clear();
                               }
                             }
                           } else {
                             for (std::size_t k = 0; k < n; k += 64)
                               emit(i, q.rx.data() + k, std::min<std::size_t>(64, n - k));
                           }
                         }
                         read(i);
                       });
}

void LineSim::emit(std::size_t from, const std::byte* data, std::size_t n) {
  std::uniform_real_distribution<double> u(0, 1);
  ++counters_.frames;
  counters_.bytes += n;
  for (std::size_t to = 0; to < ports_.size(); ++to) {
    if (to == from || ports_[to]->cut) continue;
    Port& p = *ports_[to];
    if (u(rng_) < faults_.garbage) {
      ++counters_.garbage;
      const std::size_t g = 1 + rng_() % 16;
      for (std::size_t k = 0; k < g; ++k)
        p.pending.push_back(static_cast<std::byte>(rng_() & 0xFF));
    }
    if (u(rng_) < faults_.drop) {
      ++counters_.dropped;
      continue;
    }
    const int copies = u(rng_) < faults_.duplicate ? 2 : 1;
    if (copies == 2) ++counters_.duplicated;
    std::vector<std::byte> f(data, data + n);
    if (u(rng_) < faults_.truncate && n > 2) {
      ++counters_.truncated;
      const std::size_t keep = rng_() % (n - 1);
      const std::byte last = f.back();
      f.resize(keep);
      if (faults_.frame_aware) f.push_back(last);
    }
    if (u(rng_) < faults_.corrupt && !f.empty()) {
      ++counters_.corrupted;
      f[rng_() % f.size()] = static_cast<std::byte>(rng_() & 0xFF);
    }
    if (faults_.bit_error_rate > 0) {
      std::geometric_distribution<std::uint64_t> gap(faults_.bit_error_rate);
      for (std::uint64_t bit = gap(rng_); bit < f.size() * 8; bit += 1 + gap(rng_)) {
        f[bit / 8] ^= static_cast<std::byte>(1u << (bit % 8));
        ++counters_.bit_errors;
      }
    }
    for (int c = 0; c < copies; ++c) p.pending.insert(p.pending.end(), f.begin(), f.end());
    write(to);
  }
}

void LineSim::write(std::size_t to) {
  Port& p = *ports_[to];
  if (p.writing || p.pending.empty()) return;
  p.writing = true;
  p.inflight.swap(p.pending);
  p.pending.clear();
  boost::asio::async_write(p.sd, boost::asio::buffer(p.inflight),
                           [this, to](const boost::system::error_code& ec, std::size_t) {
                             Port& q = *ports_[to];
                             q.writing = false;
                             q.inflight.clear();
                             if (ec || !running_) return;
                             write(to);
                           });
}

}  // namespace argonaut::sensornet
