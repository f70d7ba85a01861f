// The DDS bridge (docs/FLEET.md, "DDS"): Cyclone DDS's C API with ROS 2's wire conventions, so
// that a ROS 2 system on the same domain sees the robot without a bridge: topics "rt/<ns>/<name>",
// type names "pkg::msg::dds_::Name_" (idlc, msgs/dds/*.idl), XCDR1 of @final types, ROS 2's
// default QoS (reliable, volatile, keep last 10). Events are written on the plugin's worker
// thread; samples from the fleet arrive on Cyclone's listener thread and go to the CommandSink.
#include <dds/dds.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

#include "backend.hpp"
#include "dds_convert.hpp"

namespace argonaut::fleet {
namespace {

using json = nlohmann::json;

std::string retcode(dds_return_t rc) {
  return dds_strretcode(rc < 0 ? -rc : rc);
}

/// Deletes a Cyclone entity (and its children) when it goes.
class Entity {
 public:
  Entity() = default;
  explicit Entity(dds_entity_t e) : e_(e) {}
  Entity(const Entity&) = delete;
  Entity& operator=(const Entity&) = delete;
  ~Entity() {
    if (e_ > 0) (void)dds_delete(e_);
  }
  void reset(dds_entity_t e) {
    if (e_ > 0) (void)dds_delete(e_);
    e_ = e;
  }
  dds_entity_t get() const noexcept { return e_; }

 private:
  dds_entity_t e_ = 0;
};

struct QosDeleter {
  void operator()(dds_qos_t* q) const noexcept { dds_delete_qos(q); }
};
using Qos = std::unique_ptr<dds_qos_t, QosDeleter>;

struct ListenerDeleter {
  void operator()(dds_listener_t* l) const noexcept { dds_delete_listener(l); }
};

/// Latencies of the peers' bearings, from the sample's header stamp to its arrival (both on
/// this machine's system clock), in 10 us bins up to 100 ms.
class LatencyHistogram {
 public:
  void add(std::int64_t ns) {
    const std::int64_t bin = std::max<std::int64_t>(0, ns) / kBinNs;
    const std::lock_guard lock(mutex_);
    ++bins_[static_cast<std::size_t>(std::min<std::int64_t>(bin, kBins - 1))];
    ++count_;
    max_ns_ = std::max(max_ns_, ns);
  }
  json summary() const {
    const std::lock_guard lock(mutex_);
    json j{{"count", count_}};
    if (count_ == 0) return j;
    auto quantile_ms = [&](double q) {
      const auto want = static_cast<std::uint64_t>(q * static_cast<double>(count_ - 1)) + 1;
      std::uint64_t seen = 0;
      for (std::size_t i = 0; i < bins_.size(); ++i) {
        seen += bins_[i];
        if (seen >= want) return static_cast<double>((i + 1) * kBinNs) / 1e6;  // bin's top
      }
      return static_cast<double>(max_ns_) / 1e6;
    };
    j["p50_ms"] = quantile_ms(0.50);
    j["p99_ms"] = quantile_ms(0.99);
    j["max_ms"] = static_cast<double>(max_ns_) / 1e6;
    j["over_100ms"] = bins_.back();
    return j;
  }

 private:
  static constexpr std::int64_t kBinNs = 10'000;
  static constexpr std::int64_t kBins = 10'001;  // the last: 100 ms and more
  mutable std::mutex mutex_;
  std::array<std::uint64_t, kBins> bins_{};
  std::uint64_t count_ = 0;
  std::int64_t max_ns_ = 0;
};

class DdsBackend final : public Backend {
 public:
  DdsBackend(const DdsConfig& c, const FleetConfig& fleet, CommandSink commands)
      : config_(c), sink_(std::move(commands)) {
    frames_.odom = c.odom_frame;
    frames_.base = c.base_frame;
    frames_.robot = fleet.robot;
    peer_received_ = std::make_unique<std::atomic<std::uint64_t>[]>(c.peers.size());
    start();
  }
  ~DdsBackend() override {
    // Deleting the participant waits for listener calls in progress and stops new ones, before
    // any member they use goes.
    participant_.reset(0);
    domain_.reset(0);
  }

  const char* name() const noexcept override { return "dds"; }

