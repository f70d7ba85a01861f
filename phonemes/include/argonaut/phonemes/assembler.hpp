// Texts from frames: joins the frames of a multi-frame text, checked end to end.
//
// A text is handed out complete only when every one of its frames arrived with its checks
// passed and with the same sender, profile, message id and count; a text that misses a frame
// (lost, damaged, cut out, or another text begun by its sender) is handed out as incomplete,
// with the frames that did arrive, and never as text. All memory is allocated in the
// constructor: push(), advance() and finish() do not allocate.
#pragma once

#include <array>
#include <bitset>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string_view>

#include "argonaut/phonemes/frame.hpp"

namespace argonaut::phonemes {

/// Why an incomplete text was given up.
enum class Incomplete : std::uint8_t {
  none,        ///< complete
  superseded,  ///< its sender began another text (on the same profile) before it was whole
  timed_out,   ///< no frame of it for AssemblerOptions::gap_timeout_s
  conflict,    ///< two different frames claimed the same index
  evicted,     ///< more texts in reception at once than AssemblerOptions::max_pending
  ended,       ///< the stream ended (finish())
};
[[nodiscard]] std::string_view to_string(Incomplete reason) noexcept;

/// A text as it is handed out. Views are valid only during the call.
struct Text {
  bool complete = false;  ///< every frame arrived and passed its checks: text is exact
  Incomplete reason = Incomplete::none;
  std::uint8_t from = 0, to = 0;
  const Profile* profile = nullptr;  ///< the receiving profile (from the frames)
  Segment segment;                   ///< message id and count (count 0: a single frame)
  std::bitset<kMaxSegments> received;  ///< received[i]: frame i arrived (segmented texts)
  std::size_t frames_received = 0;
  std::string_view text;       ///< complete texts only; empty otherwise
  const Frame* first = nullptr;  ///< the earliest frame that arrived (its timing, bearing...)
  double start_s = 0, end_s = 0;  ///< from the first arrived frame's start to the last's end
  float snr_db = 0;               ///< the lowest of the frames'
  std::uint32_t corrected_symbols = 0;  ///< summed over the frames
  std::uint32_t rs_corrected_bytes = 0;

  /// Frames of a segmented text that did not arrive.
  [[nodiscard]] std::size_t frames_missing() const noexcept {
    return segment.count > frames_received ? segment.count - frames_received : 0;
  }
};

class TextSink {
 public:
  virtual ~TextSink() = default;
  virtual void on_text(const Text& text) = 0;
};

struct AssemblerOptions {
  std::size_t max_pending = 8;  ///< multi-frame texts in reception at once (>= 1)
  /// A text waiting for its next frame gives up when the stream has gone on this long past
  /// the end of its last frame, plus one full frame's airtime (the next frame may be long).
  double gap_timeout_s = 30;
};

/// Joins frames into texts. Damaged frames (ok == false) are not part of any text: they are
/// the caller's to report; the text they belonged to comes out incomplete.
class Assembler {
 public:
  /// @throws std::invalid_argument for max_pending 0 or a timeout that is not finite and > 0.
  explicit Assembler(const AssemblerOptions& options = {});
  ~Assembler();
  Assembler(const Assembler&) = delete;
  Assembler& operator=(const Assembler&) = delete;

  /// Takes one frame; hands out what it completes or ends. Frames with ok == false are ignored.
  void push(const Frame& frame, TextSink& sink) noexcept;
  /// The stream has reached `now_s` (seconds, the frames' clock): gives up texts that waited
  /// too long.
  void advance(double now_s, TextSink& sink) noexcept;
  /// The stream ended: hands out every text still in reception as incomplete.
  void finish(TextSink& sink) noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace argonaut::phonemes
