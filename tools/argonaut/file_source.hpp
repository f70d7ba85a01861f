// BlockSource over audio::FileReader: a WAV/FLAC file, or a WAV stream on standard input ("-")
// decoded as it arrives with constant memory.
#pragma once

#include <memory>
#include <string>

#include <argonaut/audio/file.hpp>

#include "block_source.hpp"

namespace argonaut::tools {

class FileSource final : public BlockSource {
 public:
  static constexpr std::size_t kBlockFrames = 4096;
  /// @throws audio::FileError when the input cannot be opened or is not audio.
  /// A stream (standard input, a pipe) installs the Ctrl-C handler (interrupt.hpp): the first
  /// Ctrl-C ends it where it is, what was decoded is printed, and the command exits 0.
  explicit FileSource(const std::string& path, std::size_t block_frames = kBlockFrames);

  [[nodiscard]] std::size_t channels() const noexcept override { return reader_.channels(); }
  [[nodiscard]] double sample_rate_hz() const noexcept override { return reader_.sample_rate_hz(); }
  [[nodiscard]] std::int64_t frames_hint() const noexcept override {
    return static_cast<std::int64_t>(reader_.frames());
  }
  [[nodiscard]] std::string name() const override { return name_; }
  /// nullptr at the end of the audio, or once stop_requested() (Ctrl-C on a pipe).
  [[nodiscard]] const audio::BlockView* next() override;
  [[nodiscard]] std::string warning() const override {
    return reader_.truncated() ? reader_.warning() : std::string();
  }
  [[nodiscard]] bool is_stream() const noexcept { return reader_.is_stream(); }

 private:
  audio::FileReader reader_;
  std::string name_;
  std::size_t block_frames_;
};

}  // namespace argonaut::tools
