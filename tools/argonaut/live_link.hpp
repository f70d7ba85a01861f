// The link layer (phonemes::Link) on live audio, for `say --ack` and `listen --live --ack-as`:
// a Receiver on the input gives the link its frames and its carrier sense, the speaker says
// what the link hands out, and the link's clock is the steady clock (seconds since start), onto
// which the input's sample clock is mapped with each block's ADC time.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>

#include <argonaut/audio/live.hpp>
#include <argonaut/phonemes.hpp>

#include "block_source.hpp"

namespace argonaut::tools {

class LiveLink {
 public:
  /// `others`: frames that are not the link's (not a link frame from or to our address, or a
  /// broadcast), for the caller to print; may be empty.
  /// @throws std::invalid_argument from Link or Receiver (a profile that cannot carry it).
  LiveLink(const phonemes::Profile& profile, const phonemes::LinkConfig& config, BlockSource& input,
           audio::LiveOutput& speaker, std::function<void(const phonemes::Frame&)> others = {});
  ~LiveLink();

  /// One turn: decodes every block the input has ready (waiting for none), hands the link its
  /// frames and the channel state, and says the frame the link hands out, if any (blocking
  /// while it plays; the input's ring holds what is heard meanwhile). Returns false once the
  /// input has ended (a stop was requested, or --seconds ran out).
  /// @throws audio::DeviceError when a device fails.
  bool step();
  /// The frame still in reception, decoded on silence (at the end).
  void flush();

  [[nodiscard]] phonemes::Link& link() noexcept { return link_; }
  /// Seconds on the link's clock (steady clock since construction).
  [[nodiscard]] double now_s() const noexcept;
  /// Output underflows while saying (gaps in the sound: frames may be damaged).
  [[nodiscard]] std::uint64_t underflows() const noexcept;

 private:
  struct Sink;
  void heard(const phonemes::Frame& frame);
  void take(const audio::BlockView& block);

  phonemes::Profile profile_;
  phonemes::Link link_;
  BlockSource& input_;
  audio::LiveOutput& speaker_;
  std::function<void(const phonemes::Frame&)> others_;
  std::unique_ptr<phonemes::Receiver> receiver_;
  std::unique_ptr<Sink> sink_;
  std::chrono::steady_clock::time_point origin_;
  /// Link time of input sample 0: from the last block's ADC time, else from when it was read.
  double input_origin_s_ = 0;
  bool have_input_origin_ = false;
  bool ended_ = false;
};

}  // namespace argonaut::tools
