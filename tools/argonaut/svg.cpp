#include "svg.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <stdexcept>

namespace argonaut::tools::svg {
namespace {

// Pixel coordinates to two decimals: enough for any screen, keeps files small.
std::string num(double v) {
  if (!std::isfinite(v)) v = 0;  // never write nan/inf into an attribute
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f", v);
  std::string s = buf;
  while (!s.empty() && s.back() == '0') s.pop_back();
  if (!s.empty() && s.back() == '.') s.pop_back();
  if (s == "-0") s = "0";
  return s;
}

std::string points_attr(const std::vector<Pt>& pts) {
  std::string s;
  for (const Pt& p : pts) {
    if (!s.empty()) s += ' ';
    s += num(p.x) + ',' + num(p.y);
  }
  return s;
}

std::string dash_attr(std::string_view dash) {
  return dash.empty() ? "" : " stroke-dasharray='" + escape(dash) + "'";
}

std::string with_extra(std::string_view extra) {
  return extra.empty() ? "" : " " + std::string(extra);
}

std::size_t code_points(std::string_view s) {
  std::size_t n = 0;
  for (unsigned char c : s) n += (c & 0xC0) != 0x80;
  return n;
}

// Colour-blind-friendly-ish 10-colour palette (Tableau 10), dark enough on white.
constexpr std::array<const char*, 10> kColours = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e",
                                                  "#9467bd", "#8c564b", "#e377c2", "#555555",
                                                  "#bcbd22", "#17becf"};
constexpr std::array<Marker, 6> kMarkers = {Marker::circle,  Marker::square, Marker::triangle,
                                            Marker::diamond, Marker::cross,  Marker::plus};
constexpr std::array<const char*, 4> kDashes = {"", "6,3", "2,2", "8,3,2,3"};

}  // namespace

namespace {
// Length of the well-formed UTF-8 sequence at s[i], 0 if it is not one.
std::size_t utf8_length(std::string_view s, std::size_t i) {
  const auto b = [&](std::size_t k) { return static_cast<unsigned char>(s[k]); };
  const unsigned char c = b(i);
  std::size_t n = c < 0x80 ? 1 : (c >> 5) == 6 ? 2 : (c >> 4) == 14 ? 3 : (c >> 3) == 30 ? 4 : 0;
  if (n == 0 || i + n > s.size() || (n == 2 && c < 0xC2)) return 0;
  for (std::size_t k = 1; k < n; ++k)
    if ((b(i + k) & 0xC0) != 0x80) return 0;
  if (n == 3 && ((c == 0xE0 && b(i + 1) < 0xA0) || (c == 0xED && b(i + 1) >= 0xA0))) return 0;
  if (n == 4 && ((c == 0xF0 && b(i + 1) < 0x90) || c > 0xF4 || (c == 0xF4 && b(i + 1) >= 0x90)))
    return 0;
  return n;
}
}  // namespace

std::string escape(std::string_view s) {
  std::string out;
  out.reserve(s.size());
  for (std::size_t i = 0; i < s.size(); ++i) {
    const char c = s[i];
    const std::size_t n = utf8_length(s, i);
    if (n == 0) {  // not UTF-8: an XML parser would reject the file
      out += '?';
      continue;
    }
    if (n > 1) {
      out.append(s.substr(i, n));
      i += n - 1;
      continue;
    }
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&apos;";
        break;
      default:
        // control characters other than tab/newline are not allowed in XML 1.0 at all
        if (static_cast<unsigned char>(c) < 0x20 && c != '\t' && c != '\n' && c != '\r')
          out += '?';
        else
          out += c;
    }
  }
  return out;
}

