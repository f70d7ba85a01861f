// The one hearing pipeline (tools/argonaut/hearing_pipeline.hpp): its history ring returns the
// exact samples of a span (across the wrap too), a frame older than the ring gets no bearing, the
// frame-to-Cue conversion clamps to Nyquist, and the paths of `listen --array` (a pipeline
// without a receiver, given the frames of listen's own receiver) and of `demo`/`seek`/`robot`
// (HearingNode) build the same cue and the same bearing for the same frame.
#include <cmath>
#include <cstdint>
#include <numeric>
#include <optional>
#include <vector>

#include <gtest/gtest.h>

#include <argonaut/audio/channel_sim.hpp>
#include <argonaut/audio/ring.hpp>

#include "buffer_source.hpp"
#include "hearing_node.hpp"
#include "hearing_pipeline.hpp"

using namespace argonaut;
using namespace argonaut::tools;

namespace {

constexpr double kRate = 48000;

// A call from `azimuth_deg`, 1.5 m away in the free field, heard by a 15 cm square array, with
// `lead_s` of silence before and `tail_s` after it.
audio::Buffer heard_call(double azimuth_deg, double lead_s, double tail_s) {
  const phonemes::Profile profile = phonemes::profile_by_name("default");
  const audio::Buffer call = phonemes::synthesize(profile, {1, 2, "come to me", {}}, kRate);
  const direction::ArrayGeometry geo = direction::ArrayGeometry::square(0.15);
  audio::RoomConfig rc;
  rc.rt60_s = 0;
  const audio::ShoeboxRoom room(rc);
  std::vector<audio::Vec3> mics;
  for (const auto& m : geo.mics()) mics.push_back({3.0 + m.x, 2.5 + m.y, 1.0});
  const double a = direction::deg_to_rad(azimuth_deg);
  const audio::Vec3 src{3.0 + 1.5 * std::cos(a), 2.5 + 1.5 * std::sin(a), 1.0};
  const audio::Buffer h = room.render(call, src, mics);
  audio::Buffer out(h.channels(), 0, kRate);
  const auto lead = static_cast<std::size_t>(lead_s * kRate);
  const auto tail = static_cast<std::size_t>(tail_s * kRate);
  for (std::size_t c = 0; c < h.channels(); ++c) {
    out.channel[c].assign(lead, 0.0f);
    out.channel[c].insert(out.channel[c].end(), h.channel[c].begin(), h.channel[c].end());
    out.channel[c].resize(out.channel[c].size() + tail, 0.0f);
  }
  return out;
}

bool same_cue(const direction::Cue& a, const direction::Cue& b) {
  if (a.first_frame != b.first_frame || a.end_frame != b.end_frame ||
      a.sample_rate_hz != b.sample_rate_hz || a.band_low_hz != b.band_low_hz ||
      a.band_high_hz != b.band_high_hz || a.tone_count != b.tone_count)
    return false;
  for (std::size_t k = 0; k < a.tone_count; ++k)
    if (a.tones_hz[k] != b.tones_hz[k]) return false;
  return true;
}

}  // namespace

// ------------------------------------------------------------------------------ HistoryRing
TEST(HistoryRing, ReturnsTheExactSamplesOfASpanAcrossTheWrap) {
  audio::HistoryRing ring(2, 10);
  std::vector<float> a(7), b(7);
  std::int64_t next = 100;  // the stream clock need not start at 0
  for (int block = 0; block < 5; ++block) {  // 35 frames through a 10-frame ring: it wraps
    for (std::size_t i = 0; i < 7; ++i) {
      a[i] = static_cast<float>(next + static_cast<std::int64_t>(i));
      b[i] = -a[i];
    }
    const float* src[] = {a.data(), b.data()};
    ring.write(src, 7, next);
    next += 7;
  }
  EXPECT_EQ(ring.end_frame(), 135);
  EXPECT_EQ(ring.begin_frame(), 125);
  EXPECT_EQ(ring.held(), 10u);
  // Every span inside [125, 135), wrapped or not, reads back exactly.
  for (std::int64_t first = 125; first < 135; ++first)
    for (std::int64_t end = first + 1; end <= 135; ++end) {
      std::vector<float> x(static_cast<std::size_t>(end - first), 0.0f), y(x.size(), 0.0f);
      float* dst[] = {x.data(), y.data()};
      ASSERT_TRUE(ring.read(first, end, dst)) << first << ".." << end;
      for (std::size_t i = 0; i < x.size(); ++i) {
        ASSERT_EQ(x[i], static_cast<float>(first + static_cast<std::int64_t>(i)));
        ASSERT_EQ(y[i], -x[i]);
      }
    }
  // Older than the ring, beyond its end, or empty: nothing is read, nothing is written.
  std::vector<float> x(20, 7.0f), y(20, 7.0f);
  float* dst[] = {x.data(), y.data()};
  EXPECT_FALSE(ring.read(124, 130, dst));
  EXPECT_FALSE(ring.read(130, 136, dst));
  EXPECT_FALSE(ring.read(130, 130, dst));
  EXPECT_EQ(x[0], 7.0f);
}

