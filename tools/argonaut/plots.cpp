#include "plots.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace argonaut::tools::plots {
namespace {

using svg::Legend;
using svg::Pt;

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

struct Bounds {
  double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
  void grow(Pt p) {
    if (!std::isfinite(p.x) || !std::isfinite(p.y)) return;
    x0 = std::min(x0, p.x), x1 = std::max(x1, p.x), y0 = std::min(y0, p.y), y1 = std::max(y1, p.y);
  }
  [[nodiscard]] bool empty() const { return x1 < x0; }
};

// Style of the i-th trailing cart: the palette without the goals' red and the obstacles' grey.
svg::Style cart_style(std::size_t i) {
  std::size_t k = 0;
  for (std::size_t n = 0;; ++k) {
    const svg::Style st = svg::style(k);
    if (st.colour == "#d62728" || st.colour == "#555555") continue;
    if (n++ == i) return st;
  }
}

}  // namespace

// ---- phonemes

void write_phoneme_set(const std::string& path, const PhonemeSet& set) {
  // one column per letter (or preamble / sub-band); a fragment is a short bar at its tone's
  // frequency, fragments of a letter left to right in time order. Long sets wrap onto several
  // panels, each with its own frequency axis.
  std::size_t most_fragments = 1;
  bool any_band = false, any_sequence = false;
  std::vector<double> col_w;
  for (const auto& c : set.columns) any_band = any_band || c.band;
  for (const auto& c : set.columns) {
    if (c.band) {
      col_w.push_back(40);
    } else {
      any_sequence = true;
      most_fragments = std::max(most_fragments, c.tones_hz.size());
      col_w.push_back(
          std::max(26.0, (any_band ? 14.0 : 9.0) * static_cast<double>(c.tones_hz.size())));
    }
  }
  // a short set is widened to a readable plot
  double total_w = 0;
  for (double w : col_w) total_w += w;
  const double min_w = any_band ? 560 : 480;
  if (total_w > 0 && total_w < min_w)
    for (double& w : col_w) w *= min_w / total_w;
  const double max_panel_w = 900;
  std::vector<std::pair<std::size_t, std::size_t>> panels;  // [first, last) columns
  double panel_w = 360;
  {
    std::size_t first = 0;
    double w = 0;
    for (std::size_t i = 0; i < col_w.size(); ++i) {
      if (w + col_w[i] > max_panel_w && i > first) {
        panels.emplace_back(first, i);
        first = i, w = 0;
      }
      w += col_w[i];
      panel_w = std::max(panel_w, w);
    }
    panels.emplace_back(first, col_w.size());
  }
  const double left = 80, right = 30;
  svg::Document doc(left + panel_w + right);
  double top = doc.title(set.title);
  // legend above the plots, its entries side by side
  Legend legend;
  const bool letters = !any_band;
  if (letters) {
    for (std::size_t k = 0; k < most_fragments; ++k)
      legend.add(svg::style(k), "fragment " + std::to_string(k + 1), Legend::Kind::marker);
  } else if (any_sequence) {
    legend.add(svg::style(0), "preamble fragments, in time order", Legend::Kind::line_and_marker,
               1);
  }
  if (any_band)
    legend.add({"#1565c0", svg::Marker::square, ""}, "sub-band: the tones a fragment picks from",
               Legend::Kind::area, 1, "#dce8f7");
  const double legend_col_w = letters ? 100 : panel_w;
  const auto per_row = std::max<std::size_t>(1, static_cast<std::size_t>(panel_w / legend_col_w));
  const std::size_t rows = (legend.size() + per_row - 1) / per_row;
  legend.draw(doc, left, top, legend_col_w, rows);  // `rows` entries per column
  top += static_cast<double>(rows) * Legend::kRowPx + 14;
  const double plot_h = panels.size() > 1 ? 260 : 380, pad = std::max(set.tone_spacing_hz, 1e-6);
  for (const auto& [first, last] : panels) {
    double w = 0;
    for (std::size_t i = first; i < last; ++i) w += col_w[i];
    svg::Plot plot(doc, left, top, w, plot_h, {0, w, set.x_label},
                   {set.band_low_hz - pad, set.band_high_hz + pad, "tone frequency (Hz)"});
    std::vector<std::pair<double, std::string>> ticks;
    double x = 0;
    for (std::size_t i = first; i < last; ++i) {
      ticks.emplace_back(x + col_w[i] / 2, set.columns[i].label);
      x += col_w[i];
    }
    plot.axes(ticks);
    plot.begin_clip();
    x = 0;
    for (std::size_t i = first; i < last; ++i) {
      const auto& c = set.columns[i];
      const double x0 = plot.px(x) + 2, x1 = plot.px(x + col_w[i]) - 2;
      x += col_w[i];
      if (i % 2) doc.rect(x0 - 2, plot.top(), x1 - x0 + 4, plot_h, "#f4f4f4");
      if (c.tones_hz.empty()) continue;
      if (c.band) {
        const auto [lo, hi] = std::minmax_element(c.tones_hz.begin(), c.tones_hz.end());
        const double y_hi = plot.py(*hi + pad / 2), y_lo = plot.py(*lo - pad / 2);
        doc.rect(x0, y_hi, x1 - x0, y_lo - y_hi, "#dce8f7", "#1565c0");
        // its tones, when they are far enough apart to be told from each other; their number
        if ((y_lo - y_hi) / static_cast<double>(c.tones_hz.size()) >= 3)
          for (double f : c.tones_hz)
            doc.line({x0 + 2, plot.py(f)}, {x1 - 2, plot.py(f)}, "#1565c0", 1);
        const std::string n = std::to_string(c.tones_hz.size()) + " tones";
        if (svg::text_width_px(n, 9) < x1 - x0 + 8) {
          const bool below = y_lo + 12 < plot.bottom();
          doc.text((x0 + x1) / 2, below ? y_lo + 11 : y_hi - 3, n, "middle", 9, "fill='#1565c0'");
        }
        continue;
      }
      const double fw = (x1 - x0) / static_cast<double>(c.tones_hz.size());
      std::vector<Pt> centres;
      for (std::size_t k = 0; k < c.tones_hz.size(); ++k)
        centres.push_back({x0 + fw * (static_cast<double>(k) + 0.5), plot.py(c.tones_hz[k])});
      doc.polyline(centres, "#999999", 0.8);
      for (std::size_t k = 0; k < c.tones_hz.size(); ++k) {
        const svg::Style st = svg::style(letters ? k : 0);
        doc.rect(x0 + fw * static_cast<double>(k) + 0.5, centres[k].y - 1, fw - 1, 2, st.colour);
        doc.marker(centres[k], st, std::min(3.5, fw / 2.5));
      }
    }
    doc.end_group();
    top = plot.bottom() + 70;
  }
  doc.set_height(top - 20);
  doc.save(path);
}