std::vector<double> nice_ticks(double lo, double hi, int target) {
  if (!std::isfinite(lo) || !std::isfinite(hi)) return {0, 1};
  if (hi < lo) std::swap(lo, hi);
  if (hi - lo <= 1e-12 * std::max(1.0, std::abs(hi))) return {lo, hi};
  const double raw = (hi - lo) / std::max(1, target);
  const double p10 = std::pow(10.0, std::floor(std::log10(raw)));
  // the round step nearest the raw one (Heckbert's "nice numbers")
  const double f = raw / p10;
  const double step = p10 * (f < 1.5 ? 1 : f < 3 ? 2 : f < 7 ? 5 : 10);
  std::vector<double> t;
  const double first = std::ceil(lo / step - 1e-9) * step;
  for (double v = first; v <= hi + step * 1e-9 && t.size() < 100; v += step)
    t.push_back(std::abs(v) < step * 1e-9 ? 0.0 : v);
  return t;
}

std::string tick_label(double v, double step) {
  int decimals = 0;
  if (step > 0 && std::isfinite(step))
    decimals = std::clamp(static_cast<int>(-std::floor(std::log10(step) + 1e-9)), 0, 6);
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  std::string s = buf;
  if (s.find_first_not_of("-0.") == std::string::npos) s = "0";  // "-0.00" -> "0"
  return s;
}

Style style(std::size_t i) {
  // i = 10 q + r: colour r, marker (5 q + r) mod 6 -- injective over i < 60 because 5 and 6 are
  // coprime; dash (q + r) mod 4 with colour r -- injective over i < 40.
  const std::size_t r = i % kColours.size(), q = i / kColours.size();
  return {kColours[r], kMarkers[(5 * q + r) % kMarkers.size()], kDashes[(q + r) % kDashes.size()]};
}

double text_width_px(std::string_view s, double size_px) {
  return 0.6 * size_px * static_cast<double>(code_points(s));
}

// ---- Document

Document::Document(double width_px, double height_px) : width_(width_px), height_(height_px) {}

double Document::title(std::string_view t) {
  const double avail = width_ - 20;
  double size = 15;
  while (size > 10 && text_width_px(t, size) > avail) size -= 0.5;
  // still too long: wrap at spaces
  std::vector<std::string> lines;
  std::string cur;
  std::size_t i = 0;
  while (i < t.size()) {
    std::size_t j = t.find(' ', i);
    if (j == std::string_view::npos) j = t.size();
    const std::string word(t.substr(i, j - i));
    const std::string trial = cur.empty() ? word : cur + " " + word;
    if (!cur.empty() && text_width_px(trial, size) > avail) {
      lines.push_back(cur);
      cur = word;
    } else {
      cur = trial;
    }
    i = j + 1;
  }
  if (!cur.empty()) lines.push_back(cur);
  double y = 8;
  for (const auto& l : lines) {
    y += size * 1.25;
    text(width_ / 2, y, l, "middle", size, "class='title' font-weight='bold'");
  }
  return y + 8;
}

void Document::text(double x, double y, std::string_view s, std::string_view anchor, double size_px,
                    std::string_view extra) {
  body_ += "<text x='" + num(x) + "' y='" + num(y) + "'";
  if (anchor != "start") body_ += " text-anchor='" + escape(anchor) + "'";
  if (size_px != 12) body_ += " font-size='" + num(size_px) + "'";
  body_ += with_extra(extra) + ">" + escape(s) + "</text>\n";
}

void Document::line(Pt a, Pt b, std::string_view stroke, double width_px, std::string_view dash,
                    std::string_view extra) {
  body_ += "<line x1='" + num(a.x) + "' y1='" + num(a.y) + "' x2='" + num(b.x) + "' y2='" +
           num(b.y) + "' stroke='" + escape(stroke) + "'";
  if (width_px != 1) body_ += " stroke-width='" + num(width_px) + "'";
  body_ += dash_attr(dash) + with_extra(extra) + "/>\n";
}

void Document::polyline(const std::vector<Pt>& pts, std::string_view stroke, double width_px,
                        std::string_view dash, std::string_view extra) {
  if (pts.empty()) return;
  body_ += "<polyline fill='none' stroke='" + escape(stroke) + "' stroke-width='" + num(width_px) +
           "'" + dash_attr(dash) + with_extra(extra) + " points='" + points_attr(pts) + "'/>\n";
}