TEST(HistoryRing, ABlockLongerThanTheRingKeepsItsNewestFrames) {
  audio::HistoryRing ring(1, 4);
  std::vector<float> a(11);
  std::iota(a.begin(), a.end(), 0.0f);
  const float* src[] = {a.data()};
  ring.write(src, a.size(), 0);
  EXPECT_EQ(ring.begin_frame(), 7);
  std::vector<float> x(4);
  float* dst[] = {x.data()};
  ASSERT_TRUE(ring.read(7, 11, dst));
  EXPECT_EQ(x, (std::vector<float>{7, 8, 9, 10}));
}

TEST(HistoryRing, AGapInTheStreamClockClearsTheHistory) {
  audio::HistoryRing ring(1, 8);
  std::vector<float> a(4, 1.0f);
  const float* src[] = {a.data()};
  ring.write(src, 4, 0);
  ring.write(src, 4, 10);  // frames 4..9 never arrived: no span may cross them
  EXPECT_EQ(ring.begin_frame(), 10);
  EXPECT_EQ(ring.end_frame(), 14);
  std::vector<float> x(8);
  float* dst[] = {x.data()};
  EXPECT_FALSE(ring.read(2, 12, dst));
  EXPECT_TRUE(ring.read(10, 14, dst));
  EXPECT_THROW(audio::HistoryRing(0, 4), std::invalid_argument);
  EXPECT_THROW(audio::HistoryRing(1, 0), std::invalid_argument);
}

// ---------------------------------------------------------------------------- frame to Cue
TEST(FrameCue, ClampsTheBandAndDropsTonesAboveNyquist) {
  const phonemes::Profile profile = phonemes::profile_by_name("default");
  phonemes::Frame f;
  f.profile = &profile;
  f.first_frame = 100;
  f.end_frame = 2000;
  f.sample_rate_hz = 0;  // no rate of its own: the stream's
  f.band_low_hz = profile.band_low_hz();
  f.band_high_hz = profile.band_high_hz();
  f.drift = 0.01f;
  // At 48 kHz every tone of the default profile is below Nyquist: all kept, drift applied.
  const direction::Cue full = cue_from_frame(f, 48000);
  ASSERT_EQ(full.tone_count, profile.tone_count);
  EXPECT_EQ(full.sample_rate_hz, 48000);
  EXPECT_EQ(full.band_high_hz, f.band_high_hz);
  EXPECT_FLOAT_EQ(full.tones_hz[0], static_cast<float>(profile.tone_hz(0) * 1.01));
  // At a rate whose Nyquist frequency falls inside the grid only the tones below it remain.
  const double rate = 2 * profile.tone_hz(profile.tone_count / 2);
  const direction::Cue cut = cue_from_frame(f, rate);
  EXPECT_EQ(cut.band_high_hz, 0.5 * rate);
  std::size_t below = 0;
  for (std::size_t k = 0; k < profile.tone_count; ++k)
    below += profile.tone_hz(k) * 1.01 < 0.5 * rate ? 1u : 0u;
  EXPECT_GT(below, 0u);
  EXPECT_LT(below, profile.tone_count);
  EXPECT_EQ(cut.tone_count, below);
  for (std::size_t k = 0; k < cut.tone_count; ++k) EXPECT_LT(cut.tones_hz[k], 0.5 * rate);
}

