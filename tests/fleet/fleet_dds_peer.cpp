// A Cyclone DDS peer for the DDS bridge's process test (fleet_dds_test.sh): what a ROS 2 node
// would be, built on the same IDL. It prints every sample it receives on the topics of the
// namespaces given with --listen as one JSON line, and with --commands NS it sends one of each
// command to that namespace (cmd_vel, a goal in "odom", a goal in "map" that the bridge must
// refuse, an e-stop, a text to say) once the bridge's goal reader has matched.
//   fleet_dds_peer --config FILE --domain N --seconds S [--listen NS]... [--commands NS]...
#include <dds/dds.h>
#include <dds/ddsi/ddsi_serdata.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "dds_convert.hpp"

namespace {

using json = nlohmann::json;
namespace dds = argonaut::fleet::dds;
using Clock = std::chrono::steady_clock;

json header(const std_msgs_msg_dds__Header_& h) {
  return {{"frame_id", h.frame_id ? h.frame_id : ""}, {"stamp_ns", dds::ros_time_ns(h.stamp)}};
}
json pose(const geometry_msgs_msg_dds__Pose_& p) {
  return {{"x", p.position.x},     {"y", p.position.y},     {"z", p.position.z},
          {"qx", p.orientation.x}, {"qy", p.orientation.y}, {"qz", p.orientation.z},
          {"qw", p.orientation.w}};
}
json diagonal(const double* c) {
  json d = json::array();
  for (int i = 0; i < 6; ++i) d.push_back(c[i * 7]);
  return d;
}

json to_json(const std::string& name, const void* s) {
  if (name == "odom") {
    const auto* o = static_cast<const nav_msgs_msg_dds__Odometry_*>(s);
    return {{"header", header(o->header)},
            {"child_frame_id", o->child_frame_id},
            {"pose", pose(o->pose.pose)},
            {"pose_covariance_diagonal", diagonal(o->pose.covariance)},
            {"twist_covariance_diagonal", diagonal(o->twist.covariance)},
            {"linear_x", o->twist.twist.linear.x},
            {"angular_z", o->twist.twist.angular.z}};
  }
  if (name == "path") {
    const auto* p = static_cast<const nav_msgs_msg_dds__Path_*>(s);
    json poses = json::array();
    for (std::uint32_t i = 0; i < p->poses._length; ++i) {
      json q = pose(p->poses._buffer[i].pose);
      q["frame_id"] = p->poses._buffer[i].header.frame_id;
      poses.push_back(q);
    }
    return {{"header", header(p->header)}, {"poses", poses}};
  }
  if (name == "bearing") {
    const auto* b = static_cast<const argonaut_msgs_msg_dds__Bearing_*>(s);
    return {{"header", header(b->header)},
            {"robot", b->robot},
            {"azimuth_rad", b->azimuth_rad},
            {"confidence", b->confidence},
            {"track", b->track}};
  }
  if (name == "heard") {
    const auto* m = static_cast<const argonaut_msgs_msg_dds__HeardMessage_*>(s);
    return {{"header", header(m->header)},
            {"robot", m->robot},
            {"from_address", m->from_address},
            {"to_address", m->to_address},
            {"text", m->text},
            {"ok", m->ok},
            {"for_us", m->for_us},
            {"snr_db", m->snr_db},
            {"start_s", m->start_s},
            {"end_s", m->end_s}};
  }
  if (name == "status") {
    const auto* m = static_cast<const argonaut_msgs_msg_dds__Status_*>(s);
    return {{"header", header(m->header)}, {"robot", m->robot},     {"phase", m->phase},
            {"reason", m->reason},         {"stopped", m->stopped}, {"estop", m->estop}};
  }
  const auto* t = static_cast<const geometry_msgs_msg_dds__Twist_*>(s);  // cmd_vel
  return {{"linear_x", t->linear.x}, {"angular_z", t->angular.z}};
}

struct Reader {
  dds_entity_t reader;
  std::string topic, name;
};

[[noreturn]] void die(const std::string& why) {
  std::fprintf(stderr, "fleet_dds_peer: %s\n", why.c_str());
  std::exit(1);
}
dds_entity_t check(dds_entity_t e, const std::string& what) {
  if (e < 0) die(what + ": " + dds_strretcode(-e));
  return e;
}

}  // namespace

