// Audio files through libsndfile. Every failure becomes a FileError naming the file and reason.
#include "argonaut/audio/file.hpp"

#include <sndfile.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <string>
#include <system_error>
#include <vector>

namespace argonaut::audio {
namespace {

// ---- Virtual I/O over memory (stdin, fuzzing, write to stdout) --------------------------------

struct MemoryIo {
  const std::byte* data = nullptr;        // read mode
  std::vector<std::byte>* out = nullptr;  // write mode
  sf_count_t size = 0;
  sf_count_t pos = 0;
};

sf_count_t mem_get_filelen(void* user) {
  return static_cast<MemoryIo*>(user)->size;
}

sf_count_t mem_seek(sf_count_t offset, int whence, void* user) {
  auto* m = static_cast<MemoryIo*>(user);
  sf_count_t base = 0;
  switch (whence) {
    case SEEK_SET:
      base = 0;
      break;
    case SEEK_CUR:
      base = m->pos;
      break;
    case SEEK_END:
      base = m->size;
      break;
    default:
      return -1;
  }
  const sf_count_t target = base + offset;
  if (target < 0) return -1;
  m->pos = target;  // beyond the end is allowed (reads return 0, writes extend)
  return m->pos;
}

sf_count_t mem_read(void* ptr, sf_count_t count, void* user) {
  auto* m = static_cast<MemoryIo*>(user);
  if (count <= 0 || m->pos >= m->size) return 0;
  const sf_count_t n = std::min(count, m->size - m->pos);
  const std::byte* src = m->out ? m->out->data() : m->data;
  std::memcpy(ptr, src + m->pos, static_cast<std::size_t>(n));
  m->pos += n;
  return n;
}

sf_count_t mem_write(const void* ptr, sf_count_t count, void* user) {
  auto* m = static_cast<MemoryIo*>(user);
  if (!m->out || count <= 0) return 0;
  const auto end = static_cast<std::size_t>(m->pos + count);
  if (m->out->size() < end) m->out->resize(end);
  std::memcpy(m->out->data() + m->pos, ptr, static_cast<std::size_t>(count));
  m->pos += count;
  m->size = std::max(m->size, m->pos);
  return count;
}

sf_count_t mem_tell(void* user) {
  return static_cast<MemoryIo*>(user)->pos;
}

SF_VIRTUAL_IO memory_vio() {
  SF_VIRTUAL_IO vio{};
  vio.get_filelen = mem_get_filelen;
  vio.seek = mem_seek;
  vio.read = mem_read;
  vio.write = mem_write;
  vio.tell = mem_tell;
  return vio;
}

// ---- Helpers ----------------------------------------------------------------------------------

[[noreturn]] void fail(std::string_view name, std::string_view reason) {
  throw FileError(std::string(name) + ": " + std::string(reason));
}

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::string log_of(SNDFILE* f) {
  std::vector<char> log(8192, '\0');
  sf_command(f, SFC_GET_LOG_INFO, log.data(), static_cast<int>(log.size() - 1));
  return std::string(log.data());
}

// A file whose header promises more audio than the file holds is truncated: libsndfile silently
// shortens the data chunk and notes it in its log as "data : <header> (should be <actual>)".
bool log_says_truncated(SNDFILE* f) {
  const std::string log = lower(log_of(f));
  std::size_t pos = 0;
  while (pos < log.size()) {
    const std::size_t eol = std::min(log.find('\n', pos), log.size());
    const std::string line = log.substr(pos, eol - pos);
    pos = eol + 1;
    if (line.rfind("data", 0) != 0) continue;
    const std::size_t colon = line.find(':'), should = line.find("(should be");
    if (colon == std::string::npos || should == std::string::npos) continue;
    const long long declared = std::atoll(line.c_str() + colon + 1);
    const long long actual = std::atoll(line.c_str() + should + 10);
    if (actual < declared) return true;
  }
  return log.find("truncat") != std::string::npos;
}

struct SndFile {
  SNDFILE* file = nullptr;
  SF_INFO info{};
  MemoryIo mem{};
  SF_VIRTUAL_IO vio = memory_vio();
  std::vector<std::byte> owned;  // stdin contents when read into memory
  std::string name;