// ------------------------------------------------------------------------- the pipeline
// demo/seek/robot (HearingNode, its own receiver) and listen --array (a pipeline without a
// receiver, given each frame listen's receiver decoded) compute the same cue and bearing.
TEST(HearingPipeline, ListenAndTheHearingNodeBuildTheSameCueAndBearing) {
  const audio::Buffer heard = heard_call(60, 0.3, 0.5);
  const phonemes::Profile profile = phonemes::profile_by_name("default");
  const direction::ArrayGeometry geo = direction::ArrayGeometry::square(0.15);

  HearingNode node(profile, kRate, geo, 2);
  std::vector<HeardEvent> node_events;
  // The node's report carries the bearing; the pipeline's event behind it carries the cue.
  auto& inner = node.pipeline().on_heard;
  inner = [&, forward = inner](const HeardEvent& e) {
    node_events.push_back(e);
    forward(e);
  };
  std::optional<direction::BearingEvent> node_bearing;
  node.on_heard = [&](const HeardReport& r) { node_bearing = r.bearing; };

  HearingConfig listen_cfg;
  listen_cfg.locate = LocateFrames::every;
  listen_cfg.frames_hint = static_cast<std::int64_t>(heard.frames());
  HearingPipeline listen(kRate, geo, listen_cfg);
  phonemes::Receiver listen_rx(profile, kRate);  // what cmd_listen runs on channel 0
  struct Frames final : phonemes::FrameSink {
    std::vector<phonemes::Frame> got;
    void on_frame(const phonemes::Frame& f) override { got.push_back(f); }
  } listen_frames;

  audio::BlockCutter cut(heard);
  while (const audio::BlockView* v = cut.next(1024)) {
    node.process(*v);
    listen.process(*v);
    listen_rx.process(*v, listen_frames);
  }
  node.flush();
  listen_rx.flush(listen_frames);

  ASSERT_EQ(node_events.size(), 1u);
  ASSERT_EQ(listen_frames.got.size(), 1u);
  const phonemes::Frame& f = listen_frames.got[0];
  ASSERT_TRUE(f.ok);
  EXPECT_EQ(f.first_frame, node_events[0].frame.first_frame);
  // The same cue: the one function, on the same frame.
  EXPECT_TRUE(same_cue(node_events[0].cue, cue_from_frame(f, kRate)));
  EXPECT_TRUE(same_cue(node_events[0].cue, cue_from_frame(node_events[0].frame, kRate)));
  // The same bearing, to the bit.
  const Located where = listen.locate(f);
  ASSERT_TRUE(where.bearing);
  ASSERT_TRUE(node_bearing);
  EXPECT_FALSE(where.partial);
  EXPECT_EQ(where.bearing->azimuth_robot_rad, node_bearing->azimuth_robot_rad);
  EXPECT_EQ(where.bearing->confidence, node_bearing->confidence);
  EXPECT_EQ(where.bearing->level_db, node_bearing->level_db);
  EXPECT_EQ(where.bearing->track, 1);  // the sender's address
  EXPECT_NEAR(direction::rad_to_deg(node_bearing->azimuth_robot_rad), 60.0, 5.0);
}