  void publish(const Event& e) override {
    const std::int64_t now = dds::unix_now_ns();
    if (const auto* b = std::get_if<Bearing>(&e)) {
      const auto s = dds::to_bearing(*b, frames_, now);
      write(bearing_w_, &s, bearings_);
    } else if (const auto* o = std::get_if<Odometry>(&e)) {
      const auto s = dds::to_odometry(*o, frames_, now);
      write(odom_w_, &s, odoms_);
    } else if (const auto* h = std::get_if<HeardMessage>(&e)) {
      const auto s = dds::to_heard(*h, frames_, now);
      write(heard_w_, &s, heard_);
    } else if (const auto* p = std::get_if<Path>(&e)) {
      const auto s = dds::to_path(*p, frames_, now, path_storage_);
      write(path_w_, &s, paths_);
    } else if (const auto* st = std::get_if<Status>(&e)) {
      const auto s = dds::to_status(*st, frames_, now);
      write(status_w_, &s, statuses_);
    } else if (const auto* t = std::get_if<WheelTwist>(&e); t && cmd_vel_w_ > 0) {
      const auto s = dds::to_twist(t->v_m_s, t->omega_rad_s);
      write(cmd_vel_w_, &s, twists_);
    } else {
      not_sent_.fetch_add(1, std::memory_order_relaxed);  // audio level; twists when not "publish"
    }
  }

  void flush(double linger_s) override {
    const auto timeout = static_cast<dds_duration_t>(std::clamp(linger_s, 0.0, 600.0) * 1e9);
    for (const dds_entity_t w : {heard_w_, bearing_w_, odom_w_, path_w_, status_w_, cmd_vel_w_})
      if (w > 0) (void)dds_wait_for_acks(w, timeout);  // a peer that has gone does not block it
  }

  json counters() const override {
    json c{{"endpoint", "dds domain " + std::to_string(config_.domain_id)},
           {"namespace", config_.topic_namespace},
           {"published",
            {{"heard", heard_.load()},
             {"bearing", bearings_.load()},
             {"odom", odoms_.load()},
             {"path", paths_.load()},
             {"status", statuses_.load()},
             {"cmd_vel", twists_.load()}}},
           {"not_sent", not_sent_.load()},
           {"received",
            {{"cmd_vel", rx_twist_.load()},
             {"goal_pose", rx_goal_.load()},
             {"estop", rx_estop_.load()},
             {"say", rx_say_.load()}}},
           {"rejected", rejected_.load()}};
    if (const std::lock_guard lock(reject_mutex_); !last_reject_.empty())
      c["last_rejected"] = last_reject_;
    if (!config_.peers.empty()) {
      json peers = json::object();
      std::uint64_t lost = 0;
      for (std::size_t i = 0; i < config_.peers.size(); ++i) {
        peers[config_.peers[i]] = peer_received_[i].load();
        dds_sample_lost_status_t st{};
        if (dds_get_sample_lost_status(peer_r_[i], &st) == DDS_RETCODE_OK) lost += st.total_count;
      }
      c["peer_bearings"] = std::move(peers);
      c["peer_samples_lost"] = lost;
      c["peer_latency"] = latency_.summary();
    }
    return c;
  }

 private:
  enum class Kind { twist, goal, estop, say, peer_bearing };
  struct ReaderArg {
    DdsBackend* self;
    Kind kind;
    std::size_t peer;
  };

