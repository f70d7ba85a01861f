// Files: round trips for every format and channel count, streaming, stdin/stdout, bad files.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <unistd.h>
#include <argonaut/audio/file.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <tuple>

namespace fs = std::filesystem;
using namespace argonaut::audio;

namespace {

fs::path temp_dir() {
  const fs::path dir =
      fs::temp_directory_path() / ("argonaut_file_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  // One folder per test process (ctest runs each test in its own), removed when it exits.
  static const struct Remove {
    fs::path path;
    ~Remove() {
      std::error_code ignored;
      fs::remove_all(path, ignored);
    }
  } remove{dir};
  return dir;
}

Buffer random_buffer(std::size_t channels, std::size_t frames, double rate, std::uint64_t seed) {
  Buffer b(channels, frames, rate);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  for (auto& c : b.channel)
    for (float& v : c) v = u(rng);
  b.channel[0][0] = 1.0f;  // full scale clips to the largest code
  b.channel[0][1] = -1.0f;
  return b;
}

double lsb(SampleFormat f) {
  switch (f) {
    case SampleFormat::pcm_8:
      return 1.0 / 128;
    case SampleFormat::pcm_16:
      return 1.0 / 32768;
    case SampleFormat::pcm_24:
      return 1.0 / 8388608;
    case SampleFormat::pcm_32:
      return 1.0 / 2147483648.0;
    case SampleFormat::float_32:
      return 0;
  }
  return 0;
}

void write_bytes(const fs::path& p, const std::vector<std::byte>& bytes) {
  std::ofstream f(p, std::ios::binary);
  f.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

std::vector<std::byte> read_bytes(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::vector<char> c((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  std::vector<std::byte> b(c.size());
  std::memcpy(b.data(), c.data(), c.size());
  return b;
}

// Expects FileError whose message names `name` and contains `reason`.
template <typename F>
void expect_file_error(F&& f, const std::string& name, const std::string& reason) {
  try {
    f();
    ADD_FAILURE() << "no FileError for " << name;
  } catch (const FileError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(name), std::string::npos) << what;
    EXPECT_NE(what.find(reason), std::string::npos) << what;
  }
}

}  // namespace

class RoundTrip
    : public ::testing::TestWithParam<std::tuple<Container, SampleFormat, std::size_t>> {};

TEST_P(RoundTrip, SamplesRateAndChannelsSurvive) {
  const auto [container, format, channels] = GetParam();
  const Buffer in = random_buffer(channels, 1500, 44100, 7 + channels);
  const fs::path p =
      temp_dir() / ("rt_" + std::to_string(static_cast<int>(format)) + "_" +
                    std::to_string(channels) + (container == Container::flac ? ".flac" : ".wav"));
  write_file(p, in, format);
  const Buffer out = read_file(p);
  ASSERT_EQ(out.channels(), channels);
  ASSERT_EQ(out.frames(), in.frames());
  EXPECT_EQ(out.sample_rate_hz, 44100);
  // PCM: rounded to the nearest code on a 2^(bits-1) scale, the top code clipping at 1 - 1 LSB.
  const double q = lsb(format);
  double worst = 0;
  for (std::size_t c = 0; c < channels; ++c)
    for (std::size_t i = 0; i < in.frames(); ++i) {
      const double v = in.channel[c][i];
      const double expect = q == 0 ? v : std::clamp(std::nearbyint(v / q), -1 / q, 1 / q - 1) * q;
      worst = std::max(worst, std::abs(out.channel[c][i] - expect));
    }
  EXPECT_LE(worst, 1e-7);
  EXPECT_NEAR(out.channel[0][0], 1.0 - lsb(format), 1e-6);
  EXPECT_NEAR(out.channel[0][1], -1.0, 1e-6);
  // The in-memory encoder gives the same bytes a file would hold.
  EXPECT_EQ(read_memory(write_memory(in, container, format), "mem").channel, out.channel);
}

INSTANTIATE_TEST_SUITE_P(
    Wav, RoundTrip,
    ::testing::Combine(::testing::Values(Container::wav),
                       ::testing::Values(SampleFormat::pcm_8, SampleFormat::pcm_16,
                                         SampleFormat::pcm_24, SampleFormat::pcm_32,
                                         SampleFormat::float_32),
                       ::testing::Values(1, 2, 8)));
INSTANTIATE_TEST_SUITE_P(Flac, RoundTrip,
                         ::testing::Combine(::testing::Values(Container::flac),
                                            ::testing::Values(SampleFormat::pcm_8,
                                                              SampleFormat::pcm_16,
                                                              SampleFormat::pcm_24),
                                            ::testing::Values(1, 2, 8)));

TEST(File, FlacRejectsFloatAndPcm32) {
  const Buffer in = random_buffer(1, 100, 16000, 1);
  const fs::path p = temp_dir() / "bad.flac";
  expect_file_error([&] { write_file(p, in, SampleFormat::float_32); }, "bad.flac", "unsupported");
  expect_file_error([&] { write_file(p, in, SampleFormat::pcm_32); }, "bad.flac", "unsupported");
}

TEST(File, WriteRejectsEmptyBufferAndBadRate) {
  const fs::path p = temp_dir() / "empty_out.wav";
  expect_file_error([&] { write_file(p, Buffer{}); }, "empty_out.wav", "empty");
  Buffer b = random_buffer(1, 10, 0, 1);
  expect_file_error([&] { write_file(p, b); }, "empty_out.wav", "sample rate");
  expect_file_error([&] { write_file("/nonexistent_dir/x.wav", random_buffer(1, 10, 8000, 1)); },
                    "/nonexistent_dir/x.wav", "cannot open");
}

TEST(File, StreamingReaderMatchesWholeRead) {
  const Buffer in = random_buffer(3, 10007, 48000, 3);
  const fs::path p = temp_dir() / "stream.wav";
  write_file(p, in, SampleFormat::float_32);
  FileReader r(p);
  EXPECT_EQ(r.channels(), 3u);
  EXPECT_EQ(r.frames(), 10007u);
  EXPECT_EQ(r.sample_rate_hz(), 48000);
  std::size_t pos = 0;
  while (const BlockView* v = r.read(1000)) {
    EXPECT_EQ(v->first_frame, static_cast<std::int64_t>(pos));
    EXPECT_FALSE(v->has_t0);
    for (std::size_t c = 0; c < 3; ++c)
      for (std::size_t i = 0; i < v->frames; ++i)
        ASSERT_EQ(v->channel[c][i], in.channel[c][pos + i]);
    pos += v->frames;
  }
  EXPECT_EQ(pos, in.frames());
}

TEST(File, StdinSeekableAndPipeAndStdout) {
  const Buffer in = random_buffer(2, 3000, 16000, 9);
  const fs::path p = temp_dir() / "stdin.wav";
  write_file(p, in, SampleFormat::pcm_16);
  const Buffer expect = read_file(p);
  const int saved = ::dup(STDIN_FILENO);
  // Seekable: a regular file on fd 0.
  const int fd = ::open(p.c_str(), O_RDONLY);
  ASSERT_GE(fd, 0);
  ::dup2(fd, STDIN_FILENO);
  ::close(fd);
  const Buffer a = read_file("-");
  // A pipe: read into memory, then parsed through virtual I/O.
  const auto bytes = read_bytes(p);
  ASSERT_LT(bytes.size(), 60000u);  // fits in the pipe buffer, so no writer thread is needed
  int pipefd[2];
  ASSERT_EQ(::pipe(pipefd), 0);
  ASSERT_EQ(::write(pipefd[1], bytes.data(), bytes.size()), static_cast<ssize_t>(bytes.size()));
  ::close(pipefd[1]);
  ::dup2(pipefd[0], STDIN_FILENO);
  ::close(pipefd[0]);
  const Buffer b = read_file("-");
  // An empty pipe.
  ASSERT_EQ(::pipe(pipefd), 0);
  ::close(pipefd[1]);
  ::dup2(pipefd[0], STDIN_FILENO);
  ::close(pipefd[0]);
  expect_file_error([] { (void)read_file("-"); }, "-", "empty");
  ::dup2(saved, STDIN_FILENO);
  ::close(saved);
  EXPECT_EQ(a.channel, expect.channel);
  EXPECT_EQ(b.channel, expect.channel);

  // stdout: a WAV stream on fd 1.
  const fs::path q = temp_dir() / "stdout.wav";
  std::fflush(stdout);
  const int saved_out = ::dup(STDOUT_FILENO);
  const int out_fd = ::open(q.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  ::dup2(out_fd, STDOUT_FILENO);
  ::close(out_fd);
  write_file("-", in, SampleFormat::pcm_16);
  ::dup2(saved_out, STDOUT_FILENO);
  ::close(saved_out);
  EXPECT_EQ(read_file(q).channel, expect.channel);
}

TEST(File, BadFilesNameTheFileAndTheReason) {
  const fs::path dir = temp_dir();
  expect_file_error([&] { (void)read_file(dir / "missing.wav"); }, "missing.wav", "no such file");
  expect_file_error([&] { FileReader r(dir / "missing.wav"); }, "missing.wav", "no such file");

  write_bytes(dir / "empty.wav", {});
  expect_file_error([&] { (void)read_file(dir / "empty.wav"); }, "empty.wav", "empty");

  const Buffer in = random_buffer(1, 4000, 8000, 5);
  const auto good = write_memory(in, Container::wav, SampleFormat::pcm_16);
  write_bytes(dir / "short_header.wav", {good.begin(), good.begin() + 20});
  expect_file_error([&] { (void)read_file(dir / "short_header.wav"); }, "short_header.wav",
                    "not a readable audio file");

  write_bytes(dir / "short_data.wav", {good.begin(), good.begin() + 44 + 200});
  expect_file_error([&] { (void)read_file(dir / "short_data.wav"); }, "short_data.wav",
                    "truncated");
  {  // The streaming reader gives the frames that are there and says the rest is missing.
    FileReader r(dir / "short_data.wav");
    EXPECT_TRUE(r.truncated());
    std::size_t got = 0;
    while (const BlockView* v = r.read(256)) got += v->frames;
    EXPECT_EQ(got, 100u);
    EXPECT_TRUE(r.truncated());
    EXPECT_NE(r.warning().find("truncated"), std::string::npos) << r.warning();
  }

  // Trailing bytes after the data chunk (RIFF size smaller than the file) are not truncation.
  auto padded = good;
  padded.resize(good.size() + 100, std::byte{0});
  write_bytes(dir / "padded.wav", padded);
  EXPECT_EQ(read_file(dir / "padded.wav").frames(), 4000u);

  std::vector<std::byte> garbage(4096);
  std::mt19937_64 rng(42);
  for (auto& b : garbage) b = static_cast<std::byte>(rng() & 0xff);
  write_bytes(dir / "garbage.wav", garbage);
  expect_file_error([&] { (void)read_file(dir / "garbage.wav"); }, "garbage.wav",
                    "not a readable audio file");

  { std::ofstream(dir / "notes.txt") << "This is a text file, not audio.\nSecond line.\n"; }
  expect_file_error([&] { (void)read_file(dir / "notes.txt"); }, "notes.txt",
                    "not a readable audio file");

  expect_file_error([&] { (void)read_file(dir); }, dir.string(), "directory");

  const auto flac = write_memory(in, Container::flac, SampleFormat::pcm_16);
  expect_file_error([&] { (void)read_memory(std::span(flac).first(flac.size() / 2), "half.flac"); },
                    "half.flac", "truncated");
  expect_file_error([&] { (void)read_memory({}, "nothing"); }, "nothing", "empty");
}

// Writes the fuzz seeds (tiny WAV/FLAC files of every format) when ARGONAUT_FUZZ_SEEDS_DIR is
// set: ARGONAUT_FUZZ_SEEDS_DIR=tests/fuzz/seeds/fuzz_wav build/release/tests/audio/audio_test
// --gtest_filter=FuzzSeeds.*  Without the variable it checks that the seeds parse.
TEST(FuzzSeeds, WriteOrCheck) {
  const char* dir = std::getenv("ARGONAUT_FUZZ_SEEDS_DIR");
  int index = 0;
  for (Container container : {Container::wav, Container::flac})
    for (SampleFormat format : {SampleFormat::pcm_8, SampleFormat::pcm_16, SampleFormat::pcm_24,
                                SampleFormat::pcm_32, SampleFormat::float_32}) {
      if (container == Container::flac &&
          (format == SampleFormat::pcm_32 || format == SampleFormat::float_32))
        continue;
      const std::size_t channels = 1 + static_cast<std::size_t>(index % 3);
      const Buffer b = random_buffer(channels, 24, 8000, static_cast<std::uint64_t>(index));
      const auto bytes = write_memory(b, container, format);
      EXPECT_EQ(read_memory(bytes, "seed").frames(), 24u);
      if (dir) {
        fs::create_directories(dir);
        write_bytes(fs::path(dir) / ("seed_" + std::to_string(index) +
                                     (container == Container::flac ? ".flac" : ".wav")),
                    bytes);
      }
      ++index;
    }
  // A streaming header (data length 0, as written to a pipe) and a cut file: the stream paths.
  auto streaming = write_memory(random_buffer(2, 24, 8000, 99), Container::wav, SampleFormat::pcm_16);
  for (std::size_t i = 12; i + 8 <= streaming.size(); ++i)
    if (std::memcmp(streaming.data() + i, "data", 4) == 0)
      std::fill(streaming.begin() + static_cast<std::ptrdiff_t>(i + 4),
                streaming.begin() + static_cast<std::ptrdiff_t>(i + 8), std::byte{0});
  EXPECT_EQ(read_memory(streaming, "seed").frames(), 24u);
  if (dir) {
    write_bytes(fs::path(dir) / "seed_streaming.wav", streaming);
    write_bytes(fs::path(dir) / "seed_cut.wav",
                {streaming.begin(), streaming.end() - 31});
  }
}

// ---- Streams and damaged ends ---------------------------------------------------------------

namespace {

// A stream over memory, handed out in pieces of `piece` bytes (1 exercises every boundary),
// then `tail` (zeros, random bytes or nothing) for `tail_bytes` more bytes. Counts what it gave.
class MemorySource final : public ByteSource {
 public:
  enum class Tail { none, zeros, random };
  MemorySource(std::vector<std::byte> bytes, std::size_t piece, Tail tail = Tail::none,
               std::size_t tail_bytes = 0, std::size_t* given = nullptr)
      : bytes_(std::move(bytes)), piece_(piece), tail_(tail), tail_left_(tail_bytes),
        given_(given) {}
  std::size_t read(std::span<std::byte> out) override {
    std::size_t n = std::min(out.size(), piece_);
    if (pos_ < bytes_.size()) {
      n = std::min(n, bytes_.size() - pos_);
      std::memcpy(out.data(), bytes_.data() + pos_, n);
      pos_ += n;
    } else {
      if (tail_ == Tail::none) return 0;
      n = std::min(n, tail_left_);
      for (std::size_t i = 0; i < n; ++i)
        out[i] = tail_ == Tail::zeros ? std::byte{0} : static_cast<std::byte>(rng_() & 0xff);
      tail_left_ -= n;
    }
    if (given_) *given_ += n;
    return n;
  }

 private:
  std::vector<std::byte> bytes_;
  std::size_t piece_, pos_ = 0;
  Tail tail_;
  std::size_t tail_left_;
  std::size_t* given_;
  std::mt19937_64 rng_{5};
};

class ThrowingSource final : public ByteSource {
 public:
  explicit ThrowingSource(std::vector<std::byte> head) : head_(std::move(head)) {}
  std::size_t read(std::span<std::byte> out) override {
    if (given_ >= head_.size()) throw FileError("pipe: read error: Input/output error");
    const std::size_t n = std::min(out.size(), head_.size() - given_);
    std::memcpy(out.data(), head_.data() + given_, n);
    given_ += n;
    return n;
  }

 private:
  std::vector<std::byte> head_;
  std::size_t given_ = 0;
};

struct ReadBack {
  Buffer audio;
  bool truncated = false;
  std::string warning;
};

ReadBack drain(FileReader& r, std::size_t block) {
  ReadBack out;
  out.audio = Buffer(r.channels(), 0, r.sample_rate_hz());
  while (const BlockView* v = r.read(block)) {
    EXPECT_EQ(v->first_frame, static_cast<std::int64_t>(out.audio.frames()));
    for (std::size_t c = 0; c < r.channels(); ++c)
      out.audio.channel[c].insert(out.audio.channel[c].end(), v->channel[c],
                                  v->channel[c] + v->frames);
  }
  out.truncated = r.truncated();
  out.warning = r.warning();
  return out;
}

ReadBack read_stream(std::vector<std::byte> bytes, std::size_t piece, std::size_t block = 1000) {
  FileReader r(std::make_unique<MemorySource>(std::move(bytes), piece), "stream");
  EXPECT_TRUE(r.is_stream());
  EXPECT_EQ(r.frames(), 0u);
  return drain(r, block);
}

ReadBack read_path(const fs::path& p, std::size_t block = 1000) {
  FileReader r(p);
  return drain(r, block);
}

void put_u32(std::vector<std::byte>& b, std::size_t at, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) b[at + static_cast<std::size_t>(i)] = static_cast<std::byte>(v >> (8 * i));
}

std::size_t find_chunk(const std::vector<std::byte>& b, const char* id) {
  for (std::size_t i = 12; i + 4 <= b.size(); ++i)
    if (std::memcmp(b.data() + i, id, 4) == 0) return i;
  return b.size();
}

}  // namespace

// sox, arecord and ffmpeg write a WAV to a pipe before they know its length: the data (and
// RIFF) length is 0, 0x7ffff000 or 0xffffffff. That means "to the end", in files and streams.
TEST(FileStream, StreamingHeadersAreReadToTheEnd) {
  const Buffer in = random_buffer(2, 5003, 16000, 11);
  const auto good = write_memory(in, Container::wav, SampleFormat::pcm_16);
  const Buffer expect = read_memory(good, "good");
  const std::size_t data = find_chunk(good, "data");
  ASSERT_LT(data, good.size());
  for (const std::uint32_t length : {0u, 0x7ffff000u, 0xffffffffu}) {
    SCOPED_TRACE(length);
    auto bytes = good;
    put_u32(bytes, 4, length);
    put_u32(bytes, data + 4, length);
    const fs::path p = temp_dir() / ("streaming_" + std::to_string(length) + ".wav");
    write_bytes(p, bytes);
    const ReadBack f = read_path(p);
    EXPECT_EQ(f.audio.channel, expect.channel);
    EXPECT_FALSE(f.truncated) << f.warning;
    EXPECT_EQ(read_file(p).channel, expect.channel);
    for (const std::size_t piece : {std::size_t{1}, std::size_t{7}, std::size_t{65536}}) {
      const ReadBack s = read_stream(bytes, piece, 333);
      EXPECT_EQ(s.audio.channel, expect.channel) << "piece " << piece;
      EXPECT_FALSE(s.truncated) << s.warning;
    }
  }
  // A stream with a real length stops there, whatever follows.
  auto trailing = good;
  trailing.resize(good.size() + 1000, std::byte{0x55});
  EXPECT_EQ(read_stream(trailing, 4096).audio.channel, expect.channel);
  // FLAC streams too.
  const auto flac = write_memory(in, Container::flac, SampleFormat::pcm_16);
  const ReadBack fl = read_stream(flac, 100);
  EXPECT_EQ(fl.audio.channel, expect.channel);
  EXPECT_FALSE(fl.truncated);
}

// A file cut at 70 %: the frames before the cut come out, then the reader says it was cut;
// read_file(), which promises the whole file, refuses it.
TEST(FileStream, TruncatedInputGivesWhatIsThere) {
  const Buffer in = random_buffer(1, 40000, 16000, 12);
  const auto good = write_memory(in, Container::wav, SampleFormat::pcm_16);
  const Buffer expect = read_memory(good, "good");
  const std::size_t data = find_chunk(good, "data") + 8;
  const std::size_t cut = good.size() * 7 / 10;
  const std::size_t frames = (cut - data) / 2;
  std::vector<std::byte> bytes(good.begin(), good.begin() + static_cast<std::ptrdiff_t>(cut));
  const fs::path p = temp_dir() / "cut70.wav";
  write_bytes(p, bytes);
  for (const ReadBack& r : {read_path(p), read_stream(bytes, 4096), read_stream(bytes, 3)}) {
    ASSERT_EQ(r.audio.frames(), frames);
    EXPECT_TRUE(std::equal(r.audio.channel[0].begin(), r.audio.channel[0].end(),
                           expect.channel[0].begin()));
    EXPECT_TRUE(r.truncated);
    EXPECT_NE(r.warning.find("truncated"), std::string::npos) << r.warning;
  }
  {
    FileReader r(p);  // a seekable file knows at the open
    EXPECT_TRUE(r.truncated());
    EXPECT_EQ(r.frames(), frames);
  }
  expect_file_error([&] { (void)read_file(p); }, "cut70.wav", "truncated");
  // A cut FLAC: the frames of its complete blocks, then truncated.
  const auto flac = write_memory(in, Container::flac, SampleFormat::pcm_16);
  std::vector<std::byte> half(flac.begin(), flac.begin() + static_cast<std::ptrdiff_t>(flac.size() * 7 / 10));
  const ReadBack fl = read_stream(half, 512);
  EXPECT_TRUE(fl.truncated);
  EXPECT_GT(fl.audio.frames(), 0u);
  EXPECT_LT(fl.audio.frames(), in.frames());
  EXPECT_TRUE(std::equal(fl.audio.channel[0].begin(), fl.audio.channel[0].end(),
                         expect.channel[0].begin()));
}

// What is not audio is refused after at most kMaxHeaderBytes, never read to its end.
TEST(FileStream, NonAudioStreamsAreRefusedPromptly) {
  for (const auto tail : {MemorySource::Tail::zeros, MemorySource::Tail::random}) {
    std::size_t given = 0;
    expect_file_error(
        [&] {
          FileReader r(std::make_unique<MemorySource>(std::vector<std::byte>{}, 65536, tail,
                                                      std::size_t{1} << 40, &given),
                       "endless");
        },
        "endless", "not");
    EXPECT_LE(given, FileReader::kMaxHeaderBytes);
  }
  // A WAV header whose data chunk starts past the limit (a huge chunk before it).
  const Buffer in = random_buffer(1, 100, 8000, 1);
  auto good = write_memory(in, Container::wav, SampleFormat::pcm_16);
  const std::size_t data = find_chunk(good, "data");
  std::vector<std::byte> junk(8 + FileReader::kMaxHeaderBytes, std::byte{0});
  std::memcpy(junk.data(), "junk", 4);
  put_u32(junk, 4, static_cast<std::uint32_t>(FileReader::kMaxHeaderBytes));
  good.insert(good.begin() + static_cast<std::ptrdiff_t>(data), junk.begin(), junk.end());
  put_u32(good, 4, static_cast<std::uint32_t>(good.size() - 8));
  std::size_t given = 0;
  expect_file_error(
      [&] {
        FileReader r(std::make_unique<MemorySource>(good, 65536, MemorySource::Tail::zeros,
                                                    std::size_t{1} << 40, &given),
                     "late");
        while (r.read(4096)) {
        }
      },
      "late", "not");
  EXPECT_LE(given, FileReader::kMaxHeaderBytes + 65536);
  // The empty stream, and a stream that fails.
  expect_file_error([] { FileReader r(std::make_unique<MemorySource>(std::vector<std::byte>{}, 1), "none"); },
                    "none", "empty");
  const auto wav = write_memory(random_buffer(1, 5000, 8000, 2), Container::wav, SampleFormat::pcm_16);
  expect_file_error(
      [&] {
        FileReader r(std::make_unique<ThrowingSource>(
                         std::vector<std::byte>(wav.begin(), wav.begin() + 3000)),
                     "pipe");
        while (r.read(256)) {
        }
      },
      "pipe", "read error");
}

TEST(FileStream, WriteRefusesNamesItCannotWrite) {
  EXPECT_EQ(container_for("a.wav"), Container::wav);
  EXPECT_EQ(container_for("A.WAVE"), Container::wav);
  EXPECT_EQ(container_for("b.FLAC"), Container::flac);
  EXPECT_EQ(container_for("-"), Container::wav);
  EXPECT_EQ(container_for("x.mp3"), std::nullopt);
  EXPECT_EQ(container_for("noext"), std::nullopt);
  const fs::path p = temp_dir() / "x.mp3";
  expect_file_error([&] { write_file(p, random_buffer(1, 10, 8000, 1)); }, "x.mp3", ".wav");
  EXPECT_FALSE(fs::exists(p));
}