  SndFile() = default;
  SndFile(const SndFile&) = delete;
  SndFile& operator=(const SndFile&) = delete;
  ~SndFile() {
    if (file) sf_close(file);
  }
};

void validate_open(SndFile& s) {
  if (!s.file) {
    const std::string why = sf_strerror(nullptr);
    if (s.mem.size == 0 && (s.mem.data || !s.owned.empty() || s.name == "-"))
      fail(s.name, "empty input (no bytes)");
    fail(s.name, "not a readable audio file (" + why + ")");
  }
  if (s.info.channels <= 0) fail(s.name, "no channels in the header");
  if (s.info.samplerate <= 0) fail(s.name, "invalid sample rate in the header");
  if (s.info.channels > 1024)
    fail(s.name, "unsupported channel count " + std::to_string(s.info.channels));
  if (log_says_truncated(s.file)) fail(s.name, "truncated (data shorter than the header says)");
}

void open_memory(SndFile& s, const std::byte* data, std::size_t size) {
  s.mem.data = data;
  s.mem.size = static_cast<sf_count_t>(size);
  s.mem.pos = 0;
  if (size == 0) fail(s.name, "empty input (no bytes)");
  s.file = sf_open_virtual(&s.vio, SFM_READ, &s.info, &s.mem);
  validate_open(s);
}

void open_path(SndFile& s, const std::filesystem::path& path) {
  s.name = path.string();
  if (s.name == "-") {
    struct stat st {};
    const bool seekable = fstat(STDIN_FILENO, &st) == 0 && S_ISREG(st.st_mode) &&
                          lseek(STDIN_FILENO, 0, SEEK_CUR) != -1;
    if (seekable) {
      if (st.st_size == 0) fail(s.name, "empty input (no bytes)");
      s.file = sf_open_fd(STDIN_FILENO, SFM_READ, &s.info, /*close_desc=*/0);
      validate_open(s);
      return;
    }
    // A pipe: read everything into memory, then parse it through virtual I/O.
    std::byte chunk[65536];
    for (;;) {
      const ssize_t n = ::read(STDIN_FILENO, chunk, sizeof chunk);
      if (n < 0 && errno == EINTR) continue;
      if (n < 0) fail(s.name, std::string("cannot read standard input: ") + std::strerror(errno));
      if (n == 0) break;
      s.owned.insert(s.owned.end(), chunk, chunk + n);
    }
    open_memory(s, s.owned.data(), s.owned.size());
    return;
  }
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(status)) fail(s.name, "no such file");
  if (std::filesystem::is_directory(status)) fail(s.name, "is a directory, not an audio file");
  if (std::filesystem::is_regular_file(status) && std::filesystem::file_size(path, ec) == 0 && !ec)
    fail(s.name, "empty file (0 bytes)");
  s.file = sf_open(s.name.c_str(), SFM_READ, &s.info);
  if (!s.file && access(s.name.c_str(), R_OK) != 0)
    fail(s.name, std::string("cannot open: ") + std::strerror(errno));
  validate_open(s);
}

Buffer read_all(SndFile& s) {
  const auto channels = static_cast<std::size_t>(s.info.channels);
  Buffer out;
  out.sample_rate_hz = s.info.samplerate;
  out.channel.assign(channels, {});
  // The header's frame count is a claim, not a fact (a 100-byte garbage FLAC can claim 2^30
  // frames): reserve at most 16 MiB of samples up front and let the vectors grow past that
  // only as real samples arrive.
  if (s.info.frames > 0 && channels > 0) {
    const std::size_t cap = (std::size_t{1} << 22) / channels;
    const std::size_t want = std::min(static_cast<std::size_t>(std::min<sf_count_t>(s.info.frames, sf_count_t{1} << 31)), cap);
    for (auto& c : out.channel) c.reserve(want);
  }
  constexpr std::size_t kChunk = 8192;
  std::vector<float> inter(kChunk * channels);
  for (;;) {
    const sf_count_t got = sf_readf_float(s.file, inter.data(), static_cast<sf_count_t>(kChunk));
    if (got <= 0) break;
    for (std::size_t c = 0; c < channels; ++c) {
      auto& dst = out.channel[c];
      for (sf_count_t i = 0; i < got; ++i)
        dst.push_back(inter[static_cast<std::size_t>(i) * channels + c]);
    }
  }
  if (const int err = sf_error(s.file); err != SF_ERR_NO_ERROR) {
    if (s.info.frames > 0 && out.frames() < static_cast<std::size_t>(s.info.frames))
      fail(s.name, "truncated or corrupt after " + std::to_string(out.frames()) + " of " +
                       std::to_string(s.info.frames) + " frames (" + sf_error_number(err) + ")");
    fail(s.name, std::string("read error (") + sf_error_number(err) + ")");
  }
  if (s.info.seekable && s.info.frames > 0 &&
      out.frames() < static_cast<std::size_t>(s.info.frames))
    fail(s.name, "truncated (" + std::to_string(out.frames()) + " of " +
                     std::to_string(s.info.frames) + " frames)");
  for (auto& c : out.channel)
    for (float& v : c)
      if (!std::isfinite(v)) v = 0.0f;  // float files may carry NaN/Inf: never pass them on
  return out;
}

int format_code(Container container, SampleFormat format, std::string_view name) {
  int major = container == Container::flac ? SF_FORMAT_FLAC : SF_FORMAT_WAV;
  int minor = 0;
  switch (format) {
    case SampleFormat::pcm_8:
      minor = container == Container::wav ? SF_FORMAT_PCM_U8 : SF_FORMAT_PCM_S8;
      break;
    case SampleFormat::pcm_16:
      minor = SF_FORMAT_PCM_16;
      break;
    case SampleFormat::pcm_24:
      minor = SF_FORMAT_PCM_24;
      break;
    case SampleFormat::pcm_32:
      minor = SF_FORMAT_PCM_32;
      break;
    case SampleFormat::float_32:
      minor = SF_FORMAT_FLOAT;
      break;
  }
  if (container == Container::flac &&
      (format == SampleFormat::pcm_32 || format == SampleFormat::float_32))
    fail(name, "unsupported: FLAC holds 8, 16 or 24-bit PCM only");
  return major | minor;
}

int bits_of(SampleFormat f) {
  switch (f) {
    case SampleFormat::pcm_8:
      return 8;
    case SampleFormat::pcm_16:
      return 16;
    case SampleFormat::pcm_24:
      return 24;
    case SampleFormat::pcm_32:
      return 32;
    case SampleFormat::float_32:
      return 0;
  }
  return 0;
}

// Writes through an opened SNDFILE. PCM is converted here (round to nearest on a 2^(bits-1)
// scale, the same scale libsndfile uses when it reads back), so round trips are exact to 1/2 LSB.
void write_samples(SNDFILE* f, const Buffer& buffer, SampleFormat format, std::string_view name) {
  const std::size_t channels = buffer.channels();
  const std::size_t frames = buffer.frames();
  constexpr std::size_t kChunk = 4096;
  const int bits = bits_of(format);
  std::vector<float> fl;
  std::vector<int> in;
  if (bits == 0)
    fl.resize(kChunk * channels);
  else
    in.resize(kChunk * channels);
  const double scale = bits ? std::ldexp(1.0, bits - 1) : 1.0;
  const double lo = -scale, hi = scale - 1.0;
  const int shift = 32 - bits;
  for (std::size_t pos = 0; pos < frames; pos += kChunk) {
    const std::size_t n = std::min(kChunk, frames - pos);
    for (std::size_t i = 0; i < n; ++i) {
      for (std::size_t c = 0; c < channels; ++c) {
        float v = buffer.channel[c][pos + i];
        if (!std::isfinite(v)) v = 0.0f;
        if (bits == 0) {
          fl[i * channels + c] = v;
        } else {
          const double q = std::clamp(std::nearbyint(static_cast<double>(v) * scale), lo, hi);
          const auto qi = static_cast<std::int64_t>(q);
          in[i * channels + c] =
              static_cast<int>(static_cast<std::uint32_t>(qi) << static_cast<unsigned>(shift));
        }
      }
    }
    const sf_count_t wrote = bits == 0 ? sf_writef_float(f, fl.data(), static_cast<sf_count_t>(n))
                                       : sf_writef_int(f, in.data(), static_cast<sf_count_t>(n));
    if (wrote != static_cast<sf_count_t>(n))
      fail(name, std::string("write failed (") + sf_strerror(f) + ")");
  }
}

void check_writable(const Buffer& buffer, std::string_view name) {
  if (buffer.channels() == 0 || buffer.frames() == 0) fail(name, "nothing to write (empty buffer)");
  if (!(buffer.sample_rate_hz > 0) || buffer.sample_rate_hz > 1e7)
    fail(name, "invalid sample rate " + std::to_string(buffer.sample_rate_hz));
  for (const auto& c : buffer.channel)
    if (c.size() != buffer.frames()) fail(name, "channels of unequal length");
}

SF_INFO info_for(const Buffer& buffer, Container container, SampleFormat format,
                 std::string_view name) {
  SF_INFO info{};
  info.samplerate = static_cast<int>(std::lround(buffer.sample_rate_hz));
  info.channels = static_cast<int>(buffer.channels());
  info.format = format_code(container, format, name);
  if (!sf_format_check(&info))
    fail(name,
         "unsupported format/channel combination (" + std::to_string(info.channels) + " channels)");
  return info;
}

}  // namespace