TEST(HearingPipeline, AFrameOlderThanTheHistoryGetsNoBearingAndAPartlyHeldOneItsEnd) {
  const audio::Buffer heard = heard_call(-45, 0.2, 2.5);
  const phonemes::Profile profile = phonemes::profile_by_name("default");
  const direction::ArrayGeometry geo = direction::ArrayGeometry::square(0.15);
  HearingConfig cfg;
  cfg.address = 2;
  cfg.history_s = 1.0;
  double clock_s = 42;  // an injected clock: heard_s comes from it, not from the system
  HearingPipeline p(profile, kRate, geo, cfg, [&] { return clock_s; });
  std::vector<HeardEvent> events;
  p.on_heard = [&](const HeardEvent& e) { events.push_back(e); };
  BufferSource source(heard, 960);
  EXPECT_EQ(p.run(source), static_cast<std::int64_t>(heard.frames()));
  ASSERT_EQ(events.size(), 1u);
  const HeardEvent& e = events[0];
  EXPECT_TRUE(e.for_us);
  EXPECT_EQ(e.heard_s, 42);
  ASSERT_TRUE(e.located);
  // The call lasts longer than the 1 s history: located over its last second, flagged partial.
  ASSERT_GT(e.frame.end_frame - e.frame.first_frame, static_cast<std::int64_t>(kRate));
  EXPECT_TRUE(e.where.partial);
  ASSERT_TRUE(e.where.bearing);
  EXPECT_NEAR(direction::rad_to_deg(e.where.bearing->azimuth_robot_rad), -45.0, 5.0);
  // 2.5 s later the whole frame is older than the ring: no bearing, nothing stands in.
  ASSERT_LT(e.frame.end_frame, p.history().begin_frame());
  const Located late = p.locate(e.frame);
  EXPECT_FALSE(late.bearing);
  EXPECT_FALSE(late.partial);
}

TEST(HearingPipeline, OnlyAddressedFramesAreLocatedByTheNodeAndEveryFrameByListen) {
  const audio::Buffer heard = heard_call(30, 0.2, 0.4);  // a call to address 2
  const phonemes::Profile profile = phonemes::profile_by_name("default");
  const direction::ArrayGeometry geo = direction::ArrayGeometry::square(0.15);
  HearingConfig other;
  other.address = 5;
  HearingPipeline p(profile, kRate, geo, other);
  std::vector<HeardEvent> events;
  p.on_heard = [&](const HeardEvent& e) { events.push_back(e); };
  BufferSource source(heard);
  (void)p.run(source);
  ASSERT_EQ(events.size(), 1u);
  EXPECT_FALSE(events[0].for_us);
  EXPECT_FALSE(events[0].located);
  EXPECT_FALSE(events[0].where.bearing);
  // The stream clock is the default clock: the end of the audio processed when the frame was
  // decoded (the end of a 4096-frame block, after the frame's end).
  const double at_frames = events[0].heard_s * kRate;
  EXPECT_GE(events[0].heard_s, events[0].frame.end_s());
  EXPECT_DOUBLE_EQ(at_frames, 4096.0 * std::round(at_frames / 4096.0));
  // listen --array locates every frame, addressed to it or not.
  other.locate = LocateFrames::every;
  HearingPipeline every(profile, kRate, geo, other);
  events.clear();
  every.on_heard = [&](const HeardEvent& e) { events.push_back(e); };
  BufferSource again(heard);
  (void)every.run(again);
  ASSERT_EQ(events.size(), 1u);
  EXPECT_FALSE(events[0].for_us);
  EXPECT_TRUE(events[0].located);
  ASSERT_TRUE(events[0].where.bearing);
  EXPECT_NEAR(direction::rad_to_deg(events[0].where.bearing->azimuth_robot_rad), 30.0, 5.0);
}

TEST(HearingPipeline, RefusesAudioThatDoesNotMatchTheArray) {
  const direction::ArrayGeometry geo = direction::ArrayGeometry::square(0.15);
  HearingPipeline p(kRate, geo);
  const audio::Buffer stereo(2, 1000, kRate);
  BufferSource two(stereo);
  EXPECT_THROW((void)p.run(two), std::invalid_argument);
  const audio::Buffer slow(4, 1000, 16000);
  audio::BlockCutter cut(slow);
  EXPECT_THROW(p.process(*cut.next(100)), std::invalid_argument);
  HearingConfig bad;
  bad.history_s = 0;
  EXPECT_THROW((HearingPipeline{kRate, geo, bad}), std::invalid_argument);
  bad = {};
  bad.estimator = "no such estimator";
  EXPECT_THROW((HearingPipeline{kRate, geo, bad}), std::invalid_argument);
  const audio::Buffer empty;
  EXPECT_THROW(BufferSource{empty}, std::invalid_argument);
}