void Document::polygon(const std::vector<Pt>& pts, std::string_view fill, std::string_view stroke,
                       std::string_view extra) {
  if (pts.empty()) return;
  body_ += "<polygon fill='" + escape(fill) + "' stroke='" + escape(stroke) + "'" +
           with_extra(extra) + " points='" + points_attr(pts) + "'/>\n";
}

void Document::rect(double x, double y, double w, double h, std::string_view fill,
                    std::string_view stroke, std::string_view extra) {
  body_ += "<rect x='" + num(x) + "' y='" + num(y) + "' width='" + num(std::max(0.0, w)) +
           "' height='" + num(std::max(0.0, h)) + "' fill='" + escape(fill) + "' stroke='" +
           escape(stroke) + "'" + with_extra(extra) + "/>\n";
}

void Document::circle(Pt c, double r_px, std::string_view fill, std::string_view stroke,
                      std::string_view extra) {
  body_ += "<circle cx='" + num(c.x) + "' cy='" + num(c.y) + "' r='" + num(r_px) + "' fill='" +
           escape(fill) + "' stroke='" + escape(stroke) + "'" + with_extra(extra) + "/>\n";
}

void Document::marker(Pt c, const Style& st, double s, std::string_view extra) {
  const std::string col = escape(st.colour);
  const std::string ex = with_extra(extra);
  switch (st.marker) {
    case Marker::circle:
      body_ += "<circle cx='" + num(c.x) + "' cy='" + num(c.y) + "' r='" + num(s) + "' fill='" +
               col + "'" + ex + "/>\n";
      break;
    case Marker::square:
      body_ += "<rect x='" + num(c.x - s * 0.9) + "' y='" + num(c.y - s * 0.9) + "' width='" +
               num(1.8 * s) + "' height='" + num(1.8 * s) + "' fill='" + col + "'" + ex + "/>\n";
      break;
    case Marker::triangle:
      body_ += "<polygon fill='" + col + "'" + ex + " points='" +
               points_attr({{c.x, c.y - 1.2 * s},
                            {c.x - 1.1 * s, c.y + 0.8 * s},
                            {c.x + 1.1 * s, c.y + 0.8 * s}}) +
               "'/>\n";
      break;
    case Marker::diamond:
      body_ += "<polygon fill='" + col + "'" + ex + " points='" +
               points_attr(
                   {{c.x, c.y - 1.25 * s}, {c.x + s, c.y}, {c.x, c.y + 1.25 * s}, {c.x - s, c.y}}) +
               "'/>\n";
      break;
    case Marker::cross:
      body_ += "<path fill='none' stroke='" + col + "' stroke-width='1.6'" + ex + " d='M" +
               num(c.x - s) + ',' + num(c.y - s) + "L" + num(c.x + s) + ',' + num(c.y + s) + "M" +
               num(c.x - s) + ',' + num(c.y + s) + "L" + num(c.x + s) + ',' + num(c.y - s) +
               "'/>\n";
      break;
    case Marker::plus:
      body_ += "<path fill='none' stroke='" + col + "' stroke-width='1.6'" + ex + " d='M" +
               num(c.x - 1.2 * s) + ',' + num(c.y) + "H" + num(c.x + 1.2 * s) + "M" + num(c.x) +
               ',' + num(c.y - 1.2 * s) + "V" + num(c.y + 1.2 * s) + "'/>\n";
      break;
  }
}

void Document::begin_group(std::string_view attrs) {
  body_ += "<g" + with_extra(attrs) + ">\n";
}
void Document::end_group() {
  body_ += "</g>\n";
}

std::string Document::clip_rect(double x, double y, double w, double h) {
  const std::string id = "clip" + std::to_string(++clips_);
  defs_ += "<clipPath id='" + id + "'><rect x='" + num(x) + "' y='" + num(y) + "' width='" +
           num(w) + "' height='" + num(h) + "'/></clipPath>\n";
  return id;
}

