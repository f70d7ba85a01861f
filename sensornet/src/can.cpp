#include "argonaut/sensornet/can.hpp"

#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <system_error>

#include <boost/asio/post.hpp>

namespace argonaut::sensornet {

std::uint32_t encode_can_id(const CanId& id) noexcept {
  return (std::uint32_t{id.priority & 7u} << 26) | (std::uint32_t{kCanIdVersion} << 24) |
         (std::uint32_t{id.type} << 8) | id.node;
}

std::optional<CanId> decode_can_id(std::uint32_t raw) noexcept {
  if (((raw >> 24) & 3u) != kCanIdVersion) return std::nullopt;
  CanId id;
  id.priority = static_cast<std::uint8_t>((raw >> 26) & 7u);
  id.type = static_cast<std::uint16_t>((raw >> 8) & 0xFFFFu);
  id.node = static_cast<std::uint8_t>(raw & 0xFFu);
  return id;
}

std::size_t can_segment(std::span<const std::byte> frame, std::uint32_t can_id,
                        std::uint8_t transfer_id, const std::function<void(const CanFrame&)>& out) {
  std::size_t n = 0;
  bool toggle = true;
  std::size_t off = 0;
  do {
    CanFrame f;
    f.id = can_id;
    const std::size_t chunk = std::min<std::size_t>(7, frame.size() - off);
    std::uint8_t tail = static_cast<std::uint8_t>(transfer_id & 0x1F);
    if (off == 0) tail |= kTailSot;
    if (off + chunk == frame.size()) tail |= kTailEot;
    if (toggle) tail |= kTailToggle;
    f.data[0] = tail;
    for (std::size_t i = 0; i < chunk; ++i)
      f.data[1 + i] = std::to_integer<std::uint8_t>(frame[off + i]);
    f.len = static_cast<std::uint8_t>(1 + chunk);
    out(f);
    ++n;
    off += chunk;
    toggle = !toggle;
  } while (off < frame.size());
  return n;
}

CanReassembler::CanReassembler() : sessions_(256) {}

std::span<const std::byte> CanReassembler::feed(const CanFrame& f) noexcept {
  if (f.len < 1) {
    ++framing_errors;
    return {};
  }
  Session& s = sessions_[f.id & 0xFFu];
  const std::uint8_t tail = f.data[0];
  const bool sot = tail & kTailSot, eot = tail & kTailEot, toggle = tail & kTailToggle;
  const std::uint8_t tid = tail & 0x1F;
  if (sot) {
    if (s.active) ++framing_errors;  // the previous transfer never finished
    if (!toggle) {
      ++framing_errors;
      s.active = false;
      return {};
    }
    s.active = true;
    s.transfer_id = tid;
    s.toggle = true;
    s.len = 0;
  } else {
    if (!s.active || tid != s.transfer_id || toggle == s.toggle) {
      ++framing_errors;
      s.active = false;
      return {};
    }
    s.toggle = toggle;
  }
  const std::size_t chunk = f.len - 1u;
  if (s.len + chunk > s.buf.size()) {
    ++framing_errors;
    s.active = false;
    return {};
  }
  for (std::size_t i = 0; i < chunk; ++i) s.buf[s.len + i] = static_cast<std::byte>(f.data[1 + i]);
  s.len += chunk;
  if (!eot) return {};
  s.active = false;
  return {s.buf.data(), s.len};
}

// ---------------------------------------------------------------------------------------------
SocketCanMedia::SocketCanMedia(boost::asio::io_context& io, const std::string& interface)
    : sd_(io) {
  const int fd = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (fd < 0)
    throw std::system_error(errno, std::generic_category(),
                            "SocketCAN: this kernel has no CAN sockets");
  const unsigned index = ::if_nametoindex(interface.c_str());
  if (index == 0) {
    const int e = errno;
    ::close(fd);
    throw std::system_error(e, std::generic_category(),
                            "SocketCAN: no interface '" + interface + "'");
  }
  const can_err_mask_t mask = CAN_ERR_MASK;
  ::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &mask, sizeof mask);
  const int one = 1;
  ::setsockopt(fd, SOL_SOCKET, SO_RXQ_OVFL, &one, sizeof one);
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = static_cast<int>(index);
  if (::bind(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) {
    const int e = errno;
    ::close(fd);
    throw std::system_error(e, std::generic_category(),
                            "SocketCAN: cannot bind '" + interface + "'");
  }
  sd_.assign(fd);
  wait();
}

SocketCanMedia::~SocketCanMedia() {
  open_ = false;
  boost::system::error_code ignored;
  sd_.close(ignored);
}

PushResult SocketCanMedia::push(const CanFrame& f) noexcept {
  can_frame k{};
  k.can_id = (f.id & CAN_EFF_MASK) | CAN_EFF_FLAG;
  k.can_dlc = f.len;
  std::memcpy(k.data, f.data.data(), f.len);
  const ssize_t n = ::write(sd_.native_handle(), &k, sizeof k);
  if (n == static_cast<ssize_t>(sizeof k)) return PushResult::accepted;
  if (errno == ENOBUFS || errno == EAGAIN) return PushResult::try_again_later;
  return PushResult::link_down;
}

void SocketCanMedia::wait() {
  sd_.async_wait(boost::asio::posix::stream_descriptor::wait_read,
                 [this](const boost::system::error_code& ec) {
                   if (ec || !open_) return;
                   for (int i = 0; i < 64; ++i) {
                     can_frame k{};
                     iovec iov{&k, sizeof k};
                     alignas(cmsghdr) std::array<char, CMSG_SPACE(sizeof(std::uint32_t)) * 2> ctl{};
                     msghdr msg{};
                     msg.msg_iov = &iov;
                     msg.msg_iovlen = 1;
                     msg.msg_control = ctl.data();
                     msg.msg_controllen = ctl.size();
                     const ssize_t n = ::recvmsg(sd_.native_handle(), &msg, MSG_DONTWAIT);
                     if (n < static_cast<ssize_t>(sizeof k)) break;
                     for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c; c = CMSG_NXTHDR(&msg, c)) {
                       if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SO_RXQ_OVFL) {
                         std::uint32_t drops = 0;
                         std::memcpy(&drops, CMSG_DATA(c), sizeof drops);
                         if (drops != last_drops_ && on_drops) on_drops(drops - last_drops_);
                         last_drops_ = drops;
                       }
                     }
                     CanFrame f;
                     f.error = k.can_id & CAN_ERR_FLAG;
                     f.id = f.error ? (k.can_id & CAN_ERR_MASK) : (k.can_id & CAN_EFF_MASK);
                     f.len = std::min<std::uint8_t>(k.can_dlc, 8);
                     std::memcpy(f.data.data(), k.data, f.len);
                     if (on_receive) on_receive(f);
                   }
                   wait();
                 });
}

