// write_world_svg (seek_world.hpp): the room seen from above, drawn with svg.hpp.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "seek_world.hpp"
#include "svg.hpp"

namespace argonaut::tools {

void write_world_svg(const std::string& path, const WorldConfig& c, const WorldResult& r) {
  using svg::Legend;
  using svg::Marker;
  const double px_per_m = 90, left = 60, legend_w = 300;
  const double plot_w = c.room_x_m * px_per_m, plot_h = c.room_y_m * px_per_m;
  svg::Document doc(left + plot_w + 25 + legend_w);
  char head[200];
  std::snprintf(head, sizeof head,
                "Sound seeking in the %g x %g m room (RT60 %g s): B %s after %.1f s", c.room_x_m,
                c.room_y_m, c.rt60_s, r.arrived ? "arrived" : "did not arrive", r.time_s);
  const double top = doc.title(head) + 10;
  svg::Plot room(doc, left, top, plot_w, plot_h, {0, c.room_x_m, "x (m)"},
                 {0, c.room_y_m, "y (m)"});
  room.axes();
  const svg::Style ray{"#ff7f0e", Marker::circle, "6,4"}, stop{"#d62728", Marker::circle, "3,3"},
      truth{"#1f77b4", Marker::circle, ""}, odo{"#1f77b4", Marker::circle, "2,3"},
      a_st{"#d62728", Marker::circle, ""}, b0{"#9ecae1", Marker::circle, ""},
      b1{"#1f77b4", Marker::circle, ""}, est{"#2ca02c", Marker::cross, ""};
  room.begin_clip();
  for (const BearingRecord& b : r.bearing_log) {
    const double ang = b.pose.theta_rad + b.azimuth_robot_deg * std::numbers::pi / 180;
    const double len = std::hypot(c.caller_x_m - b.pose.x_m, c.caller_y_m - b.pose.y_m) + 0.5;
    char op[32];
    std::snprintf(op, sizeof op, "stroke-opacity='%.2f'",
                  0.3 + 0.6 * std::clamp(b.confidence, 0.0, 1.0));
    doc.line(room.at(b.pose.x_m, b.pose.y_m),
             room.at(b.pose.x_m + len * std::cos(ang), b.pose.y_m + len * std::sin(ang)),
             ray.colour, 1, ray.dash, op);
  }
  doc.circle(room.at(c.caller_x_m, c.caller_y_m), c.stop_distance_m * px_per_m, "none", stop.colour,
             "stroke-dasharray='3,3'");
  std::vector<svg::Pt> t_px, o_px;
  for (std::size_t i = 0; i < r.path.size(); i += 5) {
    t_px.push_back(room.at(r.path[i].truth.x_m, r.path[i].truth.y_m));
    o_px.push_back(room.at(r.path[i].odometry.x_m, r.path[i].odometry.y_m));
  }
  if (!r.path.empty()) {
    t_px.push_back(room.at(r.path.back().truth.x_m, r.path.back().truth.y_m));
    o_px.push_back(room.at(r.path.back().odometry.x_m, r.path.back().odometry.y_m));
  }
  doc.polyline(t_px, truth.colour, 2.5);
  doc.polyline(o_px, odo.colour, 1, odo.dash);
  auto robot = [&](const motion::Pose& p, const svg::Style& st, bool heading) {
    const svg::Pt at = room.at(p.x_m, p.y_m);
    doc.circle(at, 0.18 * px_per_m, st.colour, "#333333", "fill-opacity='0.8'");
    if (heading)
      doc.line(at,
               room.at(p.x_m + 0.3 * std::cos(p.theta_rad), p.y_m + 0.3 * std::sin(p.theta_rad)),
               "#000000", 2);
  };
  robot({c.caller_x_m, c.caller_y_m, 0}, a_st, false);
  robot(c.start, b0, true);
  if (!r.path.empty()) robot(r.path.back().truth, b1, true);
  if (r.estimate_x_m && r.estimate_y_m)
    doc.marker(room.at(*r.estimate_x_m, *r.estimate_y_m), est, 6);
  doc.end_group();
  Legend lg;
  lg.add(a_st, "A, the caller (its speaker)", Legend::Kind::marker);
  lg.add(b0, "B at the start (black bar: heading)", Legend::Kind::marker);
  if (!r.path.empty())
    lg.add(b1, r.arrived ? "B where it stopped" : "B at the end of the run", Legend::Kind::marker);
  lg.add(truth, "B's path (true)", Legend::Kind::line, 2.5);
  lg.add(odo, "B's path (its odometry)", Legend::Kind::line, 1);
  lg.add(ray, "bearing B heard (darker: more confident)", Legend::Kind::line, 1);
  char stop_label[80];
  std::snprintf(stop_label, sizeof stop_label, "stop distance %.2f m around A", c.stop_distance_m);
  lg.add(stop, stop_label, Legend::Kind::line, 1);
  if (r.estimate_x_m) lg.add(est, "where B estimated A", Legend::Kind::marker);
  lg.draw(doc, room.right() + 25, top, legend_w, lg.size());
  doc.set_height(std::max(room.bottom() + 50, top + lg.height(lg.size()) + 10));
  doc.save(path);
}

}  // namespace argonaut::tools