// ---- locate

void write_bearing_tracks(const std::string& path,
                          const std::map<int, std::vector<BearingPoint>>& tracks, double duration_s,
                          const std::string& frame) {
  const double left = 70, plot_w = 720, plot_h = 360, legend_col_w = 150;
  const std::size_t rows_per_col = static_cast<std::size_t>(plot_h / Legend::kRowPx);
  Legend legend;
  std::size_t k = 0;
  for (const auto& [id, pts] : tracks)
    legend.add(svg::style(k++),
               "track " + std::to_string(id) + ": " + std::to_string(pts.size()) + " hops",
               Legend::Kind::marker);
  const double legend_w =
      static_cast<double>(std::max<std::size_t>(1, legend.columns(rows_per_col))) * legend_col_w;
  svg::Document doc(left + plot_w + 25 + legend_w + 10);
  const double top = doc.title("Bearing tracks: azimuth over time (" + frame +
                               " frame); mark size grows with confidence") +
                     12;
  svg::Plot plot(doc, left, top, plot_w, plot_h, {0, std::max(duration_s, 1e-3), "time (s)"},
                 {-180, 180, "azimuth (deg, counter-clockwise from forward)"});
  plot.axes({}, {-180, -135, -90, -45, 0, 45, 90, 135, 180});
  plot.begin_clip();
  k = 0;
  for (const auto& [id, pts] : tracks) {
    const svg::Style st = svg::style(k++);
    for (const BearingPoint& p : pts)
      doc.marker(plot.at(p.t_s, p.azimuth_deg), st, 1.5 + 2.5 * std::clamp(p.confidence, 0.0, 1.0));
    if (pts.empty()) continue;
    // the track's number beside its last point, inside the plot
    const Pt end = plot.at(pts.back().t_s, pts.back().azimuth_deg);
    const bool near_right = end.x > plot.right() - 40;
    doc.text(end.x + (near_right ? -6 : 6), end.y - 5, std::to_string(id),
             near_right ? "end" : "start", 10, "fill='" + svg::escape(st.colour) + "'");
  }
  doc.end_group();
  if (legend.size() == 0)
    doc.text(plot.left() + plot_w / 2, plot.top() + plot_h / 2, "no bearings tracked", "middle");
  legend.draw(doc, plot.right() + 25, top, legend_col_w, rows_per_col);
  doc.set_height(plot.bottom() + 50);
  doc.save(path);
}

