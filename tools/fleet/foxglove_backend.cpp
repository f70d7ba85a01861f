// The Foxglove bridge: a Foxglove WebSocket protocol server (subprotocol foxglove.websocket.v1,
// JSON encoding) on Boost.Beast, so that Foxglove shows the robot live (docs/FLEET.md,
// "## Foxglove"; the channels are in foxglove_channels.hpp).
//
// Threads: the server runs on an io_context and a thread of its own. publish() (the bridge's
// worker thread) encodes an event and posts it there; nothing else crosses. Every session's
// state lives on the io thread only, so there is no lock on the data path. A client that reads
// slower than the robot publishes has a bounded queue: what does not fit is dropped and counted
// (messages_dropped), never waited for.
#include <array>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <deque>
#include <map>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>

#include "backend.hpp"
#include "foxglove_channels.hpp"

namespace argonaut::fleet {
namespace {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;
using json = nlohmann::json;
using Clock = std::chrono::steady_clock;

constexpr const char* kSubprotocol = "foxglove.websocket.v1";
/// A client's message larger than this closes its connection (1009): commands are small.
constexpr std::size_t kMaxClientMessageBytes = 64 * 1024;
/// Bytes waiting for one client, whatever their count (a long path is tens of kB).
constexpr std::size_t kMaxClientQueueBytes = 8u << 20;
/// Connections that have not finished their HTTP upgrade yet: more are closed at once, so a port
/// scan or a stuck client cannot hold the server's slots.
constexpr int kMaxHandshakes = 16;
constexpr auto kHandshakeTimeout = std::chrono::seconds(5);
/// Events posted to the io thread and not yet sent out: more are dropped (events_dropped).
constexpr int kMaxPendingEvents = 1024;
/// A text or binary message a client sends that the server does not accept gets a status reply
/// (level 2); after this many the client is closed (1008).
constexpr int kMaxBadMessagesPerClient = 100;

struct Stats {
  std::atomic<std::uint64_t> clients_accepted{0}, clients_refused{0}, messages_sent{0},
      messages_dropped{0}, bytes_sent{0}, bad_client_messages{0}, commands{0}, events_published{0},
      events_dropped{0};
  std::atomic<int> clients{0}, handshakes{0};
  std::atomic<std::int64_t> queued{0};  ///< messages in every client's queue
  std::atomic<int> pending_events{0};
};

class Server;

/// One connection: its HTTP upgrade, then the protocol. Lives on the io thread only.
class Session : public std::enable_shared_from_this<Session> {
 public:
  Session(Server& server, tcp::socket socket);
  void start();
  /// Queues a messageData frame for every subscription of this client to `channel`.
  void deliver(std::uint32_t channel, std::uint64_t stamp_ns,
               const std::shared_ptr<const std::string>& payload);
  void shutdown();
  /// Drops the connection without a close handshake (the io thread is stopped).
  void abandon() { end(); }

 private:
  struct Out {
    std::array<unsigned char, 13> head{};
    bool binary = false;
    std::shared_ptr<const std::string> body;
  };

  void on_request(beast::error_code ec);
  void refuse(http::status status, const std::string& why);
  void on_accept(beast::error_code ec);
  void read();
  void on_read(beast::error_code ec);
  void on_text(const std::string& text);
  void on_binary(const std::string& data);
  void bad(const std::string& why);
  void status(int level, const std::string& message);
  void send_text(std::string text);
  void enqueue(Out out);
  void write_next();
  void close(websocket::close_reason why);
  void end();