  void start() {
    const int domain = config_.domain_id;
    if (!config_.cyclone_config.empty()) {
      const dds_entity_t d =
          dds_create_domain(static_cast<dds_domainid_t>(domain), config_.cyclone_config.c_str());
      if (d < 0)
        throw std::runtime_error("fleet.dds.cyclone_config: Cyclone DDS refused it for domain " +
                                 std::to_string(domain) + " (" + retcode(d) +
                                 "; Cyclone's own message is above)");
      domain_.reset(d);
    }
    const dds_entity_t p =
        dds_create_participant(static_cast<dds_domainid_t>(domain), nullptr, nullptr);
    if (p < 0)
      throw std::runtime_error("fleet.dds: cannot join DDS domain " + std::to_string(domain) +
                               " (" + retcode(p) + ")");
    participant_.reset(p);

    // ROS 2's default profile: reliable, volatile, keep last (10 unless the config says).
    // XCDR1 only: ROS 2's Cyclone middleware writes the classic CDR of @final types. Readers
    // ignore samples from this participant: a bridge never hears itself.
    qos_.reset(dds_create_qos());
    dds_qset_reliability(qos_.get(), DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
    dds_qset_durability(qos_.get(), DDS_DURABILITY_VOLATILE);
    dds_qset_history(qos_.get(), DDS_HISTORY_KEEP_LAST, config_.history_depth);
    const dds_data_representation_id_t xcdr1[] = {DDS_DATA_REPRESENTATION_XCDR1};
    dds_qset_data_representation(qos_.get(), 1, xcdr1);
    dds_qset_ignorelocal(qos_.get(), DDS_IGNORELOCAL_PARTICIPANT);

    const std::string& ns = config_.topic_namespace;
    heard_w_ = writer(&argonaut_msgs_msg_dds__HeardMessage__desc, dds::topic_name(ns, "heard"));
    bearing_w_ = writer(&argonaut_msgs_msg_dds__Bearing__desc, dds::topic_name(ns, "bearing"));
    odom_w_ = writer(&nav_msgs_msg_dds__Odometry__desc, dds::topic_name(ns, "odom"));
    path_w_ = writer(&nav_msgs_msg_dds__Path__desc, dds::topic_name(ns, "path"));
    status_w_ = writer(&argonaut_msgs_msg_dds__Status__desc, dds::topic_name(ns, "status"));
    // cmd_vel: one direction only, as the config says (never both: argonaut would command
    // itself through a ROS 2 base's loop).
    if (config_.cmd_vel == CmdVelMode::publish)
      cmd_vel_w_ = writer(&geometry_msgs_msg_dds__Twist__desc, dds::topic_name(ns, "cmd_vel"));
    else if (config_.cmd_vel == CmdVelMode::subscribe)
      (void)reader(&geometry_msgs_msg_dds__Twist__desc, dds::topic_name(ns, "cmd_vel"),
                   Kind::twist);
    (void)reader(&geometry_msgs_msg_dds__PoseStamped__desc, dds::topic_name(ns, "goal_pose"),
                 Kind::goal);
    (void)reader(&argonaut_msgs_msg_dds__EStop__desc, dds::topic_name(ns, "estop"), Kind::estop);
    (void)reader(&argonaut_msgs_msg_dds__Say__desc, dds::topic_name(ns, "say"), Kind::say);
    for (std::size_t i = 0; i < config_.peers.size(); ++i)
      peer_r_.push_back(reader(&argonaut_msgs_msg_dds__Bearing__desc,
                               dds::topic_name(config_.peers[i], "bearing"), Kind::peer_bearing,
                               i));
  }

  dds_entity_t topic(const dds_topic_descriptor_t* desc, const std::string& name) {
    const dds_entity_t t =
        dds_create_topic(participant_.get(), desc, name.c_str(), qos_.get(), nullptr);
    if (t < 0)
      throw std::runtime_error("fleet.dds: cannot create topic " + name + " (" + retcode(t) + ")");
    return t;
  }
  dds_entity_t writer(const dds_topic_descriptor_t* desc, const std::string& name) {
    const dds_entity_t w =
        dds_create_writer(participant_.get(), topic(desc, name), qos_.get(), nullptr);
    if (w < 0)
      throw std::runtime_error("fleet.dds: cannot create a writer on " + name + " (" + retcode(w) +
                               ")");
    return w;
  }
  dds_entity_t reader(const dds_topic_descriptor_t* desc, const std::string& name, Kind kind,
                      std::size_t peer = 0) {
    args_.push_back(std::make_unique<ReaderArg>(ReaderArg{this, kind, peer}));
    const std::unique_ptr<dds_listener_t, ListenerDeleter> l(
        dds_create_listener(args_.back().get()));
    dds_lset_data_available(l.get(), &DdsBackend::on_data);
    const dds_entity_t r =
        dds_create_reader(participant_.get(), topic(desc, name), qos_.get(), l.get());
    if (r < 0)
      throw std::runtime_error("fleet.dds: cannot create a reader on " + name + " (" + retcode(r) +
                               ")");
    return r;
  }

  template <class Sample>
  void write(dds_entity_t w, const Sample* s, std::atomic<std::uint64_t>& count) {
    const dds_return_t rc = dds_write(w, s);
    if (rc != DDS_RETCODE_OK) throw std::runtime_error("fleet.dds: write failed: " + retcode(rc));
    count.fetch_add(1, std::memory_order_relaxed);
  }

  static void on_data(dds_entity_t reader, void* arg) {
    const auto* a = static_cast<const ReaderArg*>(arg);
    a->self->take_all(reader, *a);
  }

  void take_all(dds_entity_t reader, const ReaderArg& a) {
    constexpr int kBatch = 16;
    std::array<void*, kBatch> samples{};
    std::array<dds_sample_info_t, kBatch> infos{};
    for (;;) {
      samples.fill(nullptr);  // Cyclone lends its own buffers
      const dds_return_t n = dds_take(reader, samples.data(), infos.data(), kBatch, kBatch);
      if (n <= 0) return;
      for (int i = 0; i < n; ++i)
        if (infos[static_cast<std::size_t>(i)].valid_data)
          handle(a, samples[static_cast<std::size_t>(i)]);
      (void)dds_return_loan(reader, samples.data(), n);
      if (n < kBatch) return;
    }
  }

  void handle(const ReaderArg& a, const void* sample) {
    std::string why;
    std::optional<Command> cmd;
    switch (a.kind) {
      case Kind::peer_bearing: {
        const auto* b = static_cast<const argonaut_msgs_msg_dds__Bearing_*>(sample);
        latency_.add(dds::unix_now_ns() - dds::ros_time_ns(b->header.stamp));
        peer_received_[a.peer].fetch_add(1, std::memory_order_relaxed);
        return;
      }
      case Kind::twist:
        cmd = dds::from_twist(*static_cast<const geometry_msgs_msg_dds__Twist_*>(sample), why);
        if (cmd) rx_twist_.fetch_add(1, std::memory_order_relaxed);
        break;
      case Kind::goal:
        cmd = dds::from_goal(*static_cast<const geometry_msgs_msg_dds__PoseStamped_*>(sample),
                             frames_, why);
        if (cmd) rx_goal_.fetch_add(1, std::memory_order_relaxed);
        break;
      case Kind::estop:
        cmd = EStop{static_cast<const argonaut_msgs_msg_dds__EStop_*>(sample)->engage};
        rx_estop_.fetch_add(1, std::memory_order_relaxed);
        break;
      case Kind::say:
        cmd = dds::from_say(*static_cast<const argonaut_msgs_msg_dds__Say_*>(sample), why);
        if (cmd) rx_say_.fetch_add(1, std::memory_order_relaxed);
        break;
    }
    if (!cmd) {
      rejected_.fetch_add(1, std::memory_order_relaxed);
      const std::lock_guard lock(reject_mutex_);
      last_reject_ = why;
      return;
    }
    if (sink_) sink_(*cmd);
  }

  DdsConfig config_;
  CommandSink sink_;
  dds::Frames frames_;
  std::vector<geometry_msgs_msg_dds__PoseStamped_> path_storage_;  // the worker's only
  Qos qos_;
  std::atomic<std::uint64_t> heard_{0}, bearings_{0}, odoms_{0}, paths_{0}, statuses_{0},
      twists_{0}, not_sent_{0};
  std::atomic<std::uint64_t> rx_twist_{0}, rx_goal_{0}, rx_estop_{0}, rx_say_{0}, rejected_{0};
  std::unique_ptr<std::atomic<std::uint64_t>[]> peer_received_;
  LatencyHistogram latency_;
  mutable std::mutex reject_mutex_;
  std::string last_reject_;
  std::vector<std::unique_ptr<ReaderArg>> args_;
  dds_entity_t heard_w_ = 0, bearing_w_ = 0, odom_w_ = 0, path_w_ = 0, status_w_ = 0,
               cmd_vel_w_ = 0;
  std::vector<dds_entity_t> peer_r_;
  // Last: deleted first (the destructor does it explicitly too), so no listener runs on a
  // member that is gone.
  Entity domain_;
  Entity participant_;
};

}  // namespace

std::unique_ptr<Backend> make_dds_backend(const DdsConfig& c, const FleetConfig& fleet,
                                          CommandSink commands) {
  return std::make_unique<DdsBackend>(c, fleet, std::move(commands));
}

}  // namespace argonaut::fleet