// ---------------------------------------------------------------------------------------------
struct CanBusSim::Impl {
  boost::asio::io_context& io;
  std::vector<std::unique_ptr<Endpoint>> endpoints;
  std::vector<std::pair<Endpoint*, CanFrame>> tx;
  std::size_t head = 0, count = 0;
  std::size_t rx_capacity;
  bool posted = false;
};

CanBusSim::CanBusSim(boost::asio::io_context& io, std::size_t tx_queue_frames,
                     std::size_t rx_queue_frames)
    : impl_(new Impl{io,
                     {},
                     std::vector<std::pair<Endpoint*, CanFrame>>(tx_queue_frames),
                     0,
                     0,
                     rx_queue_frames}) {}

CanBusSim::~CanBusSim() = default;

CanBusSim::Endpoint& CanBusSim::add_endpoint() {
  impl_->endpoints.push_back(std::make_unique<Endpoint>(*this, impl_->rx_capacity));
  return *impl_->endpoints.back();
}

PushResult CanBusSim::Endpoint::push(const CanFrame& f) noexcept {
  Impl& b = *bus_.impl_;
  if (b.count == b.tx.size()) return PushResult::try_again_later;  // ENOBUFS
  b.tx[(b.head + b.count) % b.tx.size()] = {this, f};
  ++b.count;
  if (!b.posted) {
    b.posted = true;
    boost::asio::post(b.io, [&bus = bus_] { bus.drain(); });
  }
  return PushResult::accepted;
}

