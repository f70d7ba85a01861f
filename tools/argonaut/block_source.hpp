// Where a hearing pipeline's audio comes from (issue 10: one pipeline, many sources): a WAV/FLAC
// file, a WAV stream on standard input, a live device (LiveInput), the channel simulator, or an
// external simulator stepping the robot. `listen`, `locate`, `demo`, `seek`, `robot` and the
// benches all read blocks through this interface, so they run the same hearing code.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include <argonaut/audio/block.hpp>

namespace argonaut::tools {

/// Anomalies of a source: every one is a lost or invented sample somewhere, so they are
/// reported (standard error, and in --json), never silent.
struct SourceCounters {
  std::uint64_t overflows = 0;    ///< input lost before we read it (device or ring overrun)
  std::uint64_t underflows = 0;   ///< input the device invented (silence inserted)
  std::uint64_t frames_lost = 0;  ///< frames known to be missing from the stream
  [[nodiscard]] bool clean() const noexcept {
    return overflows == 0 && underflows == 0 && frames_lost == 0;
  }
};

/// A pull source of planar float blocks. Channels and rate are known before the first block
/// and never change. Not thread-safe: one reader.
class BlockSource {
 public:
  virtual ~BlockSource() = default;

  [[nodiscard]] virtual std::size_t channels() const noexcept = 0;
  [[nodiscard]] virtual double sample_rate_hz() const noexcept = 0;
  /// Total frames when known in advance (a file), 0 when not (a stream, a device).
  [[nodiscard]] virtual std::int64_t frames_hint() const noexcept { return 0; }
  /// A name for messages: the file name, "-" for standard input, "live:<device>".
  [[nodiscard]] virtual std::string name() const = 0;

  /// The next block, valid until the next call; nullptr at the end of the input, or once a
  /// stop was requested (interrupt.hpp: Ctrl-C). Consecutive blocks are contiguous:
  /// first_frame of one is first_frame + frames of the previous (a source that loses frames
  /// says so in counters() and still numbers frames by the stream's sample clock).
  /// @throws on a read error that ends the input (the caller reports it).
  [[nodiscard]] virtual const audio::BlockView* next() = 0;

  /// True when next() would return without waiting (a file, a buffer: always; a live device:
  /// a whole hop is in its ring, or it has ended or is stopping), so an event loop can poll a
  /// device instead of blocking its other handlers.
  [[nodiscard]] virtual bool ready() const noexcept { return true; }

  [[nodiscard]] virtual SourceCounters counters() const noexcept { return {}; }
  /// After the end: why the input ended early (a cut file), empty when it did not.
  [[nodiscard]] virtual std::string warning() const { return {}; }
};

}  // namespace argonaut::tools
