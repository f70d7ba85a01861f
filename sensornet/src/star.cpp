#include "argonaut/sensornet/star.hpp"

#include <stdexcept>

#include <boost/asio/post.hpp>

namespace argonaut::sensornet {

Hub::Hub(const Config& config) : config_(config) {
  if (config.address.is_broadcast() || config.address.depth() >= Address::kMaxDepth)
    throw std::invalid_argument("Hub: address " + config.address.to_string() +
                                " cannot have children (broadcast or 4 levels deep)");
}

void Hub::attach(Link& link) {
  ports_.push_back(&link);
  link.on_frame([this, l = &link](std::span<const std::byte> f) { on_frame(l, f); });
}

void Hub::add_uplink(Link& link) {
  uplink_ = &link;
  attach(link);
}

void Hub::add_child(std::uint8_t b, Link& link) {
  if (b == 0 || b == 255) throw std::invalid_argument("Hub: child level byte must be 1..254");
  if (children_[b])
    throw std::invalid_argument("Hub: child " + std::to_string(b) + " registered twice");
  children_[b] = &link;
  attach(link);
}

void Hub::add_local(Link& link) {
  local_ = &link;
  attach(link);
}

Link* Hub::route(Address dst) const noexcept {
  if (dst == config_.address) return local_;
  if (config_.address.contains(dst)) return children_[dst.level(config_.address.depth())];
  return uplink_;
}

void Hub::cut(Link* from, const FrameHeader& h) {
  ++counters_.cut;
  if (h.kind != Kind::data) return;  // acks/heartbeats are not reported back
  FrameHeader c;
  c.kind = Kind::cut;
  c.src = config_.address;
  c.dst = h.src;
  c.subject = h.subject;
  c.seq = h.seq;
  c.boot = h.boot & kBootIdMask;  // echoed: a notice for a previous boot is ignored by the source
  std::array<std::byte, 4> p{};
  for (int i = 0; i < 4; ++i)
    p[static_cast<std::size_t>(i)] = static_cast<std::byte>((h.dst.value >> (8 * i)) & 0xFF);
  std::array<std::byte, kMaxHeaderBytes + 4 + kCrcBytes> f{};
  const std::size_t n = encode_frame(c, p, f);
  Link* back = route(h.src);
  if (!back || back->state() != LinkState::up) back = from;
  if (back->push({f.data(), n}) != PushResult::accepted) ++counters_.notices_lost;
}

void Hub::on_frame(Link* from, std::span<const std::byte> frame) {
  FrameView v;
  if (decode_frame(frame, v)) {
    ++counters_.bad_frames;
    return;
  }
  if (v.header.hops >= config_.max_hops) {
    ++counters_.hop_limit;
    return;
  }
  const std::size_t len = encode_with_hops(v, static_cast<std::uint8_t>(v.header.hops + 1), buf_);
  if (len == 0) {  // cannot happen for a decoded frame; counted, never silent
    ++counters_.bad_frames;
    return;
  }
  const std::span<const std::byte> f(buf_.data(), len);
  const Address dst = v.header.dst;
  if (dst.is_broadcast()) {
    ++counters_.broadcast;
    for (Link* p : ports_) {
      if (p == from) continue;
      if (p->state() != LinkState::up || p->push(f) != PushResult::accepted) {
        ++counters_.broadcast_dropped;  // a flood: the copy for this port is lost, counted
        ++p->counters().cut_frames;
      }
    }
    return;
  }
  Link* to = route(dst);
  if (!to || to == from || to->state() != LinkState::up || to->push(f) != PushResult::accepted) {
    if (to) ++to->counters().cut_frames;
    return cut(from, v.header);
  }
  if (to == local_)
    ++counters_.local;
  else
    ++counters_.forwarded;
}

// ---------------------------------------------------------------------------------------------
struct TelemetryServer::Client {
  Client(boost::asio::io_context& io, int fd) : link(io, "telemetry", fd) {}
  StreamLink link;
  std::vector<std::uint16_t> subjects;
  bool subscribed = false, all = false, dead = false, authed = false;
};

TelemetryServer::TelemetryServer(boost::asio::io_context& io, const std::string& bind_address,
                                 std::uint16_t port, std::size_t max_clients)
    : TelemetryServer(io, bind_address, port, TelemetryOptions{max_clients, ""}) {}

TelemetryServer::TelemetryServer(boost::asio::io_context& io, const std::string& bind_address,
                                 std::uint16_t port, const TelemetryOptions& options)
    : io_(io), acceptor_(io), max_clients_(options.max_clients), token_(options.token) {
  boost::system::error_code ec;
  const auto addr = boost::asio::ip::make_address(bind_address, ec);
  if (ec) throw std::invalid_argument("telemetry: bad bind address '" + bind_address + "'");
  if (!addr.is_loopback() && token_.empty())
    throw std::invalid_argument("telemetry: bind address " + bind_address +
                                " is not a loopback address: a token is required (only "
                                "127.0.0.0/8 or ::1 may go without)");
  if (token_.size() > kMaxPayloadBytes)
    throw std::invalid_argument("telemetry: the token is longer than " +
                                std::to_string(kMaxPayloadBytes) + " bytes");
  const boost::asio::ip::tcp::endpoint ep(addr, port);
  acceptor_.open(ep.protocol(), ec);
  if (!ec) acceptor_.set_option(boost::asio::ip::tcp::acceptor::reuse_address(true), ec);
  if (!ec) acceptor_.bind(ep, ec);
  if (!ec) acceptor_.listen(boost::asio::socket_base::max_listen_connections, ec);
  if (ec)
    throw std::system_error(
        ec.value(), std::generic_category(),
        "telemetry: cannot listen on " + bind_address + ":" + std::to_string(port));
  port_ = acceptor_.local_endpoint().port();
  accept();
}

TelemetryServer::~TelemetryServer() {
  *alive_ = false;
  boost::system::error_code ignored;
  acceptor_.close(ignored);
}

std::size_t TelemetryServer::clients() const noexcept {
  std::size_t n = 0;
  for (const auto& c : clients_)
    if (!c->dead) ++n;
  return n;
}

namespace {
std::uint64_t stream_errors(const LinkCounters& c) {
  return c.crc_errors + c.framing_errors + c.version_errors + c.oversize;
}
}  // namespace

TelemetryCounters TelemetryServer::counters() const noexcept {
  TelemetryCounters c = counters_;
  for (const auto& client : clients_) c.garbage_frames += stream_errors(client->link.counters());
  return c;
}

void TelemetryServer::reap() {
  std::erase_if(clients_, [this](const std::unique_ptr<Client>& c) {
    if (c->dead) counters_.garbage_frames += stream_errors(c->link.counters());
    return c->dead;
  });
}

void TelemetryServer::accept() {
  acceptor_.async_accept([this, alive = alive_](const boost::system::error_code& ec,
                                                boost::asio::ip::tcp::socket s) {
    if (!*alive || ec) return;
    reap();
    if (clients() >= max_clients_) {
      ++counters_.rejected;
      boost::system::error_code ignored;
      s.close(ignored);
      accept();
      return;
    }
    ++counters_.accepted;
    s.set_option(boost::asio::ip::tcp::no_delay(true));
    auto c = std::make_unique<Client>(io_, s.release());
    Client* raw = c.get();
    raw->link.on_state([this, raw](LinkState st) {
      if (st == LinkState::down && !raw->dead) {
        raw->dead = true;
        ++counters_.disconnects;
      }
    });
    raw->authed = token_.empty();
    raw->link.on_frame([this, raw](std::span<const std::byte> f) {
      FrameView v;
      if (raw->dead) return;  // the rest of a read after the client was refused
      if (!raw->authed) {
        // The first frame must be the token; anything else closes the client. The compare
        // looks at every byte whatever the first mismatch (no timing hint of a prefix).
        bool ok = !decode_frame(f, v) && v.header.kind == Kind::data &&
                  v.header.subject == kSubjectTelemetryAuth && v.payload.size() == token_.size();
        unsigned diff = 0;
        for (std::size_t i = 0; ok && i < token_.size(); ++i)
          diff |= std::to_integer<unsigned>(v.payload[i]) ^ static_cast<unsigned char>(token_[i]);
        if (!ok || diff != 0) {
          ++counters_.auth_failed;
          raw->dead = true;
          raw->link.stop();
          return;
        }
        raw->authed = true;
        return;
      }
      if (decode_frame(f, v) || v.header.kind != Kind::subscribe || v.payload.size() % 2 != 0 ||
          v.payload.size() > 128) {
        ++counters_.bad_requests;
        return;
      }
      raw->subjects.clear();
      for (std::size_t i = 0; i + 1 < v.payload.size(); i += 2)
        raw->subjects.push_back(
            static_cast<std::uint16_t>(std::to_integer<unsigned>(v.payload[i]) |
                                       (std::to_integer<unsigned>(v.payload[i + 1]) << 8)));
      raw->all = raw->subjects.empty();
      raw->subscribed = true;
      ++counters_.subscriptions;
    });
    clients_.push_back(std::move(c));
    raw->link.start();
    accept();
  });
}

void TelemetryServer::attach(Node& node) {
  node.subscribe_all([this](const Delivery& d, std::span<const std::byte> p) {
    publish(d.src, d.subject, p, d.age);
  });
}

void TelemetryServer::publish(Address src, std::uint16_t subject,
                              std::span<const std::byte> payload,
                              std::chrono::microseconds age) noexcept {
  FrameHeader h;
  h.kind = Kind::data;
  h.src = src;
  h.dst = kBroadcast;
  h.subject = subject;
  h.seq = seq_++;
  h.age_us = static_cast<std::uint32_t>(std::min<std::int64_t>(age.count(), 0xFFFFFFFF));
  const std::size_t n = encode_frame(h, payload, buf_);
  if (n == 0) {
    ++counters_.too_large;
    return;
  }
  for (auto& c : clients_) {
    if (c->dead || !c->subscribed) continue;
    if (!c->all && std::find(c->subjects.begin(), c->subjects.end(), subject) == c->subjects.end())
      continue;
    if (c->link.push({buf_.data(), n}) == PushResult::accepted)
      ++counters_.forwarded;
    else
      ++counters_.dropped;
  }
}

TelemetryClient::TelemetryClient(boost::asio::io_context& io, std::uint16_t port,
                                 std::vector<std::uint16_t> subjects, Handler h,
                                 const std::string& token)
    : handler_(std::move(h)) {
  boost::asio::ip::tcp::socket s(io);
  boost::system::error_code ec;
  s.connect({boost::asio::ip::address_v4::loopback(), port}, ec);
  if (ec)
    throw std::system_error(ec.value(), std::generic_category(),
                            "telemetry: cannot connect to 127.0.0.1:" + std::to_string(port));
  s.set_option(boost::asio::ip::tcp::no_delay(true));
  link_ = std::make_unique<StreamLink>(io, "telemetry-client", s.release());
  link_->on_frame([this](std::span<const std::byte> f) {
    FrameView v;
    if (decode_frame(f, v) || v.header.kind != Kind::data) return;
    Delivery d;
    d.src = v.header.src;
    d.subject = v.header.subject;
    d.seq = v.header.seq;
    d.age = std::chrono::microseconds(v.header.age_us);
    d.via = link_.get();
    if (handler_) handler_(d, v.payload);
  });
  link_->start();
  if (!token.empty()) {
    FrameHeader ah;
    ah.kind = Kind::data;
    ah.subject = kSubjectTelemetryAuth;
    std::array<std::byte, kMaxFrameBytes> af{};
    const std::size_t an = encode_frame(
        ah,
        std::span<const std::byte>(reinterpret_cast<const std::byte*>(token.data()), token.size()),
        af);
    if (an == 0) throw std::invalid_argument("telemetry: the token is too long");
    (void)link_->push({af.data(), an});
  }
  std::vector<std::byte> p;
  for (const std::uint16_t sub : subjects) {
    p.push_back(static_cast<std::byte>(sub & 0xFF));
    p.push_back(static_cast<std::byte>(sub >> 8));
  }
  FrameHeader hd;
  hd.kind = Kind::subscribe;
  std::array<std::byte, kMaxFrameBytes> f{};
  const std::size_t n = encode_frame(hd, p, f);
  if (n == 0) throw std::invalid_argument("telemetry: too many subjects");
  (void)link_->push({f.data(), n});
}

TelemetryClient::~TelemetryClient() {
  link_->stop();
}

}  // namespace argonaut::sensornet
