// Audio files through libsndfile: WAV (8/16/24/32-bit PCM and float), FLAC, any channel count.
#pragma once

#include <cstddef>
#include <filesystem>
#include <memory>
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

/// Reads a whole file into planar float32. "-" reads WAV from standard input.
/// @throws FileError if the file is missing, truncated in its header, or not audio.
[[nodiscard]] Buffer read_file(const std::filesystem::path& path);

/// Writes planar float32 to a file; "-" writes WAV to standard output. Samples are clipped to
/// [-1, 1] for PCM formats. The container is taken from the extension (.flac → FLAC, else WAV).
/// @throws FileError on any failure (unwritable path, empty buffer, rate <= 0).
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

/// Streaming reader: reads a file block by block without loading it whole (for long recordings).
class FileReader {
 public:
  /// @throws FileError as read_file().
  explicit FileReader(const std::filesystem::path& path);
  ~FileReader();
  FileReader(const FileReader&) = delete;
  FileReader& operator=(const FileReader&) = delete;

  [[nodiscard]] double sample_rate_hz() const noexcept;
  [[nodiscard]] std::size_t channels() const noexcept;
  /// Total frames when the file states it (seekable files), else 0.
  [[nodiscard]] std::size_t frames() const noexcept;

  /// Reads up to max_frames; returns nullptr at the end of the file. The view is valid until the
  /// next call. A read error mid-file throws FileError (never returns silently short data).
  const BlockView* read(std::size_t max_frames);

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
