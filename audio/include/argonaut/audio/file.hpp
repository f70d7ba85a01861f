// Audio files through libsndfile: WAV (8/16/24/32-bit PCM and float), FLAC, any channel count.
#pragma once

#include <cstddef>
#include <filesystem>
#include <memory>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "argonaut/audio/block.hpp"

namespace argonaut::audio {

/// Thrown for any file that cannot be read or written as audio. what() names the file and the
/// reason, e.g. "noise.wav: File contains data in an unknown format."
class FileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class SampleFormat { pcm_8, pcm_16, pcm_24, pcm_32, float_32 };
enum class Container { wav, flac };

/// Reads a whole file into planar float32. "-" reads standard input (as FileReader does).
/// @throws FileError if the file is missing, not audio, or truncated (FileReader gives the
/// frames of a truncated file).
[[nodiscard]] Buffer read_file(const std::filesystem::path& path);

/// The container write_file() writes for `path`: .wav or .wave → WAV, .flac → FLAC (any case),
/// "-" → WAV on standard output; std::nullopt for any other name, which write_file() refuses.
[[nodiscard]] std::optional<Container> container_for(const std::filesystem::path& path);

/// Writes planar float32 to a file; "-" writes WAV to standard output. Samples are clipped to
/// [-1, 1] for PCM formats. The container is taken from the name (container_for()).
/// @throws FileError on any failure (a name it cannot write, unwritable path, empty buffer,
/// rate <= 0).
void write_file(const std::filesystem::path& path, const Buffer& buffer,
                SampleFormat format = SampleFormat::pcm_16);

/// Parses a whole WAV/FLAC/... file held in memory (libsndfile virtual I/O). `name` is used in
/// error messages only. Never crashes on garbage: used by the fuzz target.
/// @throws FileError as read_file().
[[nodiscard]] Buffer read_memory(std::span<const std::byte> bytes, std::string_view name);

/// Encodes a buffer in memory (the bytes a file of that container and format would hold).
/// @throws FileError as write_file().
[[nodiscard]] std::vector<std::byte> write_memory(const Buffer& buffer, Container container,
                                                  SampleFormat format = SampleFormat::pcm_16);

/// A byte stream that a FileReader decodes as it arrives: a pipe, a socket, or memory in tests.
/// What a blocking read of a stream (standard input, a pipe) does when a signal interrupts it
/// (EINTR): by default it is retried; a program that stops on Ctrl-C sets a check here, and when
/// it returns true the stream ends at that point, as if its writer had closed it, so that what
/// was decoded is delivered and the program can finish cleanly. Called from the reading thread,
/// never from the signal handler; may be set at any time (nullptr: retry again).
void set_stream_interrupt_check(bool (*stop_requested)() noexcept) noexcept;

class ByteSource {
 public:
  virtual ~ByteSource() = default;
  /// Fills up to out.size() bytes and returns how many; 0 only at the end of the stream. May
  /// block until bytes arrive. @throws FileError on a read error.
  virtual std::size_t read(std::span<std::byte> out) = 0;
};

/// Streaming reader: a block source over a file or a stream, decoding as the bytes arrive with
/// constant memory (libsndfile over virtual I/O). A path that is a regular file is read with
/// seeks; "-" (standard input) and any other path (a pipe, /dev/zero, a device) are read as a
/// stream, front to back, never more than kMaxHeaderBytes ahead of the audio.
///
/// Damaged ends are not errors: a file or stream that ends before the length its header states
/// gives the frames that are there, then read() returns nullptr and truncated() is true with a
/// warning() saying what was missing. Streaming headers (the WAV data length 0, 0x7ffff000 or
/// 0xffffffff that sox, arecord and ffmpeg write to a pipe) mean "until the end of the input":
/// they are read to the end, past 4 GB, and are not truncation.
class FileReader {
 public:
  /// Bytes an input may hold before its audio starts (the header); past them it is not audio.
  static constexpr std::size_t kMaxHeaderBytes = std::size_t{2} << 20;

  /// @throws FileError if the file is missing, unreadable or not audio (nothing decodable in its
  /// header, or no header within kMaxHeaderBytes).
  explicit FileReader(const std::filesystem::path& path);
  /// Reads `source` as a stream; `name` is used in messages. @throws FileError as above.
  FileReader(std::unique_ptr<ByteSource> source, std::string name);
  ~FileReader();
  FileReader(const FileReader&) = delete;
  FileReader& operator=(const FileReader&) = delete;

  [[nodiscard]] double sample_rate_hz() const noexcept;
  [[nodiscard]] std::size_t channels() const noexcept;
  /// Total frames when a seekable file states it, else 0 (streams, streaming headers).
  [[nodiscard]] std::size_t frames() const noexcept;
  /// The input is read as a stream (no seeks, length unknown until its end).
  [[nodiscard]] bool is_stream() const noexcept;

  /// Reads up to max_frames (fewer only at the end); returns nullptr at the end of the audio.
  /// The view is valid until the next call. @throws FileError on a read error of the device
  /// or pipe (never returns silently short data).
  const BlockView* read(std::size_t max_frames);

  /// The audio ended before the length its header states (a cut file, a broken pipe, a corrupt
  /// FLAC frame): every frame before the damage was delivered. Known from the open for seekable
  /// files, else once read() has returned nullptr.
  [[nodiscard]] bool truncated() const noexcept;
  /// Empty, or a sentence about the input's damage, e.g. "truncated: 33593 of 48000 frames".
  [[nodiscard]] const std::string& warning() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Streaming writer: writes a file block by block, so that long outputs never sit in memory.
/// "-" writes WAV to standard output; as a pipe cannot seek back to patch the header, the
/// total length must be given up front (`total_frames`) and exactly that many frames written.
class FileWriter {
 public:
  /// @throws FileError for an unwritable path, a bad rate or channel count, or a format the
  /// container cannot hold; for "-" also when total_frames is 0 or too long for a WAV header.
  FileWriter(const std::filesystem::path& path, std::size_t channels, double sample_rate_hz,
             SampleFormat format = SampleFormat::pcm_16, std::size_t total_frames = 0);
  ~FileWriter();
  FileWriter(const FileWriter&) = delete;
  FileWriter& operator=(const FileWriter&) = delete;

  /// Appends the block (its channel count must match). @throws FileError on a write failure.
  void write(const BlockView& block);
  /// Finishes the file (header, flush). @throws FileError on failure, and for "-" when fewer
  /// or more frames than announced were written. The destructor closes without throwing.
  void close();
  [[nodiscard]] std::size_t frames_written() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace argonaut::audio