  Server& server_;
  websocket::stream<beast::tcp_stream> ws_;
  beast::flat_buffer buffer_;
  std::optional<http::request_parser<http::empty_body>> parser_;
  std::shared_ptr<http::response<http::string_body>> refusal_;
  std::deque<Out> queue_;  ///< waiting to be written
  Out inflight_;           ///< being written: its buffers must outlive the write
  std::size_t queued_bytes_ = 0;
  websocket::close_reason close_reason_;
  bool upgraded_ = false, writing_ = false, closing_ = false, ended_ = false;
  int bad_messages_ = 0;
  std::map<std::uint32_t, std::uint32_t> subscriptions_;  ///< subscription id -> channel
  std::map<std::uint32_t, std::string> client_channels_;  ///< client channel id -> topic
};

class Server {
 public:
  Server(const FoxgloveConfig& c, const FleetConfig& fleet, CommandSink commands)
      : config_(c), robot_(fleet.robot), commands_(std::move(commands)) {
    try {
      const auto address = asio::ip::make_address(c.bind);
      const tcp::endpoint ep(address, c.port);
      acceptor_.open(ep.protocol());
      acceptor_.set_option(asio::socket_base::reuse_address(true));
      acceptor_.bind(ep);
      acceptor_.listen();
      const auto port = acceptor_.local_endpoint().port();
      endpoint_ =
          "ws://" + (address.is_v6() ? "[" + c.bind + "]" : c.bind) + ":" + std::to_string(port);
    } catch (const boost::system::system_error& e) {
      throw std::runtime_error("fleet.foxglove: cannot listen on " + c.bind + ":" +
                               std::to_string(c.port) + ": " + e.code().message());
    }
    build_greeting();
    accept();
    thread_ = std::thread([this] { ioc_.run(); });
    std::fprintf(stderr,
                 "fleet.foxglove: serving %s (Foxglove: Open connection > Foxglove "
                 "WebSocket)\n",
                 endpoint_.c_str());
  }
  ~Server() { stop(); }
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  /// From the worker thread: hands one event's messages to the io thread (never blocks).
  void broadcast(std::vector<foxglove::Message> messages, std::uint64_t stamp_ns) {
    if (stats_.pending_events.fetch_add(1) >= kMaxPendingEvents) {
      stats_.pending_events.fetch_sub(1);
      stats_.events_dropped.fetch_add(1, std::memory_order_relaxed);
      return;
    }
    stats_.events_published.fetch_add(1, std::memory_order_relaxed);
    asio::post(ioc_, [this, m = std::move(messages), stamp_ns]() mutable {
      for (auto& msg : m) {
        const auto payload = std::make_shared<const std::string>(std::move(msg.payload));
        for (const auto& s : sessions_) s->deliver(msg.channel, stamp_ns, payload);
      }
      stats_.pending_events.fetch_sub(1);
    });
  }

  /// Waits until every posted event is written to every client (or `linger_s` passes).
  void drain(double linger_s) {
    const auto until = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                          std::chrono::duration<double>(linger_s));
    while (Clock::now() < until && (stats_.pending_events.load() > 0 || stats_.queued.load() > 0))
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }

  /// Closes every client ("going away"), then stops the io thread. Idempotent.
  void stop() {
    if (stopped_.exchange(true)) return;
    asio::post(ioc_, [this] {
      beast::error_code ec;
      acceptor_.close(ec);
      for (const auto& s : std::vector<std::shared_ptr<Session>>(all_.begin(), all_.end()))
        s->shutdown();
    });
    const auto until = Clock::now() + std::chrono::seconds(1);
    while (Clock::now() < until && (stats_.clients.load() > 0 || stats_.handshakes.load() > 0))
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    ioc_.stop();
    if (thread_.joinable()) thread_.join();
    // Clients that did not finish their close in time (one that stopped reading): their
    // connections are dropped here, with the io thread gone, so the counters end at 0 clients.
    for (const auto& s : std::vector<std::shared_ptr<Session>>(all_.begin(), all_.end()))
      s->abandon();
    sessions_.clear();
    all_.clear();
  }