// ---- Public API -------------------------------------------------------------------------------

Buffer read_file(const std::filesystem::path& path) {
  SndFile s;
  open_path(s, path);
  return read_all(s);
}

Buffer read_memory(std::span<const std::byte> bytes, std::string_view name) {
  SndFile s;
  s.name = std::string(name);
  open_memory(s, bytes.data(), bytes.size());
  return read_all(s);
}

std::vector<std::byte> write_memory(const Buffer& buffer, Container container,
                                    SampleFormat format) {
  const std::string_view name = "<memory>";
  check_writable(buffer, name);
  SF_INFO info = info_for(buffer, container, format, name);
  std::vector<std::byte> bytes;
  MemoryIo mem{};
  mem.out = &bytes;
  SF_VIRTUAL_IO vio = memory_vio();
  SNDFILE* f = sf_open_virtual(&vio, SFM_WRITE, &info, &mem);
  if (!f) fail(name, std::string("cannot encode (") + sf_strerror(nullptr) + ")");
  try {
    write_samples(f, buffer, format, name);
  } catch (...) {
    sf_close(f);
    throw;
  }
  if (sf_close(f) != 0) fail(name, "cannot finish encoding");
  bytes.resize(static_cast<std::size_t>(mem.size));
  return bytes;
}

void write_file(const std::filesystem::path& path, const Buffer& buffer, SampleFormat format) {
  const std::string name = path.string();
  if (name == "-") {
    // WAV to a pipe cannot seek back to patch its header: encode in memory, then write it out.
    std::vector<std::byte> bytes;
    try {
      bytes = write_memory(buffer, Container::wav, format);
    } catch (const FileError& e) {
      const std::string what = e.what();
      fail(name, what.substr(what.find(": ") + 2));
    }
    std::size_t done = 0;
    while (done < bytes.size()) {
      const ssize_t n = ::write(STDOUT_FILENO, bytes.data() + done, bytes.size() - done);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) fail(name, std::string("cannot write standard output: ") + std::strerror(errno));
      done += static_cast<std::size_t>(n);
    }
    return;
  }
  check_writable(buffer, name);
  const Container container =
      lower(path.extension().string()) == ".flac" ? Container::flac : Container::wav;
  SF_INFO info = info_for(buffer, container, format, name);
  SNDFILE* f = sf_open(name.c_str(), SFM_WRITE, &info);
  if (!f) fail(name, std::string("cannot open for writing (") + sf_strerror(nullptr) + ")");
  try {
    write_samples(f, buffer, format, name);
  } catch (...) {
    sf_close(f);
    throw;
  }
  if (sf_close(f) != 0) fail(name, "cannot finish writing");
}

