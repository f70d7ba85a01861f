// The CLI's plots, one function per kind, drawn with svg.hpp. Inputs are plain data so that the
// commands keep their own types and this file needs no module. Each writer throws
// std::runtime_error when the file cannot be written.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "svg.hpp"

namespace argonaut::tools::plots {

// ---- phonemes --svg

struct PhonemeColumn {
  std::string label;             ///< the letter ("space" for ' '), "preamble" or a sub-band number
  std::vector<double> tones_hz;  ///< fragments in time order, or (band) the tones a fragment picks
  bool band = false;             ///< a coded sub-band: its tones are alternatives, not a sequence
};

struct PhonemeSet {
  std::string title;
  std::string x_label;
  double band_low_hz = 0, band_high_hz = 1;
  double tone_spacing_hz = 1;
  std::vector<PhonemeColumn> columns;
};

void write_phoneme_set(const std::string& path, const PhonemeSet& set);

// ---- locate --svg

struct BearingPoint {
  double t_s, azimuth_deg, confidence;
};

/// Bearing tracks over time: one style and one legend entry per track.
void write_bearing_tracks(const std::string& path,
                          const std::map<int, std::vector<BearingPoint>>& tracks, double duration_s,
                          const std::string& frame);

// ---- plan --svg

struct PlanPlot {
  std::vector<svg::Pt> path_m;                    ///< x, y (m) of the planned path
  std::vector<svg::Pt> goals_m;                   ///< goal positions (m)
  std::vector<std::vector<svg::Pt>> obstacles_m;  ///< polygons (2 points: a wall)
  std::vector<std::vector<svg::Pt>> carts_m;      ///< carts 2.. of the train, each a trail
  std::vector<std::vector<svg::Pt>> regions_m;    ///< reachable region of (8), per branch
  double region_heading_rad = 0, region_speed_m_s = 0;
  std::vector<double> t_s, left_rad_s, right_rad_s;  ///< wheel speeds over time
  double wheel_limit_rad_s = 0;
  double duration_s = 0, length_m = 0;
};

void write_plan(const std::string& path, const PlanPlot& plot);

}  // namespace argonaut::tools::plots
