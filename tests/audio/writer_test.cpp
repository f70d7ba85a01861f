// The streaming writer: block by block to a file or to standard output, byte-compatible with
// the whole-buffer writer, and every misuse a FileError.
#include <fcntl.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <random>

#include <argonaut/audio/file.hpp>

using namespace argonaut::audio;
namespace fs = std::filesystem;

namespace {
Buffer noise(std::size_t channels, std::size_t frames, double rate, unsigned seed) {
  Buffer b(channels, frames, rate);
  std::mt19937 rng(seed);
  for (auto& c : b.channel)
    for (auto& x : c) x = static_cast<float>(static_cast<int>(rng() % 2001) - 1000) / 1000.0f;
  return b;
}
void write_blocks(FileWriter& w, const Buffer& b, std::size_t block) {
  BlockCutter cut(b);
  while (const BlockView* v = cut.next(block)) w.write(*v);
}
fs::path temp(const char* name) { return fs::temp_directory_path() / name; }
}  // namespace

TEST(FileWriter, FileMatchesWholeWriteForEveryFormat) {
  const Buffer in = noise(2, 10007, 16000, 3);
  for (auto format : {SampleFormat::pcm_8, SampleFormat::pcm_16, SampleFormat::pcm_24,
                      SampleFormat::pcm_32, SampleFormat::float_32}) {
    const fs::path a = temp("writer_a.wav"), b = temp("writer_b.wav");
    write_file(a, in, format);
    FileWriter w(b, 2, 16000, format);
    write_blocks(w, in, 999);
    w.close();
    EXPECT_EQ(w.frames_written(), in.frames());
    EXPECT_EQ(read_file(a).channel, read_file(b).channel) << static_cast<int>(format);
  }
}

TEST(FileWriter, StandardOutputIsAWavWithTheAnnouncedLength) {
  const Buffer in = noise(1, 4800, 48000, 4);
  for (auto format : {SampleFormat::pcm_8, SampleFormat::pcm_16, SampleFormat::pcm_24,
                      SampleFormat::pcm_32, SampleFormat::float_32}) {
    const fs::path q = temp("writer_stdout.wav"), ref = temp("writer_ref.wav");
    write_file(ref, in, format);
    std::fflush(stdout);
    const int saved = ::dup(STDOUT_FILENO);
    const int fd = ::open(q.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(fd, STDOUT_FILENO);
    ::close(fd);
    {
      FileWriter w("-", 1, 48000, format, in.frames());
      write_blocks(w, in, 1000);
      w.close();
    }
    ::dup2(saved, STDOUT_FILENO);
    ::close(saved);
    const Buffer back = read_file(q);
    EXPECT_EQ(back.frames(), in.frames());
    EXPECT_EQ(back.channel, read_file(ref).channel) << static_cast<int>(format);
  }
}

TEST(FileWriter, MisuseIsAFileError) {
  EXPECT_THROW(FileWriter("/nonexistent-dir/x.wav", 1, 16000), FileError);
  EXPECT_THROW(FileWriter(temp("w.wav"), 0, 16000), FileError);
  EXPECT_THROW(FileWriter(temp("w.mp3"), 1, 16000), FileError);
  EXPECT_THROW(FileWriter(temp("w.wav"), 1, 0), FileError);
  EXPECT_THROW(FileWriter(temp("w.flac"), 1, 16000, SampleFormat::float_32), FileError);
  EXPECT_THROW(FileWriter("-", 1, 16000, SampleFormat::pcm_16, 0), FileError);
  EXPECT_THROW(FileWriter("-", 1, 16000, SampleFormat::pcm_16, std::size_t{1} << 31), FileError);
  FileWriter w(temp("w.wav"), 2, 16000);
  const Buffer mono = noise(1, 10, 16000, 5);
  BlockCutter cut(mono);
  EXPECT_THROW(w.write(*cut.next(10)), FileError);
}