// ---- FileReader -------------------------------------------------------------------------------

struct FileReader::Impl {
  SndFile s;
  std::vector<float> interleaved;
  std::vector<std::vector<float>> planar;
  std::vector<const float*> pointers;
  BlockView view{};
  std::int64_t position = 0;
};

FileReader::FileReader(const std::filesystem::path& path) : impl_(std::make_unique<Impl>()) {
  open_path(impl_->s, path);
  const auto channels = static_cast<std::size_t>(impl_->s.info.channels);
  impl_->planar.assign(channels, {});
  impl_->pointers.assign(channels, nullptr);
}

FileReader::~FileReader() = default;

double FileReader::sample_rate_hz() const noexcept {
  return impl_->s.info.samplerate;
}
std::size_t FileReader::channels() const noexcept {
  return static_cast<std::size_t>(impl_->s.info.channels);
}
std::size_t FileReader::frames() const noexcept {
  return impl_->s.info.seekable && impl_->s.info.frames > 0
             ? static_cast<std::size_t>(impl_->s.info.frames)
             : 0;
}

const BlockView* FileReader::read(std::size_t max_frames) {
  Impl& m = *impl_;
  if (max_frames == 0) return nullptr;
  const std::size_t channels = m.planar.size();
  if (m.interleaved.size() < max_frames * channels) {
    m.interleaved.resize(max_frames * channels);
    for (auto& c : m.planar) c.resize(max_frames);
  }
  const sf_count_t got =
      sf_readf_float(m.s.file, m.interleaved.data(), static_cast<sf_count_t>(max_frames));
  if (const int err = sf_error(m.s.file); err != SF_ERR_NO_ERROR)
    fail(m.s.name, "truncated or corrupt after " + std::to_string(m.position) + " frames (" +
                       sf_error_number(err) + ")");
  if (got <= 0) {
    if (frames() > 0 && m.position < static_cast<std::int64_t>(frames()))
      fail(m.s.name, "truncated (" + std::to_string(m.position) + " of " +
                         std::to_string(frames()) + " frames)");
    return nullptr;
  }
  const auto n = static_cast<std::size_t>(got);
  for (std::size_t c = 0; c < channels; ++c) {
    float* dst = m.planar[c].data();
    for (std::size_t i = 0; i < n; ++i) {
      const float v = m.interleaved[i * channels + c];
      dst[i] = std::isfinite(v) ? v : 0.0f;
    }
    m.pointers[c] = dst;
  }
  m.view.channel = std::span<const float* const>(m.pointers.data(), m.pointers.size());
  m.view.frames = n;
  m.view.sample_rate_hz = m.s.info.samplerate;
  m.view.first_frame = m.position;
  m.position += static_cast<std::int64_t>(n);
  return &m.view;
}