void CanBusSim::inject_error(const CanFrame& f) {
  CanFrame e = f;
  e.error = true;
  for (auto& ep : impl_->endpoints)
    if (ep->on_receive) ep->on_receive(e);
}

void CanBusSim::drain() {
  Impl& b = *impl_;
  b.posted = false;
  // Arbitration: the bus carries queued frames in order; each receiver's queue is bounded.
  while (b.count > 0) {
    auto [from, f] = b.tx[b.head];
    b.head = (b.head + 1) % b.tx.size();
    --b.count;
    ++frames_carried;
    for (auto& ep : b.endpoints) {
      if (ep.get() == from) continue;
      if (ep->count_ == ep->rx_.size()) {
        ++ep->drops_;
        continue;
      }
      ep->rx_[(ep->head_ + ep->count_) % ep->rx_.size()] = f;
      ++ep->count_;
    }
  }
  for (auto& ep : b.endpoints)
    if (ep->on_writable) ep->on_writable();
  for (auto& ep : b.endpoints) {
    if (ep->drops_ && ep->on_drops) ep->on_drops(ep->drops_);
    ep->drops_ = 0;
    while (ep->count_ > 0) {
      const CanFrame f = ep->rx_[ep->head_];
      ep->head_ = (ep->head_ + 1) % ep->rx_.size();
      --ep->count_;
      if (ep->on_receive) ep->on_receive(f);
    }
  }
}

// ---------------------------------------------------------------------------------------------
CanLink::CanLink(boost::asio::io_context& io, std::string name, CanMedia& media,
                 const Config& config)
    : Link(std::move(name)),
      retry_(io),
      restart_(io),
      media_(media),
      config_(config),
      q_(config.tx_queue_frames) {
  if (config.node == 0 || config.node == 255)
    throw std::invalid_argument("CanLink: node id must be 1..254");
  if (config.priority > 7) throw std::invalid_argument("CanLink: priority must be 0..7");
  if (config.tx_queue_frames < kMaxFrameBytes / 7 + 1)
    throw std::invalid_argument("CanLink: tx_queue_frames too small for one frame");
  media_.on_receive = [this](const CanFrame& f) { on_can(f); };
  media_.on_drops = [this](std::uint32_t n) { counters_.rx_overflow += n; };
  media_.on_writable = [this] { pump(); };
}

CanLink::~CanLink() {
  media_.on_receive = nullptr;
  media_.on_drops = nullptr;
  media_.on_writable = nullptr;
}

PushResult CanLink::push(std::span<const std::byte> frame) noexcept {
  if (frame.size() > kMaxFrameBytes || frame.size() < kMinFrameBytes) {
    ++counters_.oversize;
    return PushResult::rejected;
  }
  if (!up_) return PushResult::link_down;
  const std::size_t segments = (frame.size() + 6) / 7;
  if (q_.size() - count_ < segments) {
    ++counters_.tx_would_block;
    return PushResult::try_again_later;
  }
  FrameView view;
  if (decode_frame(frame, view)) {  // the identifier needs kind and subject from the header
    ++counters_.framing_errors;
    return PushResult::rejected;
  }
  const Kind kind = view.header.kind;
  CanId id;
  id.node = config_.node;
  if (kind == Kind::data) {
    id.priority = config_.priority;
    id.type = view.header.subject;
  } else {
    id.priority = kind == Kind::ack ? 2 : 6;
    id.type = static_cast<std::uint16_t>(0xFF00u | static_cast<unsigned>(kind));
  }
  const std::uint32_t raw = encode_can_id(id);
  // Segment straight into the ring (no allocation).
  bool toggle = true;
  for (std::size_t off = 0; off < frame.size(); off += 7) {
    CanFrame& f = q_[(head_ + count_) % q_.size()];
    f.id = raw;
    f.error = false;
    const std::size_t chunk = std::min<std::size_t>(7, frame.size() - off);
    std::uint8_t tail = static_cast<std::uint8_t>(transfer_id_ & 0x1F);
    if (off == 0) tail |= kTailSot;
    if (off + chunk == frame.size()) tail |= kTailEot;
    if (toggle) tail |= kTailToggle;
    toggle = !toggle;
    f.data[0] = tail;
    for (std::size_t i = 0; i < chunk; ++i)
      f.data[1 + i] = std::to_integer<std::uint8_t>(frame[off + i]);
    f.len = static_cast<std::uint8_t>(1 + chunk);
    ++count_;
  }
  transfer_id_ = static_cast<std::uint8_t>((transfer_id_ + 1) & 0x1F);
  ++counters_.frames_tx;
  counters_.bytes_tx += frame.size();
  pump();
  return PushResult::accepted;
}