  json counters() const {
    auto n = [](const auto& a) { return a.load(std::memory_order_relaxed); };
    return {{"endpoint", endpoint_},
            {"clients", n(stats_.clients)},
            {"clients_accepted", n(stats_.clients_accepted)},
            {"clients_refused", n(stats_.clients_refused)},
            {"messages_sent", n(stats_.messages_sent)},
            {"messages_dropped", n(stats_.messages_dropped)},
            {"bytes_sent", n(stats_.bytes_sent)},
            {"bad_client_messages", n(stats_.bad_client_messages)},
            {"commands", n(stats_.commands)},
            {"events_published", n(stats_.events_published)},
            {"events_dropped", n(stats_.events_dropped)}};
  }

  // For sessions (io thread).
  Stats& stats() { return stats_; }
  const FoxgloveConfig& config() const { return config_; }
  const std::shared_ptr<const std::string>& server_info() const { return server_info_; }
  const std::shared_ptr<const std::string>& advertise() const { return advertise_; }
  void command(const Command& c) {
    stats_.commands.fetch_add(1, std::memory_order_relaxed);
    if (commands_) commands_(c);
  }
  /// A session that finished its upgrade starts receiving broadcasts.
  void joined(const std::shared_ptr<Session>& s) { sessions_.push_back(s); }
  void left(Session* s) {
    std::erase_if(sessions_, [s](const auto& p) { return p.get() == s; });
    std::erase_if(all_, [s](const auto& p) { return p.get() == s; });
  }
  bool stopping() const { return stopped_.load(); }

 private:
  void build_greeting() {
    json caps = json::array();
    if (config_.client_publish) caps.push_back("clientPublish");
    json info{{"op", "serverInfo"},
              {"name", "argonaut " + robot_},
              {"capabilities", caps},
              {"metadata", {{"robot", robot_}}},
              {"sessionId", std::to_string(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                               std::chrono::system_clock::now().time_since_epoch())
                                               .count())}};
    if (config_.client_publish) {
      info["supportedEncodings"] = json::array({"json"});
      info["metadata"]["client_topics"] = foxglove::kClientTopics;
    }
    server_info_ = std::make_shared<const std::string>(info.dump());
    json chans = json::array();
    for (const auto& c : foxglove::channels())
      chans.push_back({{"id", c.id},
                       {"topic", c.topic},
                       {"encoding", "json"},
                       {"schemaName", c.schema_name},
                       {"schema", c.schema},
                       {"schemaEncoding", "jsonschema"}});
    advertise_ = std::make_shared<const std::string>(
        json{{"op", "advertise"}, {"channels", std::move(chans)}}.dump());
  }

  void accept() {
    acceptor_.async_accept([this](beast::error_code ec, tcp::socket socket) {
      if (ec) {
        if (ec == asio::error::operation_aborted || !acceptor_.is_open()) return;
        accept();  // e.g. out of descriptors: keep serving the clients we have
        return;
      }
      if (stats_.handshakes.load() >= kMaxHandshakes) {
        stats_.clients_refused.fetch_add(1, std::memory_order_relaxed);
        beast::error_code ignore;
        socket.close(ignore);
      } else {
        auto s = std::make_shared<Session>(*this, std::move(socket));
        all_.push_back(s);
        s->start();
      }
      accept();
    });
  }

  FoxgloveConfig config_;
  std::string robot_;
  CommandSink commands_;
  asio::io_context ioc_;  // first: destroyed last, after everything that uses it
  tcp::acceptor acceptor_{ioc_};
  std::string endpoint_;
  std::shared_ptr<const std::string> server_info_, advertise_;
  std::vector<std::shared_ptr<Session>> sessions_;  ///< upgraded (io thread)
  std::vector<std::shared_ptr<Session>> all_;       ///< every connection (io thread)
  Stats stats_;
  std::atomic<bool> stopped_{false};
  std::thread thread_;
};

Session::Session(Server& server, tcp::socket socket) : server_(server), ws_(std::move(socket)) {}