// ---- FileWriter -------------------------------------------------------------------------------

namespace {
// Raw sample bytes to standard output (the WAV header went first, written by hand).
sf_count_t stdout_write(const void* ptr, sf_count_t count, void* user) {
  auto* written = static_cast<sf_count_t*>(user);
  const auto* p = static_cast<const std::byte*>(ptr);
  sf_count_t done = 0;
  while (done < count) {
    const ssize_t n = ::write(STDOUT_FILENO, p + done, static_cast<std::size_t>(count - done));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return done;
    done += n;
  }
  *written += done;
  return done;
}
sf_count_t stdout_tell(void* user) { return *static_cast<sf_count_t*>(user); }
sf_count_t stdout_len(void* user) { return *static_cast<sf_count_t*>(user); }
sf_count_t stdout_seek(sf_count_t, int, void* user) { return *static_cast<sf_count_t*>(user); }
sf_count_t stdout_read(void*, sf_count_t, void*) { return 0; }

void put_le(std::vector<std::uint8_t>& out, std::uint32_t v, int bytes) {
  for (int i = 0; i < bytes; ++i) out.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
}  // namespace

struct FileWriter::Impl {
  std::string name;
  SNDFILE* file = nullptr;
  SampleFormat format = SampleFormat::pcm_16;
  std::size_t channels = 0;
  bool to_stdout = false;
  std::size_t announced = 0;
  std::size_t written = 0;
  sf_count_t stdout_bytes = 0;
  SF_VIRTUAL_IO vio{};
  Buffer scratch;
};

FileWriter::FileWriter(const std::filesystem::path& path, std::size_t channels,
                       double sample_rate_hz, SampleFormat format, std::size_t total_frames)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.name = path.string();
  m.format = format;
  m.channels = channels;
  m.to_stdout = m.name == "-";
  m.announced = total_frames;
  if (channels == 0 || channels > 256) fail(m.name, "invalid channel count");
  if (!(sample_rate_hz > 0) || sample_rate_hz > 1e7)
    fail(m.name, "invalid sample rate " + std::to_string(sample_rate_hz));
  m.scratch = Buffer(channels, 0, sample_rate_hz);
  if (!m.to_stdout) {
    const Container container =
        lower(path.extension().string()) == ".flac" ? Container::flac : Container::wav;
    SF_INFO info{};
    info.samplerate = static_cast<int>(std::lround(sample_rate_hz));
    info.channels = static_cast<int>(channels);
    info.format = format_code(container, format, m.name);
    if (!sf_format_check(&info)) fail(m.name, "unsupported format/channel combination");
    m.file = sf_open(m.name.c_str(), SFM_WRITE, &info);
    if (!m.file)
      fail(m.name, std::string("cannot open for writing (") + sf_strerror(nullptr) + ")");
    return;
  }
  // Standard output: a canonical WAV header with the announced length, then raw samples.
  const int bits = bits_of(format);
  const std::uint32_t bytes_per_sample = bits ? static_cast<std::uint32_t>(bits / 8) : 4u;
  const std::uint64_t data_bytes = static_cast<std::uint64_t>(total_frames) * channels *
                                   bytes_per_sample;
  if (total_frames == 0) fail(m.name, "nothing to write (no frames announced)");
  if (data_bytes > 0xFFFFFFFFull - 64) fail(m.name, "too long for a WAV header (4 GiB)");
  const auto rate = static_cast<std::uint32_t>(std::lround(sample_rate_hz));
  const auto block_align = static_cast<std::uint32_t>(channels * bytes_per_sample);
  std::vector<std::uint8_t> h;
  const auto tag = [&h](const char* t) { h.insert(h.end(), t, t + 4); };
  tag("RIFF");
  put_le(h, static_cast<std::uint32_t>(36 + data_bytes), 4);
  tag("WAVE");
  tag("fmt ");
  put_le(h, 16, 4);
  put_le(h, bits ? 1u : 3u, 2);  // WAVE_FORMAT_PCM or WAVE_FORMAT_IEEE_FLOAT
  put_le(h, static_cast<std::uint32_t>(channels), 2);
  put_le(h, rate, 4);
  put_le(h, rate * block_align, 4);
  put_le(h, block_align, 2);
  put_le(h, bits ? static_cast<std::uint32_t>(bits) : 32u, 2);
  tag("data");
  put_le(h, static_cast<std::uint32_t>(data_bytes), 4);
  sf_count_t header_bytes = 0;
  if (stdout_write(h.data(), static_cast<sf_count_t>(h.size()), &header_bytes) !=
      static_cast<sf_count_t>(h.size()))
    fail(m.name, std::string("cannot write standard output: ") + std::strerror(errno));
  SF_INFO info{};
  info.samplerate = static_cast<int>(rate);
  info.channels = static_cast<int>(channels);
  int minor = SF_FORMAT_FLOAT;
  switch (format) {
    case SampleFormat::pcm_8: minor = SF_FORMAT_PCM_U8; break;
    case SampleFormat::pcm_16: minor = SF_FORMAT_PCM_16; break;
    case SampleFormat::pcm_24: minor = SF_FORMAT_PCM_24; break;
    case SampleFormat::pcm_32: minor = SF_FORMAT_PCM_32; break;
    case SampleFormat::float_32: minor = SF_FORMAT_FLOAT; break;
  }
  info.format = SF_FORMAT_RAW | minor | SF_ENDIAN_LITTLE;
  m.vio.get_filelen = stdout_len;
  m.vio.seek = stdout_seek;
  m.vio.read = stdout_read;
  m.vio.write = stdout_write;
  m.vio.tell = stdout_tell;
  m.file = sf_open_virtual(&m.vio, SFM_WRITE, &info, &m.stdout_bytes);
  if (!m.file) fail(m.name, std::string("cannot encode (") + sf_strerror(nullptr) + ")");
}

FileWriter::~FileWriter() {
  if (impl_ && impl_->file) sf_close(impl_->file);
}

void FileWriter::write(const BlockView& block) {
  Impl& m = *impl_;
  if (!m.file) fail(m.name, "write after close");
  if (block.channels() != m.channels) fail(m.name, "block has another channel count");
  if (m.to_stdout && m.written + block.frames > m.announced)
    fail(m.name, "more frames than announced for standard output");
  if (block.frames == 0) return;
  Buffer& b = m.scratch;
  for (std::size_t c = 0; c < m.channels; ++c) {
    const float* x = block.channel[c];
    b.channel[c].assign(x, x + block.frames);
  }
  write_samples(m.file, b, m.format, m.name);
  m.written += block.frames;
}

void FileWriter::close() {
  Impl& m = *impl_;
  if (!m.file) return;
  SNDFILE* f = m.file;
  m.file = nullptr;
  if (sf_close(f) != 0) fail(m.name, "cannot finish writing");
  if (m.to_stdout && m.written != m.announced)
    fail(m.name, "wrote " + std::to_string(m.written) + " frames of " +
                     std::to_string(m.announced) + " announced");
}

std::size_t FileWriter::frames_written() const noexcept { return impl_->written; }

}  // namespace argonaut::audio
