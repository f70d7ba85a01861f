#include "argonaut/sensornet/loopback.hpp"

#include <cstring>
#include <stdexcept>

#include <boost/asio/post.hpp>

namespace argonaut::sensornet {

LoopbackLink::LoopbackLink(boost::asio::io_context& io, std::size_t queue_frames, std::string name)
    : Link(std::move(name)), io_(io), rx_(queue_frames) {
  if (queue_frames == 0) throw std::invalid_argument("LoopbackLink: queue_frames must be >= 1");
}

LoopbackLink::~LoopbackLink() {
  if (peer_) peer_->peer_ = nullptr;
}

std::pair<std::unique_ptr<LoopbackLink>, std::unique_ptr<LoopbackLink>> LoopbackLink::make_pair(
    boost::asio::io_context& io, std::size_t queue_frames, const std::string& name) {
  auto a = std::make_unique<LoopbackLink>(io, queue_frames, name + ".a");
  auto b = std::make_unique<LoopbackLink>(io, queue_frames, name + ".b");
  a->peer_ = b.get();
  b->peer_ = a.get();
  return {std::move(a), std::move(b)};
}

PushResult LoopbackLink::push(std::span<const std::byte> frame) noexcept {
  if (frame.size() > kMaxFrameBytes) {
    ++counters_.oversize;
    return PushResult::rejected;
  }
  if (!up_ || !peer_) return PushResult::link_down;
  LoopbackLink& p = *peer_;
  if (p.count_ == p.rx_.size()) {
    ++counters_.tx_would_block;
    return PushResult::try_again_later;
  }
  Slot& s = p.rx_[(p.head_ + p.count_) % p.rx_.size()];
  std::memcpy(s.bytes.data(), frame.data(), frame.size());
  s.len = frame.size();
  ++p.count_;
  ++counters_.frames_tx;
  counters_.bytes_tx += frame.size();
  if (!p.drain_posted_) {
    p.drain_posted_ = true;
    boost::asio::post(io_, [&p] { p.drain(); });
  }
  return PushResult::accepted;
}

void LoopbackLink::drain() {
  drain_posted_ = false;
  std::size_t n = count_;  // frames queued during delivery wait for the next drain
  while (n-- > 0 && count_ > 0) {
    Slot& s = rx_[head_];
    head_ = (head_ + 1) % rx_.size();
    --count_;
    counters_.bytes_rx += s.len;
    if (check_frame({s.bytes.data(), s.len}, counters_)) deliver({s.bytes.data(), s.len});
  }
  if (count_ > 0 && !drain_posted_) {
    drain_posted_ = true;
    boost::asio::post(io_, [this] { drain(); });
  }
}

LinkState LoopbackLink::state() const noexcept {
  return up_ && peer_ ? LinkState::up : LinkState::down;
}

void LoopbackLink::set_up(bool up) {
  for (LoopbackLink* l : {this, peer_}) {
    if (!l || l->up_ == up) continue;
    l->up_ = up;
    if (!up) {
      l->counters_.tx_dropped += l->count_;
      l->count_ = 0;
      ++l->counters_.disconnects;
    } else {
      ++l->counters_.reconnects;
    }
    l->notify_state(up ? LinkState::up : LinkState::down);
  }
}

}  // namespace argonaut::sensornet