void Session::start() {
  server_.stats().handshakes.fetch_add(1);
  parser_.emplace();
  parser_->header_limit(8 * 1024);
  beast::get_lowest_layer(ws_).expires_after(kHandshakeTimeout);
  http::async_read(
      ws_.next_layer(), buffer_, *parser_,
      [self = shared_from_this()](beast::error_code ec, std::size_t) { self->on_request(ec); });
}

void Session::on_request(beast::error_code ec) {
  if (ended_) return;  // closed by stop()
  if (ec) {            // not HTTP, too long, or too slow: nothing a client could read
    server_.stats().clients_refused.fetch_add(1, std::memory_order_relaxed);
    end();
    return;
  }
  const auto& req = parser_->get();
  if (!websocket::is_upgrade(req)) {
    refuse(http::status::bad_request,
           "argonaut: this is a Foxglove WebSocket server: connect with the WebSocket "
           "subprotocol foxglove.websocket.v1 (in Foxglove: Open connection > Foxglove "
           "WebSocket)\n");
    return;
  }
  bool offered = false;
  const std::string protocols(req[http::field::sec_websocket_protocol]);
  std::size_t start = 0;
  while (start <= protocols.size()) {
    std::size_t comma = protocols.find(',', start);
    if (comma == std::string::npos) comma = protocols.size();
    std::string p = protocols.substr(start, comma - start);
    const auto b = p.find_first_not_of(" \t"), e = p.find_last_not_of(" \t");
    if (b != std::string::npos && p.substr(b, e - b + 1) == kSubprotocol) offered = true;
    start = comma + 1;
  }
  if (!offered) {
    refuse(http::status::bad_request,
           "argonaut: the WebSocket subprotocol must be foxglove.websocket.v1 (offered: \"" +
               protocols + "\")\n");
    return;
  }
  if (server_.stats().clients.load() >= server_.config().max_clients) {
    refuse(http::status::service_unavailable, "argonaut: too many Foxglove clients (max_clients " +
                                                  std::to_string(server_.config().max_clients) +
                                                  ")\n");
    return;
  }
  beast::get_lowest_layer(ws_).expires_never();  // the websocket's own timeouts from here
  auto timeouts = websocket::stream_base::timeout::suggested(beast::role_type::server);
  timeouts.handshake_timeout = kHandshakeTimeout;
  ws_.set_option(timeouts);
  ws_.set_option(websocket::stream_base::decorator([](websocket::response_type& res) {
    res.set(http::field::server, "argonaut");
    res.set(http::field::sec_websocket_protocol, kSubprotocol);
  }));
  ws_.read_message_max(kMaxClientMessageBytes);
  ws_.async_accept(req, [self = shared_from_this()](beast::error_code e) { self->on_accept(e); });
}

void Session::refuse(http::status status, const std::string& why) {
  server_.stats().clients_refused.fetch_add(1, std::memory_order_relaxed);
  refusal_ = std::make_shared<http::response<http::string_body>>(status, 11);
  refusal_->set(http::field::server, "argonaut");
  refusal_->set(http::field::content_type, "text/plain");
  refusal_->keep_alive(false);
  refusal_->body() = why;
  refusal_->prepare_payload();
  http::async_write(
      ws_.next_layer(), *refusal_, [self = shared_from_this()](beast::error_code, std::size_t) {
        beast::error_code ignore;
        beast::get_lowest_layer(self->ws_).socket().shutdown(tcp::socket::shutdown_send, ignore);
        self->end();
      });
}

void Session::on_accept(beast::error_code ec) {
  if (ec) {
    server_.stats().clients_refused.fetch_add(1, std::memory_order_relaxed);
    end();
    return;
  }
  if (server_.stopping()) {
    end();
    return;
  }
  upgraded_ = true;
  server_.stats().handshakes.fetch_sub(1);
  server_.stats().clients.fetch_add(1);
  server_.stats().clients_accepted.fetch_add(1, std::memory_order_relaxed);
  parser_.reset();
  server_.joined(shared_from_this());
  enqueue({{}, false, server_.server_info()});
  enqueue({{}, false, server_.advertise()});
  read();
}

