// A small SVG writer for the CLI's plots: XML escaping, linear axes with round ticks, legends and
// a palette of distinct mark styles. Every command that draws uses it, so every SVG the CLI
// writes is well-formed XML and every plot has labelled axes with units, ticks and a legend.
//
// Structure the tests rely on: each tick is an element with class="tick" (its label has
// class="tick-label") inside <g class="x-ticks"> or <g class="y-ticks">, each legend entry a
// <g class="legend-entry"> inside <g class="legend">, the title class="title", axis labels
// class="axis-label".
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace argonaut::tools::svg {

/// `s` with & < > " ' replaced by entities: safe as XML character data and attribute value.
[[nodiscard]] std::string escape(std::string_view s);

/// Round tick values (steps of 1, 2 or 5 times a power of ten) inside [lo, hi], about `target`
/// of them; at least the two ends when the range is empty or not finite.
[[nodiscard]] std::vector<double> nice_ticks(double lo, double hi, int target = 6);

/// A tick label for `v` on an axis whose ticks are `step` apart (no "-0", no trailing noise).
[[nodiscard]] std::string tick_label(double v, double step);

enum class Marker { circle, square, triangle, diamond, cross, plus };

/// How one series is drawn: colour with a marker (points) or a dash pattern (lines).
struct Style {
  std::string colour;
  Marker marker = Marker::circle;
  std::string dash;  ///< SVG stroke-dasharray; empty: solid
};

/// Number of styles that differ in colour and marker (points), and in colour and dash (lines).
inline constexpr std::size_t kDistinctMarkerStyles = 60, kDistinctDashStyles = 40;
/// Style number i: the first kDistinctMarkerStyles differ pairwise in (colour, marker), the first
/// kDistinctDashStyles in (colour, dash); consecutive styles differ in both. Cycles after that.
[[nodiscard]] Style style(std::size_t i);

struct Pt {
  double x, y;
};

/// An SVG document built in memory: the height may grow while drawing (legends), the header is
/// written last. Coordinates are pixels, y down.
class Document {
 public:
  explicit Document(double width_px, double height_px = 0);
  [[nodiscard]] double width() const { return width_; }
  [[nodiscard]] double height() const { return height_; }
  void set_width(double w_px) { width_ = w_px; }
  void set_height(double h_px) { height_ = h_px; }

  /// The title on top, centred; shrunk and wrapped onto more lines so that it fits the width.
  /// Returns the y (px) below it.
  double title(std::string_view text);
  /// Text at (x, y); anchor is start, middle or end; extra are further attributes (unescaped:
  /// the caller's constant markup, never user data).
  void text(double x, double y, std::string_view s, std::string_view anchor = "start",
            double size_px = 12, std::string_view extra = "");
  void line(Pt a, Pt b, std::string_view stroke, double width_px = 1, std::string_view dash = "",
            std::string_view extra = "");
  void polyline(const std::vector<Pt>& pts, std::string_view stroke, double width_px = 1,
                std::string_view dash = "", std::string_view extra = "");
  void polygon(const std::vector<Pt>& pts, std::string_view fill, std::string_view stroke,
               std::string_view extra = "");
  void rect(double x, double y, double w, double h, std::string_view fill,
            std::string_view stroke = "none", std::string_view extra = "");
  void circle(Pt c, double r_px, std::string_view fill, std::string_view stroke = "none",
              std::string_view extra = "");
  /// A point marker of `style` centred on c (size_px: its half-width).
  void marker(Pt c, const Style& style, double size_px = 3.5, std::string_view extra = "");
  /// <g ...> with these (constant) attributes; close with end_group().
  void begin_group(std::string_view attrs);
  void end_group();
  /// Defines a clip rectangle and returns its id for begin_group("clip-path='url(#id)'").
  std::string clip_rect(double x, double y, double w, double h);

  [[nodiscard]] std::string str() const;
  /// Writes the document. @throws std::runtime_error when the file cannot be written.
  void save(const std::string& path) const;

 private:
  double width_, height_;
  std::string defs_, body_;
  int clips_ = 0;
};

struct Axis {
  double lo = 0, hi = 1;
  std::string label;  ///< with its unit, e.g. "time (s)"
};

/// One panel: a data rectangle in the document with a linear x and y axis.
class Plot {
 public:
  /// x_px, y_px, w_px, h_px: the data rectangle (tick labels and axis labels go outside it:
  /// leave about 55 px left and 40 px below).
  Plot(Document& doc, double x_px, double y_px, double w_px, double h_px, Axis x, Axis y);
  /// Widens the shorter range so that one metre is as long on both axes (maps, rooms).
  void equal_aspect();
  [[nodiscard]] double px(double x) const;
  [[nodiscard]] double py(double y) const;
  [[nodiscard]] Pt at(double x, double y) const { return {px(x), py(y)}; }
  [[nodiscard]] const Axis& x_axis() const { return x_; }
  [[nodiscard]] const Axis& y_axis() const { return y_; }
  /// Frame, grid, ticks with labels and the axis labels. Custom x ticks (category axes): value
  /// and label pairs instead of round numbers.
  void axes(const std::vector<std::pair<double, std::string>>& x_ticks = {},
            const std::vector<double>& y_ticks = {});
  /// Panel title above the data rectangle.
  void caption(std::string_view text);
  /// Starts a group clipped to the data rectangle; close with doc.end_group().
  void begin_clip();
  Document& doc() { return doc_; }
  [[nodiscard]] double left() const { return x_px_; }
  [[nodiscard]] double top() const { return y_px_; }
  [[nodiscard]] double right() const { return x_px_ + w_px_; }
  [[nodiscard]] double bottom() const { return y_px_ + h_px_; }

 private:
  Document& doc_;
  double x_px_, y_px_, w_px_, h_px_;
  Axis x_, y_;
};

/// A legend: one entry per series, drawn as its line and/or marker and label.
class Legend {
 public:
  enum class Kind { line, marker, line_and_marker, area };
  void add(const Style& style, std::string label, Kind kind, double line_width_px = 2,
           std::string_view fill = "");
  [[nodiscard]] std::size_t size() const { return entries_.size(); }
  /// Height (px) the legend needs in columns of col_w_px, at most rows_per_col entries each.
  [[nodiscard]] double height(std::size_t rows_per_col) const;
  [[nodiscard]] std::size_t columns(std::size_t rows_per_col) const;
  /// Draws it with its top-left corner at (x, y); returns the bottom y.
  double draw(Document& doc, double x, double y, double col_w_px, std::size_t rows_per_col) const;
  static constexpr double kRowPx = 16;

 private:
  struct Entry {
    Style style;
    std::string label;
    Kind kind;
    double width_px;
    std::string fill;
  };
  std::vector<Entry> entries_;
};

/// Approximate rendered width of `s` in a sans-serif font of size_px (per code point).
[[nodiscard]] double text_width_px(std::string_view s, double size_px);

}  // namespace argonaut::tools::svg
