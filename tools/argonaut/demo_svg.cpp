// write_demo_svg (demo_world.hpp): the conversation's room seen from above, drawn with svg.hpp.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "demo_world.hpp"
#include "svg.hpp"

namespace argonaut::tools {

void write_demo_svg(const std::string& path, const DemoConfig& c, const DemoResult& r) {
  using svg::Legend;
  using svg::Marker;
  const double px_per_m = 90, left = 60, legend_w = 360;
  const double plot_w = c.room_x_m * px_per_m, plot_h = c.room_y_m * px_per_m;
  svg::Document doc(left + plot_w + 25 + legend_w);
  char head[200];
  std::snprintf(head, sizeof head, "argonaut demo: the %g x %g m room (RT60 %g s, SNR %g dB), %s",
                c.room_x_m, c.room_y_m, c.rt60_s, c.snr_db,
                r.ok ? "every stage ok" : "a stage FAILED");
  const double top = doc.title(head) + 10;
  svg::Plot room(doc, left, top, plot_w, plot_h, {0, c.room_x_m, "x (m)"},
                 {0, c.room_y_m, "y (m)"});
  std::vector<double> y_ticks;
  for (double y = 0; y <= c.room_y_m + 1e-9; y += 1) y_ticks.push_back(y);
  std::vector<std::pair<double, std::string>> x_ticks;
  for (double x = 0; x <= c.room_x_m + 1e-9; x += 1) x_ticks.emplace_back(x, svg::tick_label(x, 1));
  room.axes(x_ticks, y_ticks);
  const svg::Style ray{"#ff7f0e", Marker::circle, "6,4"}, stop{"#d62728", Marker::circle, "3,3"},
      seek{"#1f77b4", Marker::circle, ""}, home{"#9467bd", Marker::circle, ""},
      a_st{"#d62728", Marker::circle, ""}, b0{"#9ecae1", Marker::circle, ""},
      b1{"#1f77b4", Marker::circle, ""}, est{"#2ca02c", Marker::cross, ""},
      cart{"#2ca02c", Marker::square, "4,2"}, grid{"#e6e6e6", Marker::circle, ""};
  room.begin_clip();
  // the metre grid (axes() draws the y lines; the x lines here, as x ticks are given)
  for (double x = 1; x < c.room_x_m; x += 1)
    doc.line(room.at(x, 0), room.at(x, c.room_y_m), grid.colour, 1);
  for (const BearingLog& b : r.bearings) {
    const double ang = b.pose.theta_rad + b.azimuth_robot_deg * std::numbers::pi / 180;
    const double len = std::hypot(c.a.x_m - b.pose.x_m, c.a.y_m - b.pose.y_m) + 0.5;
    char op[32];
    std::snprintf(op, sizeof op, "stroke-opacity='%.2f'",
                  0.3 + 0.6 * std::clamp(b.confidence, 0.0, 1.0));
    doc.line(room.at(b.pose.x_m, b.pose.y_m),
             room.at(b.pose.x_m + len * std::cos(ang), b.pose.y_m + len * std::sin(ang)),
             ray.colour, 1, ray.dash, op);
  }
  doc.circle(room.at(c.a.x_m, c.a.y_m), c.stop_distance_m * px_per_m, "none", stop.colour,
             "stroke-dasharray='3,3'");
  auto polyline = [&](std::size_t from, std::size_t to, const svg::Style& st, double w) {
    if (r.tracks.size() < 2) return;
    const auto& tr = r.tracks[1];
    std::vector<svg::Pt> px;
    to = std::min(to, tr.size());
    for (std::size_t i = from; i < to; i += 5)
      px.push_back(room.at(tr[i].truth.x_m, tr[i].truth.y_m));
    if (to > from) px.push_back(room.at(tr[to - 1].truth.x_m, tr[to - 1].truth.y_m));
    if (px.size() > 1) doc.polyline(px, st.colour, w, st.dash);
  };
  const bool went_home = !r.carts.empty();
  const std::size_t split =
      went_home ? r.home_start_sample + 1 : (r.tracks.size() > 1 ? r.tracks[1].size() : 0);
  polyline(0, split, seek, 2.5);
  if (went_home) polyline(r.home_start_sample, r.tracks[1].size(), home, 2.5);
  // the carts' tracks (every follower's axle midpoint), and the train where it ended
  const std::size_t n_carts = went_home ? r.carts.front().size() : 0;
  for (std::size_t k = 1; k < n_carts; ++k) {
    std::vector<svg::Pt> px;
    for (std::size_t i = 0; i < r.carts.size(); i += 5)
      px.push_back(room.at(r.carts[i][k].x_m, r.carts[i][k].y_m));
    px.push_back(room.at(r.carts.back()[k].x_m, r.carts.back()[k].y_m));
    doc.polyline(px, cart.colour, 1.2, cart.dash);
  }
  if (went_home) {
    const auto& last = r.carts.back();
    for (std::size_t k = 1; k < last.size(); ++k) {
      doc.line(room.at(last[k - 1].x_m, last[k - 1].y_m), room.at(last[k].x_m, last[k].y_m),
               "#555555", 1.5);
      doc.marker(room.at(last[k].x_m, last[k].y_m), cart, 5);
    }
  }
  auto robot = [&](const motion::Pose& p, const svg::Style& st, bool heading) {
    const svg::Pt at = room.at(p.x_m, p.y_m);
    doc.circle(at, 0.18 * px_per_m, st.colour, "#333333", "fill-opacity='0.8'");
    if (heading)
      doc.line(at,
               room.at(p.x_m + 0.3 * std::cos(p.theta_rad), p.y_m + 0.3 * std::sin(p.theta_rad)),
               "#000000", 2);
  };
  robot(c.a, a_st, false);
  doc.text(room.px(c.a.x_m) + 20, room.py(c.a.y_m) - 12, "A", "start", 14);
  robot(c.b, b0, true);
  doc.text(room.px(c.b.x_m) + 20, room.py(c.b.y_m) - 12, "B", "start", 14);
  if (r.tracks.size() > 1 && !r.tracks[1].empty()) {
    if (split > 0 && went_home) robot(r.tracks[1][r.home_start_sample].truth, b1, true);
    robot(r.tracks[1].back().truth, b1, true);
  }
  if (r.estimate_x_m && r.estimate_y_m)
    doc.marker(room.at(*r.estimate_x_m, *r.estimate_y_m), est, 6);
  doc.end_group();
  Legend lg;
  lg.add(a_st, "A (speaker and array; it stays put)", Legend::Kind::marker);
  lg.add(b0, "B at its start (black bar: heading)", Legend::Kind::marker);
  lg.add(b1, "B where it stopped beside A, and at the end", Legend::Kind::marker);
  lg.add(seek, "B's path to A (sound seeking, true pose)", Legend::Kind::line, 2.5);
  if (went_home) {
    lg.add(home, "B's path home, towing the carts", Legend::Kind::line, 2.5);
    lg.add(cart, "the carts' tracks; squares: the carts at the end", Legend::Kind::line, 1.2);
  }
  lg.add(ray, "bearings of A that B heard (darker: surer)", Legend::Kind::line, 1);
  char stop_label[80];
  std::snprintf(stop_label, sizeof stop_label, "stop distance %.2f m around A", c.stop_distance_m);
  lg.add(stop, stop_label, Legend::Kind::line, 1);
  if (r.estimate_x_m) lg.add(est, "where B estimated A", Legend::Kind::marker);
  lg.draw(doc, room.right() + 25, top, legend_w, lg.size());
  doc.set_height(std::max(room.bottom() + 50, top + lg.height(lg.size()) + 10));
  doc.save(path);
}

}  // namespace argonaut::tools