void Session::read() {
  buffer_.clear();
  ws_.async_read(buffer_, [self = shared_from_this()](beast::error_code ec, std::size_t) {
    self->on_read(ec);
  });
}

void Session::on_read(beast::error_code ec) {
  if (ec) {  // closed by the client, too big (Beast answers 1009), or a broken connection
    end();
    return;
  }
  std::string data = beast::buffers_to_string(buffer_.data());
  if (ws_.got_text())
    on_text(data);
  else
    on_binary(data);
  if (!ended_ && !closing_) read();
}

void Session::on_text(const std::string& text) {
  const json j = json::parse(text, nullptr, false);
  if (j.is_discarded() || !j.is_object() || !j.contains("op") || !j["op"].is_string()) {
    bad("not a JSON object with a string \"op\"");
    return;
  }
  const std::string op = j["op"].get<std::string>();
  // An unsigned 32-bit id at obj[key] (obj may be anything); false when there is none.
  auto u32 = [](const json& obj, const char* key, std::uint32_t& out) {
    const json* v = &obj;
    if (key) {
      if (!obj.is_object() || !obj.contains(key)) return false;
      v = &obj[key];
    }
    if (!v->is_number_unsigned() || v->get<std::uint64_t>() > 0xffffffffULL) return false;
    out = static_cast<std::uint32_t>(v->get<std::uint64_t>());
    return true;
  };
  if (op == "subscribe") {
    if (!j.contains("subscriptions") || !j["subscriptions"].is_array()) {
      bad("subscribe: \"subscriptions\" must be a list");
      return;
    }
    for (const json& s : j["subscriptions"]) {
      std::uint32_t id = 0, ch = 0;
      if (!u32(s, "id", id) || !u32(s, "channelId", ch)) {
        bad("subscribe: each subscription needs an \"id\" and a \"channelId\" (unsigned 32-bit)");
        continue;
      }
      if (ch < 1 || ch > foxglove::channels().size()) {
        bad("subscribe: no channel " + std::to_string(ch));
        continue;
      }
      if (!subscriptions_.emplace(id, ch).second)
        bad("subscribe: subscription id " + std::to_string(id) + " is already in use");
    }
    return;
  }
  if (op == "unsubscribe") {
    if (!j.contains("subscriptionIds") || !j["subscriptionIds"].is_array()) {
      bad("unsubscribe: \"subscriptionIds\" must be a list");
      return;
    }
    for (const json& v : j["subscriptionIds"]) {
      std::uint32_t id = 0;
      if (!u32(v, nullptr, id) || subscriptions_.erase(id) == 0)
        bad("unsubscribe: no subscription " + v.dump());
    }
    return;
  }
  if (op == "advertise" || op == "unadvertise") {
    if (!server_.config().client_publish) {
      bad(op + ": this server does not take messages from clients (fleet.foxglove." +
          "client_publish is off)");
      return;
    }
    const char* key = op == "advertise" ? "channels" : "channelIds";
    if (!j.contains(key) || !j[key].is_array()) {
      bad(op + ": \"" + key + "\" must be a list");
      return;
    }
    for (const json& c : j[key]) {
      if (op == "unadvertise") {
        std::uint32_t id = 0;
        if (!u32(c, nullptr, id) || client_channels_.erase(id) == 0)
          bad("unadvertise: no channel " + c.dump());
        continue;
      }
      std::uint32_t id = 0;
      const bool id_ok = u32(c, "id", id);
      const bool topic_ok = c.is_object() && c.contains("topic") && c["topic"].is_string();
      const std::string topic = topic_ok ? c["topic"].get<std::string>() : std::string();
      if (!id_ok || !topic_ok) {
        bad("advertise: each channel needs an \"id\" (unsigned 32-bit) and a \"topic\"");
      } else if (!c.contains("encoding") || c["encoding"] != "json") {
        bad("advertise: " + topic + ": the encoding must be \"json\"");
      } else if (!foxglove::client_topic_known(topic)) {
        bad("advertise: " + topic + ": not accepted (a client may publish on " +
            foxglove::kClientTopics + ")");
      } else {
        client_channels_[id] = topic;
      }
    }
    return;
  }
  bad("unsupported op \"" + op + "\"");
}