// ---- plan

void write_plan(const std::string& path, const PlanPlot& p) {
  const double panel = 420, left = 70, gap = 110;
  svg::Document doc(left + panel + gap + panel + 30);
  const double top =
      doc.title("Planned path: " + fmt("%.2f s, ", p.duration_s) + fmt("%.2f m", p.length_m)) + 24;
  // left: the path on the floor, one metre as long in x and y
  Bounds b;
  for (Pt q : p.path_m) b.grow(q);
  for (Pt q : p.goals_m) b.grow(q);
  for (const auto& poly : p.obstacles_m)
    for (Pt q : poly) b.grow(q);
  for (const auto& c : p.carts_m)
    for (Pt q : c) b.grow(q);
  if (b.empty()) b.grow({0, 0});
  const double m = 0.08 * std::max({b.x1 - b.x0, b.y1 - b.y0, 0.1});
  svg::Plot map(doc, left, top, panel, panel, {b.x0 - m, b.x1 + m, "x (m)"},
                {b.y0 - m, b.y1 + m, "y (m)"});
  map.equal_aspect();
  map.caption("Path on the floor (the reachable region is cut at the frame)");
  map.axes();
  Legend lm;
  const svg::Style path_st{"#000000", svg::Marker::circle, ""};
  const svg::Style goal_st{"#d62728", svg::Marker::circle, ""};
  const svg::Style region_st{"#8888aa", svg::Marker::square, ""};
  const svg::Style obstacle_st{"#555555", svg::Marker::square, ""};
  map.begin_clip();
  for (const auto& reg : p.regions_m) {
    std::vector<Pt> px;
    for (Pt q : reg) px.push_back(map.at(q.x, q.y));
    doc.polygon(px, "#dde8ff", region_st.colour, "fill-opacity='0.8'");
  }
  for (const auto& poly : p.obstacles_m) {
    std::vector<Pt> px;
    for (Pt q : poly) px.push_back(map.at(q.x, q.y));
    if (poly.size() == 2)
      doc.polyline(px, obstacle_st.colour, 3);
    else
      doc.polygon(px, "#bbbbbb", obstacle_st.colour);
  }
  std::vector<Pt> path_px;
  for (Pt q : p.path_m) path_px.push_back(map.at(q.x, q.y));
  doc.polyline(path_px, path_st.colour, 2);
  // the carts over the path (they follow it closely)
  for (std::size_t i = 0; i < p.carts_m.size(); ++i) {
    std::vector<Pt> px;
    for (Pt q : p.carts_m[i]) px.push_back(map.at(q.x, q.y));
    const svg::Style st = cart_style(i);
    doc.polyline(px, st.colour, 1.2, st.dash);
  }
  for (std::size_t i = 0; i < p.goals_m.size(); ++i) {
    const Pt g = map.at(p.goals_m[i].x, p.goals_m[i].y);
    doc.marker(g, goal_st, 4);
    doc.text(g.x + 6, g.y - 6, std::to_string(i + 1), "start", 11, "fill='#d62728'");
  }
  doc.end_group();
  lm.add(path_st, "planned path (robot's axle midpoint)", Legend::Kind::line, 2);
  lm.add(goal_st, "goals, numbered in order", Legend::Kind::marker);
  if (!p.regions_m.empty())
    lm.add(region_st,
           "reachable region (8) for goal 1's heading " + fmt("%.2f rad", p.region_heading_rad) +
               " at " + fmt("%.2f m/s", p.region_speed_m_s) + " from start",
           Legend::Kind::area, 1, "#dde8ff");
  if (!p.obstacles_m.empty()) lm.add(obstacle_st, "obstacles", Legend::Kind::area, 1, "#bbbbbb");
  Legend lc;  // the carts, in columns (a train may be long)
  for (std::size_t i = 0; i < p.carts_m.size(); ++i)
    lc.add(cart_style(i), "cart " + std::to_string(i + 2), Legend::Kind::line, 1.2);
  // right: wheel speeds over time
  double w_lo = 0, w_hi = p.wheel_limit_rad_s;
  for (double w : p.left_rad_s) w_lo = std::min(w_lo, w), w_hi = std::max(w_hi, w);
  for (double w : p.right_rad_s) w_lo = std::min(w_lo, w), w_hi = std::max(w_hi, w);
  const double wm = 0.05 * std::max(w_hi - w_lo, 1e-6);
  svg::Plot speeds(doc, left + panel + gap, top, panel, panel,
                   {0, std::max(p.duration_s, 1e-3), "time (s)"},
                   {w_lo - wm, w_hi + wm, "wheel speed (rad/s)"});
  speeds.caption("Wheel speeds over time");
  speeds.axes();
  const svg::Style lw{"#1f77b4", svg::Marker::circle, ""},
      rw{"#d62728", svg::Marker::square, "6,3"}, lim{"#777777", svg::Marker::circle, "2,3"};
  speeds.begin_clip();
  for (double s : {p.wheel_limit_rad_s, -p.wheel_limit_rad_s})
    if (s > w_lo - wm && s < w_hi + wm && s != 0)
      doc.line(speeds.at(0, s), speeds.at(std::max(p.duration_s, 1e-3), s), lim.colour, 1.2,
               lim.dash);
  for (int side = 0; side < 2; ++side) {
    const auto& ws = side ? p.right_rad_s : p.left_rad_s;
    std::vector<Pt> px;
    for (std::size_t i = 0; i < ws.size() && i < p.t_s.size(); ++i)
      px.push_back(speeds.at(p.t_s[i], ws[i]));
    doc.polyline(px, side ? rw.colour : lw.colour, 1.8, side ? rw.dash : lw.dash);
  }
  doc.end_group();
  Legend ls;
  ls.add(lw, "left wheel", Legend::Kind::line, 1.8);
  ls.add(rw, "right wheel", Legend::Kind::line, 1.8);
  if (p.wheel_limit_rad_s > 0)
    ls.add(lim, "wheel-speed limit " + fmt("±%.3g rad/s", p.wheel_limit_rad_s), Legend::Kind::line,
           1.2);
  const double ly = map.bottom() + 48;
  double y1 = lm.draw(doc, map.left(), ly, panel + gap, lm.size());
  if (lc.size() > 0) {
    doc.text(map.left(), y1 + 10, "the train's carts behind the robot:", "start", 11);
    y1 = lc.draw(doc, map.left(), y1 + 14, 100, (lc.size() + 4) / 5);
  }
  const double y2 = ls.draw(doc, speeds.left(), ly, panel, ls.size());
  doc.set_height(std::max(y1, y2) + 10);
  doc.save(path);
}

}  // namespace argonaut::tools::plots