std::string Document::str() const {
  std::string s =
      "<?xml version='1.0' encoding='UTF-8'?>\n<svg xmlns='http://www.w3.org/2000/svg' "
      "width='" +
      num(width_) + "' height='" + num(height_) + "' viewBox='0 0 " + num(width_) + " " +
      num(height_) + "' font-family='sans-serif' font-size='12'>\n";
  if (!defs_.empty()) s += "<defs>\n" + defs_ + "</defs>\n";
  s += "<rect width='100%' height='100%' fill='white'/>\n" + body_ + "</svg>\n";
  return s;
}

void Document::save(const std::string& path) const {
  std::ofstream out(path, std::ios::binary);
  if (!out) throw std::runtime_error(path + ": cannot write the SVG");
  out << str();
  out.flush();
  if (!out) throw std::runtime_error(path + ": cannot write the SVG");
}

// ---- Plot

Plot::Plot(Document& doc, double x_px, double y_px, double w_px, double h_px, Axis x, Axis y)
    : doc_(doc),
      x_px_(x_px),
      y_px_(y_px),
      w_px_(w_px),
      h_px_(h_px),
      x_(std::move(x)),
      y_(std::move(y)) {
  for (Axis* a : {&x_, &y_}) {
    if (!std::isfinite(a->lo) || !std::isfinite(a->hi)) a->lo = 0, a->hi = 1;
    if (a->hi < a->lo) std::swap(a->lo, a->hi);
    if (a->hi - a->lo < 1e-9) a->lo -= 0.5, a->hi += 0.5;
  }
}

void Plot::equal_aspect() {
  const double sx = (x_.hi - x_.lo) / w_px_, sy = (y_.hi - y_.lo) / h_px_;  // units per px
  if (sx > sy) {
    const double c = (y_.lo + y_.hi) / 2, half = sx * h_px_ / 2;
    y_.lo = c - half, y_.hi = c + half;
  } else {
    const double c = (x_.lo + x_.hi) / 2, half = sy * w_px_ / 2;
    x_.lo = c - half, x_.hi = c + half;
  }
}

double Plot::px(double x) const {
  return x_px_ + w_px_ * (x - x_.lo) / (x_.hi - x_.lo);
}
double Plot::py(double y) const {
  return y_px_ + h_px_ * (y_.hi - y) / (y_.hi - y_.lo);
}

void Plot::axes(const std::vector<std::pair<double, std::string>>& x_ticks,
                const std::vector<double>& y_ticks) {
  const std::string grid = "#e6e6e6", ink = "#333";
  doc_.begin_group("class='axes'");
  // x ticks
  std::vector<std::pair<double, std::string>> xt = x_ticks;
  if (xt.empty()) {
    const auto t = nice_ticks(x_.lo, x_.hi, std::max(2, static_cast<int>(w_px_ / 80)));
    const double step = t.size() > 1 ? t[1] - t[0] : 1;
    for (double v : t) xt.emplace_back(v, tick_label(v, step));
  }
  doc_.begin_group("class='x-ticks'");
  for (std::size_t i = 0; i < xt.size(); ++i) {
    const auto& [v, label] = xt[i];
    const double x = px(v);
    // a label shrinks to the space between its neighbours' ticks
    double room = w_px_, size = 11;
    if (i > 0) room = std::min(room, x - px(xt[i - 1].first));
    if (i + 1 < xt.size()) room = std::min(room, px(xt[i + 1].first) - x);
    while (size > 6 && text_width_px(label, size) > room - 2) size -= 0.5;
    if (x_ticks.empty()) doc_.line({x, y_px_}, {x, bottom()}, grid);
    doc_.line({x, bottom()}, {x, bottom() + 5}, ink, 1, "", "class='tick'");
    doc_.text(x, bottom() + 17, label, "middle", size, "class='tick-label'");
  }
  doc_.end_group();
  // y ticks
  const auto t = y_ticks.empty()
                     ? nice_ticks(y_.lo, y_.hi, std::max(2, static_cast<int>(h_px_ / 45)))
                     : y_ticks;
  const double step = t.size() > 1 ? t[1] - t[0] : 1;
  doc_.begin_group("class='y-ticks'");
  for (double v : t) {
    const double y = py(v);
    doc_.line({x_px_, y}, {right(), y}, grid);
    doc_.line({x_px_ - 5, y}, {x_px_, y}, ink, 1, "", "class='tick'");
    doc_.text(x_px_ - 8, y + 4, tick_label(v, step), "end", 11, "class='tick-label'");
  }
  doc_.end_group();
  doc_.rect(x_px_, y_px_, w_px_, h_px_, "none", ink);
  // axis labels, shrunk to fit their side
  auto fit = [](std::string_view s, double room_px) {
    double size = 12;
    while (size > 8 && text_width_px(s, size) > room_px) size -= 0.5;
    return size;
  };
  doc_.text(x_px_ + w_px_ / 2, bottom() + 34, x_.label, "middle",
            fit(x_.label, std::max(w_px_ + 40, 440.0)), "class='axis-label'");
  const double ly = y_px_ + h_px_ / 2, lx = x_px_ - 44;
  doc_.text(lx, ly, y_.label, "middle", fit(y_.label, h_px_ + 20),
            "class='axis-label' transform='rotate(-90 " + std::to_string(lx) + " " +
                std::to_string(ly) + ")'");
  doc_.end_group();
}