int main(int argc, char** argv) {
  std::string config;
  int domain = -1;
  double seconds = 5;
  std::vector<std::string> listen, commands;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string k = argv[i], v = argv[i + 1];
    if (k == "--config")
      config = v;
    else if (k == "--domain")
      domain = std::atoi(v.c_str());
    else if (k == "--seconds")
      seconds = std::atof(v.c_str());
    else if (k == "--listen")
      listen.push_back(v == "-" ? "" : v);
    else if (k == "--commands")
      commands.push_back(v == "-" ? "" : v);
    else
      die("unknown option " + k);
  }
  if (config.empty() || domain < 0) die("--config and --domain are required");
  const dds_entity_t d =
      check(dds_create_domain(static_cast<dds_domainid_t>(domain), config.c_str()), "domain");
  const dds_entity_t p = check(
      dds_create_participant(static_cast<dds_domainid_t>(domain), nullptr, nullptr), "participant");
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
  dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 100);
  const dds_data_representation_id_t xcdr1[] = {DDS_DATA_REPRESENTATION_XCDR1};
  dds_qset_data_representation(q, 1, xcdr1);
  dds_qset_ignorelocal(q, DDS_IGNORELOCAL_PARTICIPANT);  // its own commands are not the bridge's
  auto topic = [&](const dds_topic_descriptor_t* desc, const std::string& name) {
    return check(dds_create_topic(p, desc, name.c_str(), q, nullptr), "topic " + name);
  };
  std::vector<Reader> readers;
  const std::pair<const char*, const dds_topic_descriptor_t*> kinds[] = {
      {"odom", &nav_msgs_msg_dds__Odometry__desc},
      {"path", &nav_msgs_msg_dds__Path__desc},
      {"bearing", &argonaut_msgs_msg_dds__Bearing__desc},
      {"heard", &argonaut_msgs_msg_dds__HeardMessage__desc},
      {"status", &argonaut_msgs_msg_dds__Status__desc},
      {"cmd_vel", &geometry_msgs_msg_dds__Twist__desc}};
  for (const std::string& ns : listen)
    for (const auto& [name, desc] : kinds) {
      const std::string t = dds::topic_name(ns, name);
      readers.push_back(
          {check(dds_create_reader(p, topic(desc, t), q, nullptr), "reader " + t), t, name});
    }
  std::vector<std::pair<dds_entity_t, std::string>> raw;
  for (const std::string& ns : listen) {
    const std::string t = dds::topic_name(ns, "bearing");
    raw.emplace_back(
        check(dds_create_reader(p, topic(&argonaut_msgs_msg_dds__Bearing__desc, t), q, nullptr),
              "raw reader " + t),
        t);
  }
  struct Writers {
    dds_entity_t twist, goal, estop, say;
    bool sent = false;
    Clock::time_point matched{};  ///< when goal, estop and say had matched
  };
  std::vector<Writers> writers;
  for (const std::string& ns : commands) {
    auto w = [&](const dds_topic_descriptor_t* desc, const char* name) {
      const std::string t = dds::topic_name(ns, name);
      return check(dds_create_writer(p, topic(desc, t), q, nullptr), "writer " + t);
    };
    writers.push_back({w(&geometry_msgs_msg_dds__Twist__desc, "cmd_vel"),
                       w(&geometry_msgs_msg_dds__PoseStamped__desc, "goal_pose"),
                       w(&argonaut_msgs_msg_dds__EStop__desc, "estop"),
                       w(&argonaut_msgs_msg_dds__Say__desc, "say")});
  }
  const auto end = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                      std::chrono::duration<double>(seconds));
  while (Clock::now() < end) {
    for (Writers& w : writers) {
      auto matched = [](dds_entity_t wr) {
        dds_publication_matched_status_t st{};
        return dds_get_publication_matched_status(wr, &st) == DDS_RETCODE_OK &&
               st.current_count > 0;
      };
      if (w.sent || !matched(w.goal) || !matched(w.estop) || !matched(w.say)) continue;
      // cmd_vel has a reader only in "subscribe" mode: wait for it at most 1 s more.
      if (w.matched == Clock::time_point{}) w.matched = Clock::now();
      if (!matched(w.twist) && Clock::now() - w.matched < std::chrono::seconds(1)) continue;
      const auto twist = dds::to_twist(0.25, -0.5);
      (void)dds_write(w.twist, &twist);
      std::string odom = "odom", map = "map";
      geometry_msgs_msg_dds__PoseStamped_ g{};
      g.header.frame_id = map.data();
      g.pose = dds::pose(9, 9, 0);
      (void)dds_write(w.goal, &g);  // refused: another frame
      g.header.frame_id = odom.data();
      g.pose = dds::pose(1.5, -2.0, 0.75);
      (void)dds_write(w.goal, &g);
      argonaut_msgs_msg_dds__EStop_ e{true};
      (void)dds_write(w.estop, &e);
      std::string text = "hello fleet";
      argonaut_msgs_msg_dds__Say_ s{3, text.data()};
      (void)dds_write(w.say, &s);
      w.sent = true;
      std::printf("%s\n", json{{"sent", "commands"}}.dump().c_str());
    }
    for (const auto& [reader, name] : raw) {
      ddsi_serdata* sd[8] = {};
      dds_sample_info_t infos[8];
      const dds_return_t n = dds_takecdr(reader, sd, 8, infos, DDS_ANY_STATE);
      for (int i = 0; i < n; ++i) {
        if (!infos[i].valid_data) {  // a writer that went away: no sample
          ddsi_serdata_unref(sd[i]);
          continue;
        }
        std::vector<unsigned char> bytes(ddsi_serdata_size(sd[i]));
        ddsi_serdata_to_ser(sd[i], 0, bytes.size(), bytes.data());
        ddsi_serdata_unref(sd[i]);
        std::string hex;
        for (const unsigned char b : bytes) {
          static const char* kDigits = "0123456789abcdef";
          hex += kDigits[b >> 4];
          hex += kDigits[b & 15];
        }
        std::printf("%s\n", json{{"topic", name}, {"type", "cdr"}, {"hex", hex}}.dump().c_str());
      }
    }
    for (const Reader& r : readers) {
      void* samples[8] = {};
      dds_sample_info_t infos[8];
      const dds_return_t n = dds_take(r.reader, samples, infos, 8, 8);
      for (int i = 0; i < n; ++i)
        if (infos[i].valid_data) {
          json j = to_json(r.name, samples[i]);
          j["topic"] = r.topic;
          j["type"] = r.name;
          std::printf("%s\n", j.dump().c_str());
        }
      if (n > 0) (void)dds_return_loan(r.reader, samples, n);
    }
    std::fflush(stdout);
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  for (const Writers& w : writers) (void)dds_wait_for_acks(w.say, DDS_SECS(2));
  dds_delete_qos(q);
  (void)dds_delete(d);
  return 0;
}