void CanLink::pump() {
  while (count_ > 0 && up_) {
    const PushResult r = media_.push(q_[head_]);
    if (r == PushResult::try_again_later) {
      ++counters_.tx_would_block;  // ENOBUFS: back-pressure, retried in 1 ms
      if (!retry_armed_) {
        retry_armed_ = true;
        retry_.expires_after(std::chrono::milliseconds(1));
        retry_.async_wait([this](const boost::system::error_code& ec) {
          retry_armed_ = false;
          if (!ec) pump();
        });
      }
      return;
    }
    if (r != PushResult::accepted) {
      counters_.tx_dropped += count_;
      count_ = 0;
      return;
    }
    head_ = (head_ + 1) % q_.size();
    --count_;
  }
}

void CanLink::set_active() {
  counters_.bus_state = BusState::active;
  if (!up_) {
    up_ = true;
    ++counters_.reconnects;
    notify_state(LinkState::up);
  }
}

void CanLink::on_error_frame(const CanFrame& f) {
  ++counters_.error_frames;
  if (f.id & CAN_ERR_BUSOFF) {
    if (counters_.bus_state == BusState::bus_off) return;
    counters_.bus_state = BusState::bus_off;
    ++counters_.bus_off;
    ++counters_.disconnects;
    up_ = false;
    if (count_ > 0) counters_.tx_dropped += count_;
    count_ = 0;
    notify_state(LinkState::down);  // reported at once
    restart_.expires_after(config_.restart_after);
    restart_.async_wait([this](const boost::system::error_code& ec) {
      if (!ec && counters_.bus_state == BusState::bus_off && media_.restart()) set_active();
    });
    return;
  }
  if (f.id & CAN_ERR_RESTARTED) return set_active();
  if ((f.id & CAN_ERR_CRTL) && f.len > 1) {
    const std::uint8_t c = f.data[1];
    if (c & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE))
      counters_.bus_state = BusState::passive;
    else if (c & (CAN_ERR_CRTL_RX_WARNING | CAN_ERR_CRTL_TX_WARNING))
      counters_.bus_state = BusState::warning;
    else if (c & CAN_ERR_CRTL_ACTIVE)
      counters_.bus_state = BusState::active;
    if (c & (CAN_ERR_CRTL_RX_OVERFLOW | CAN_ERR_CRTL_TX_OVERFLOW)) ++counters_.rx_overflow;
  }
}

void CanLink::on_can(const CanFrame& f) {
  if (f.error) return on_error_frame(f);
  const auto id = decode_can_id(f.id);
  if (!id) {
    ++counters_.framing_errors;
    return;
  }
  if (counters_.bus_state == BusState::bus_off) set_active();  // the bus works again
  counters_.bytes_rx += f.len;
  const std::uint64_t before = rx_.framing_errors;
  const auto done = rx_.feed(f);
  counters_.framing_errors += rx_.framing_errors - before;
  if (!done.empty() && check_frame(done, counters_)) deliver(done);
}

}  // namespace argonaut::sensornet