void Plot::caption(std::string_view text) {
  double size = 13;
  while (size > 9 && text_width_px(text, size) > w_px_) size -= 1;
  doc_.text(x_px_ + w_px_ / 2, y_px_ - 8, text, "middle", size, "class='caption'");
}

void Plot::begin_clip() {
  const std::string id = doc_.clip_rect(x_px_, y_px_, w_px_, h_px_);
  doc_.begin_group("clip-path='url(#" + id + ")'");
}

// ---- Legend

void Legend::add(const Style& st, std::string label, Kind kind, double line_width_px,
                 std::string_view fill) {
  entries_.push_back({st, std::move(label), kind, line_width_px, std::string(fill)});
}

std::size_t Legend::columns(std::size_t rows_per_col) const {
  rows_per_col = std::max<std::size_t>(1, rows_per_col);
  return (entries_.size() + rows_per_col - 1) / rows_per_col;
}

double Legend::height(std::size_t rows_per_col) const {
  const std::size_t rows = std::min(entries_.size(), std::max<std::size_t>(1, rows_per_col));
  return static_cast<double>(rows) * kRowPx + 8;
}

double Legend::draw(Document& doc, double x, double y, double col_w_px,
                    std::size_t rows_per_col) const {
  rows_per_col = std::max<std::size_t>(1, rows_per_col);
  doc.begin_group("class='legend'");
  for (std::size_t i = 0; i < entries_.size(); ++i) {
    const Entry& e = entries_[i];
    const double ex = x + static_cast<double>(i / rows_per_col) * col_w_px;
    const double ey = y + static_cast<double>(i % rows_per_col) * kRowPx + kRowPx / 2;
    doc.begin_group("class='legend-entry'");
    if (e.kind == Kind::area)
      doc.rect(ex, ey - 5, 22, 10, e.fill.empty() ? e.style.colour : e.fill, e.style.colour);
    if (e.kind == Kind::line || e.kind == Kind::line_and_marker)
      doc.line({ex, ey}, {ex + 22, ey}, e.style.colour, e.width_px, e.style.dash);
    if (e.kind == Kind::marker || e.kind == Kind::line_and_marker)
      doc.marker({ex + 11, ey}, e.style);
    // cut a label that would run into the next column
    std::string label = e.label;
    const double room = col_w_px - 32;
    while (label.size() > 1 && text_width_px(label, 11) > room) {
      // drop one whole code point (continuation bytes, then its lead byte)
      while (label.size() > 1 && (static_cast<unsigned char>(label.back()) & 0xC0) == 0x80)
        label.pop_back();
      label.pop_back();
    }
    doc.text(ex + 28, ey + 4, label, "start", 11);
    doc.end_group();
  }
  doc.end_group();
  return y + height(rows_per_col);
}

}  // namespace argonaut::tools::svg