void Session::on_binary(const std::string& data) {
  if (data.empty() || static_cast<unsigned char>(data[0]) != 0x01 || data.size() < 5) {
    bad("unsupported binary message (only client message data, opcode 0x01)");
    return;
  }
  if (!server_.config().client_publish) {
    bad("this server does not take messages from clients (fleet.foxglove.client_publish is off)");
    return;
  }
  std::uint32_t id = 0;
  for (int i = 0; i < 4; ++i)
    id |= static_cast<std::uint32_t>(static_cast<unsigned char>(data[1 + i])) << (8 * i);
  const auto it = client_channels_.find(id);
  if (it == client_channels_.end()) {
    bad("message data on channel " + std::to_string(id) + ", which is not advertised");
    return;
  }
  const json payload = json::parse(data.begin() + 5, data.end(), nullptr, false);
  if (payload.is_discarded()) {
    bad(it->second + ": the payload is not JSON");
    return;
  }
  std::string why;
  const auto c = foxglove::command_from_client(it->second, payload, why);
  if (!c) {
    bad(it->second + ": " + why);
    return;
  }
  server_.command(*c);
}

void Session::bad(const std::string& why) {
  server_.stats().bad_client_messages.fetch_add(1, std::memory_order_relaxed);
  status(2, why);
  if (++bad_messages_ >= kMaxBadMessagesPerClient)
    close({websocket::close_code::policy_error, "too many bad messages"});
}

/// Drops what is still queued (flush() already waited for it as long as it could), then closes
/// once the write in flight, if any, is done.
void Session::close(websocket::close_reason why) {
  if (ended_ || closing_) return;
  closing_ = true;
  close_reason_ = std::move(why);
  if (!queue_.empty()) {
    server_.stats().messages_dropped.fetch_add(queue_.size(), std::memory_order_relaxed);
    server_.stats().queued.fetch_sub(static_cast<std::int64_t>(queue_.size()));
    queue_.clear();
    queued_bytes_ = 0;
  }
  if (!writing_)
    ws_.async_close(close_reason_, [self = shared_from_this()](beast::error_code) { self->end(); });
}

void Session::status(int level, const std::string& message) {
  send_text(json{{"op", "status"}, {"level", level}, {"message", message}}.dump(
      -1, ' ', false, json::error_handler_t::replace));
}

void Session::send_text(std::string text) {
  enqueue({{}, false, std::make_shared<const std::string>(std::move(text))});
}

void Session::deliver(std::uint32_t channel, std::uint64_t stamp_ns,
                      const std::shared_ptr<const std::string>& payload) {
  for (const auto& [sub, ch] : subscriptions_) {
    if (ch != channel) continue;
    Out o;
    o.binary = true;
    o.body = payload;
    o.head[0] = 0x01;
    for (int i = 0; i < 4; ++i) o.head[1 + i] = static_cast<unsigned char>(sub >> (8 * i));
    for (int i = 0; i < 8; ++i) o.head[5 + i] = static_cast<unsigned char>(stamp_ns >> (8 * i));
    enqueue(std::move(o));
  }
}

void Session::enqueue(Out out) {
  if (ended_ || closing_) return;
  const auto cap = static_cast<std::size_t>(server_.config().client_queue_messages);
  if (queue_.size() >= cap || queued_bytes_ + out.body->size() > kMaxClientQueueBytes) {
    server_.stats().messages_dropped.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  queued_bytes_ += out.body->size();
  queue_.push_back(std::move(out));
  server_.stats().queued.fetch_add(1);
  if (!writing_) write_next();
}

void Session::write_next() {
  if (queue_.empty() || ended_) return;
  writing_ = true;
  inflight_ = std::move(queue_.front());
  queue_.pop_front();
  queued_bytes_ -= inflight_.body->size();
  const Out& o = inflight_;
  ws_.binary(o.binary);
  const std::array<asio::const_buffer, 2> buffers{
      asio::buffer(o.head.data(), o.binary ? o.head.size() : 0), asio::buffer(*o.body)};
  ws_.async_write(buffers, [self = shared_from_this()](beast::error_code ec, std::size_t n) {
    self->writing_ = false;
    self->inflight_.body.reset();
    auto& st = self->server_.stats();
    st.queued.fetch_sub(1);
    if (ec) {
      self->end();
      return;
    }
    st.messages_sent.fetch_add(1, std::memory_order_relaxed);
    st.bytes_sent.fetch_add(n, std::memory_order_relaxed);
    if (self->closing_) {
      if (!self->ended_)
        self->ws_.async_close(self->close_reason_, [self](beast::error_code) { self->end(); });
      return;
    }
    self->write_next();
  });
}

void Session::shutdown() {
  if (ended_) return;
  if (!upgraded_) {
    beast::error_code ignore;
    beast::get_lowest_layer(ws_).socket().close(ignore);
    end();
    return;
  }
  close({websocket::close_code::going_away, "argonaut is stopping"});
}

void Session::end() {
  if (ended_) return;
  ended_ = true;
  auto& st = server_.stats();
  if (upgraded_)
    st.clients.fetch_sub(1);
  else
    st.handshakes.fetch_sub(1);
  st.queued.fetch_sub(static_cast<std::int64_t>(queue_.size()));  // inflight_: its handler
  queue_.clear();
  queued_bytes_ = 0;
  beast::error_code ignore;
  beast::get_lowest_layer(ws_).socket().close(ignore);
  server_.left(this);
}

class FoxgloveBackend final : public Backend {
 public:
  FoxgloveBackend(const FoxgloveConfig& c, const FleetConfig& fleet, CommandSink commands)
      : robot_(fleet.robot), server_(c, fleet, std::move(commands)) {}
  ~FoxgloveBackend() override { server_.stop(); }

  const char* name() const noexcept override { return "foxglove"; }

  void publish(const Event& e) override {
    const double t_s = std::visit([](const auto& v) { return v.t_s; }, e);
    // The robot's clock (seconds since its start) onto the wall clock, fixed at the first
    // event: Foxglove orders and plots by these stamps, and the recorded spacing is kept when a
    // log is replayed faster than it was recorded.
    if (!have_offset_) {
      const auto now = std::chrono::duration_cast<std::chrono::nanoseconds>(
                           std::chrono::system_clock::now().time_since_epoch())
                           .count();
      offset_ns_ = now - static_cast<std::int64_t>(std::llround(t_s * 1e9));
      have_offset_ = true;
    }
    const std::int64_t stamp = offset_ns_ + static_cast<std::int64_t>(std::llround(t_s * 1e9));
    const auto stamp_ns = static_cast<std::uint64_t>(std::max<std::int64_t>(stamp, 0));
    std::vector<foxglove::Message> out;
    foxglove::encode(e, stamp_ns, robot_, out);
    server_.broadcast(std::move(out), stamp_ns);
  }

  void flush(double linger_s) override {
    server_.drain(linger_s);
    server_.stop();
  }

  json counters() const override { return server_.counters(); }

 private:
  std::string robot_;
  bool have_offset_ = false;
  std::int64_t offset_ns_ = 0;
  Server server_;
};

}  // namespace

std::unique_ptr<Backend> make_foxglove_backend(const FoxgloveConfig& c, const FleetConfig& fleet,
                                               CommandSink commands) {
  return std::make_unique<FoxgloveBackend>(c, fleet, std::move(commands));
}

}  // namespace argonaut::fleet
