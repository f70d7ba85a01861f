// Audio files through libsndfile. Every failure becomes a FileError naming the file and reason.
#include "argonaut/audio/file.hpp"

#include <fcntl.h>
#include <sndfile.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <memory>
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
// Returns the two byte counts, or {0, 0} when the log shows no truncation.
std::pair<long long, long long> log_truncation(SNDFILE* f) {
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
    if (actual < declared) return {declared, actual};
  }
  if (log.find("truncat") != std::string::npos) return {1, 0};
  return {0, 0};
}

// ---- Inputs: what libsndfile's virtual I/O reads ----------------------------------------------
//
// Every input goes through virtual I/O, so that the reader sees each byte before libsndfile
// does. A seekable file or memory is presented as is. A stream (pipe, device, socket) is
// presented as a seekable file of unknown, huge length: the bytes read while the header is
// parsed are kept (at most kMaxHeaderBytes), seeks only move a cursor, and a read ahead of
// the bytes taken so far reads on (discarding once the header is parsed). A seek far past the
// header while it is parsed (libsndfile skipping the data chunk to look for chunks behind it)
// reads as the end of the input, so parsing ends without consuming the audio.

using StopCheck = bool (*)() noexcept;
std::atomic<StopCheck>& stream_interrupt_check() noexcept {
  static std::atomic<StopCheck> check{nullptr};
  return check;
}

class FdSource final : public ByteSource {
 public:
  FdSource(int fd, bool owned, std::string name) : fd_(fd), owned_(owned), name_(std::move(name)) {}
  ~FdSource() override {
    if (owned_) ::close(fd_);
  }
  FdSource(const FdSource&) = delete;
  FdSource& operator=(const FdSource&) = delete;
  std::size_t read(std::span<std::byte> out) override {
    for (;;) {
      const ssize_t n = ::read(fd_, out.data(), out.size());
      if (n < 0 && errno == EINTR) {
        const auto stop = stream_interrupt_check().load(std::memory_order_acquire);
        if (stop && stop()) return 0;  // asked to stop: the stream ends here
        continue;
      }
      if (n < 0) fail(name_, std::string("read error: ") + std::strerror(errno));
      return static_cast<std::size_t>(n);
    }
  }

 private:
  int fd_;
  bool owned_;
  std::string name_;
};

constexpr sf_count_t kStreamLength = sf_count_t{1} << 60;  // what a stream claims to hold
constexpr sf_count_t kMaxHeader = static_cast<sf_count_t>(FileReader::kMaxHeaderBytes);

struct Input {
  enum class Kind { memory, file, stream };
  Kind kind = Kind::memory;
  std::string name;
  const std::byte* data = nullptr;  // memory
  sf_count_t size = 0;              // memory
  int fd = -1;                      // file (pread at file_offset + position)
  bool own_fd = false;
  sf_count_t file_offset = 0;
  std::unique_ptr<ByteSource> source;  // stream
  std::vector<std::byte> prefix;       // stream: bytes [0, prefix.size()) while parsing
  std::vector<std::byte> scratch;      // stream: skipped bytes
  sf_count_t consumed = 0;             // stream: bytes taken from the source
  bool at_end = false;                 // stream: the source said end
  bool opening = true;                 // stream: the header is being parsed
  sf_count_t pos = 0;                  // libsndfile's position, relative to base
  sf_count_t base = 0;                 // absolute position presented as 0 (raw continuation)
  sf_count_t patch_at = -1;            // 4 bytes presented instead of the input's own
  std::array<std::byte, 4> patch{};
  std::string error;  // a read error inside a callback (exceptions cannot cross libsndfile)

  Input() = default;
  Input(const Input&) = delete;
  Input& operator=(const Input&) = delete;
  ~Input() {
    if (own_fd && fd >= 0) ::close(fd);
  }

  sf_count_t length() const {
    switch (kind) {
      case Kind::memory:
        return size - base;
      case Kind::file: {
        struct stat st {};
        if (fstat(fd, &st) != 0) return 0;
        return std::max<sf_count_t>(0, st.st_size - file_offset - base);
      }
      case Kind::stream:
        return kStreamLength;
    }
    return 0;
  }

  // One call to the source; false at its end or on an error.
  bool take(std::byte* dst, sf_count_t n, sf_count_t& got) {
    got = 0;
    if (at_end || n <= 0) return false;
    try {
      got = static_cast<sf_count_t>(source->read({dst, static_cast<std::size_t>(n)}));
    } catch (const std::exception& e) {
      error = e.what();
      at_end = true;
      return false;
    }
    if (got == 0) at_end = true;
    consumed += got;
    return got > 0;
  }

  sf_count_t stream_read(sf_count_t at, std::byte* dst, sf_count_t n) {
    sf_count_t done = 0;
    while (done < n) {
      const sf_count_t p = at + done;
      const auto held = static_cast<sf_count_t>(prefix.size());
      if (p < held) {  // kept from the header
        const sf_count_t k = std::min(n - done, held - p);
        std::memcpy(dst + done, prefix.data() + p, static_cast<std::size_t>(k));
        done += k;
        continue;
      }
      if (!opening && held > 0 && p >= held) {  // past the header: drop it
        prefix.clear();
        prefix.shrink_to_fit();
      }
      if (p < consumed) break;  // behind the stream: gone (libsndfile never asks)
      if (opening) {
        // Keep what is read while the header is parsed, up to the limit; past it the input
        // reads as ended (see above).
        if (p >= kMaxHeader) break;
        const sf_count_t want = std::min(kMaxHeader, p + (n - done)) - consumed;
        const std::size_t old = prefix.size();
        prefix.resize(old + static_cast<std::size_t>(want));
        sf_count_t got = 0;
        const bool more = take(prefix.data() + old, want, got);
        prefix.resize(old + static_cast<std::size_t>(got));
        if (!more) break;
        continue;
      }
      if (p > consumed) {  // skip forward
        if (scratch.empty()) scratch.resize(65536);
        sf_count_t got = 0;
        if (!take(scratch.data(), std::min<sf_count_t>(p - consumed, 65536), got)) break;
        continue;
      }
      sf_count_t got = 0;
      if (!take(dst + done, n - done, got)) break;
      done += got;
    }
    return done;
  }

  // Reads [at, at + n) of the input (absolute), with the patch applied.
  sf_count_t read_at(sf_count_t at, void* ptr, sf_count_t n) {
    if (n <= 0 || at < 0) return 0;
    auto* dst = static_cast<std::byte*>(ptr);
    sf_count_t got = 0;
    switch (kind) {
      case Kind::memory:
        if (at < size) {
          got = std::min(n, size - at);
          std::memcpy(dst, data + at, static_cast<std::size_t>(got));
        }
        break;
      case Kind::file:
        while (got < n) {
          const ssize_t k = ::pread(fd, dst + got, static_cast<std::size_t>(n - got),
                                    static_cast<off_t>(file_offset + at + got));
          if (k < 0 && errno == EINTR) continue;
          if (k < 0) error = std::string("read error: ") + std::strerror(errno);
          if (k <= 0) break;
          got += k;
        }
        break;
      case Kind::stream:
        got = stream_read(at, dst, n);
        break;
    }
    if (patch_at >= 0)
      for (sf_count_t i = 0; i < 4; ++i)
        if (patch_at + i >= at && patch_at + i < at + got)
          dst[patch_at + i - at] = patch[static_cast<std::size_t>(i)];
    return got;
  }
};

sf_count_t in_filelen(void* user) {
  return static_cast<Input*>(user)->length();
}
sf_count_t in_seek(sf_count_t offset, int whence, void* user) {
  auto* in = static_cast<Input*>(user);
  sf_count_t base = 0;
  switch (whence) {
    case SEEK_SET:
      break;
    case SEEK_CUR:
      base = in->pos;
      break;
    case SEEK_END:
      base = in->length();
      break;
    default:
      return -1;
  }
  if (offset > kStreamLength || base + offset < 0) return -1;
  in->pos = base + offset;
  return in->pos;
}
sf_count_t in_read(void* ptr, sf_count_t count, void* user) {
  auto* in = static_cast<Input*>(user);
  const sf_count_t got = in->read_at(in->base + in->pos, ptr, count);
  in->pos += got;
  return got;
}
sf_count_t in_write(const void*, sf_count_t, void*) {
  return 0;
}
sf_count_t in_tell(void* user) {
  return static_cast<Input*>(user)->pos;
}

SF_VIRTUAL_IO input_vio() {
  SF_VIRTUAL_IO vio{};
  vio.get_filelen = in_filelen;
  vio.seek = in_seek;
  vio.read = in_read;
  vio.write = in_write;
  vio.tell = in_tell;
  return vio;
}

// What the reader learns from a RIFF/RIFX header before libsndfile parses it.
struct WavProbe {
  bool wav = false;
  bool big_endian = false;
  bool has_data = false;
  sf_count_t data_offset = -1;  // first byte of the samples
  std::uint32_t declared = 0;   // the data chunk's stated length
  /// A streaming header: the writer did not know the length (0, or 0x7ffff000 and above).
  [[nodiscard]] bool streaming() const noexcept {
    return has_data && (declared == 0 || declared >= 0x7ffff000u);
  }
};

std::uint32_t u32(const std::byte* b, bool big) {
  const auto v = [&](int i) { return static_cast<std::uint32_t>(b[i]); };
  return big ? (v(0) << 24) | (v(1) << 16) | (v(2) << 8) | v(3)
             : (v(3) << 24) | (v(2) << 16) | (v(1) << 8) | v(0);
}

// Walks the chunks up to "data" (reading them, which keeps them for libsndfile when the input
// is a stream). A data length of 0 is presented to libsndfile as 0xffffffff, "unknown", which
// libsndfile reads to the end of the input; it would read 0 frames and take the samples for
// chunks.
WavProbe probe_wav(Input& in) {
  WavProbe w;
  std::byte h[12];
  if (in.read_at(0, h, 12) != 12) return w;
  const bool riff = std::memcmp(h, "RIFF", 4) == 0, rifx = std::memcmp(h, "RIFX", 4) == 0;
  if (!(riff || rifx) || std::memcmp(h + 8, "WAVE", 4) != 0) return w;
  w.wav = true;
  w.big_endian = rifx;
  sf_count_t at = 12;
  while (at + 8 <= kMaxHeader) {
    std::byte c[8];
    if (in.read_at(at, c, 8) != 8) return w;
    const std::uint32_t size = u32(c + 4, rifx);
    if (std::memcmp(c, "data", 4) == 0) {
      w.has_data = true;
      w.declared = size;
      w.data_offset = at + 8;
      if (size == 0) {
        in.patch_at = at + 4;
        in.patch.fill(std::byte{0xff});
      }
      return w;
    }
    at += 8 + static_cast<sf_count_t>(size) + (size & 1);
    if (at > kMaxHeader) return w;
    std::byte probe;  // read up to the next chunk so that a stream keeps it
    if (in.read_at(at - 1, &probe, 1) != 1) return w;
  }
  return w;
}

// Subtypes libsndfile can read as headerless data, for the raw continuation of a stream.
bool raw_readable(int format) {
  switch (format & SF_FORMAT_SUBMASK) {
    case SF_FORMAT_PCM_S8:
    case SF_FORMAT_PCM_U8:
    case SF_FORMAT_PCM_16:
    case SF_FORMAT_PCM_24:
    case SF_FORMAT_PCM_32:
    case SF_FORMAT_FLOAT:
    case SF_FORMAT_DOUBLE:
    case SF_FORMAT_ULAW:
    case SF_FORMAT_ALAW:
      return true;
    default:
      return false;
  }
}

// An open input: the bytes, libsndfile on them, and what was found wrong.
struct Decoder {
  Input in;
  SF_VIRTUAL_IO vio = input_vio();
  SNDFILE* file = nullptr;
  SF_INFO info{};
  WavProbe wav;
  std::int64_t position = 0;  // frames delivered
  bool ended = false;
  bool truncated = false;
  std::string warning;

  Decoder() = default;
  Decoder(const Decoder&) = delete;
  Decoder& operator=(const Decoder&) = delete;
  ~Decoder() {
    if (file) sf_close(file);
  }

  void open() {
    const std::string& name = in.name;
    if (in.kind == Input::Kind::memory && in.size == 0) fail(name, "empty input (no bytes)");
    wav = probe_wav(in);
    if (in.kind == Input::Kind::stream && in.consumed == 0 && in.at_end) {
      if (!in.error.empty()) fail(name, in.error);
      fail(name, "empty input (no bytes)");
    }
    info = SF_INFO{};
    file = sf_open_virtual(&vio, SFM_READ, &info, &in);
    if (!in.error.empty()) fail(name, in.error);
    if (!file) {
      const std::string why = sf_strerror(nullptr);
      if (in.kind == Input::Kind::stream && in.consumed >= kMaxHeader)
        fail(name, "not audio (no audio header in the first " +
                       std::to_string(kMaxHeader >> 20) + " MiB: " + why + ")");
      fail(name, "not a readable audio file (" + why + ")");
    }
    if (info.channels <= 0) fail(name, "no channels in the header");
    if (info.samplerate <= 0) fail(name, "invalid sample rate in the header");
    if (info.channels > 1024)
      fail(name, "unsupported channel count " + std::to_string(info.channels));
    if (in.kind != Input::Kind::stream && !wav.streaming()) {
      const auto [declared, actual] = log_truncation(file);
      if (declared > 0) {
        truncated = true;
        warning = "truncated: the header states " + std::to_string(declared) +
                  " bytes of audio, the file holds " + std::to_string(actual) + " (" +
                  std::to_string(info.frames) + " frames)";
      }
    }
    if (in.kind == Input::Kind::stream && wav.streaming() && raw_readable(info.format)) {
      // A streaming header's 32-bit length would end the stream after 2 or 4 GB: read the
      // samples from the data chunk on as headerless data, to the end of the stream.
      SF_INFO raw{};
      raw.samplerate = info.samplerate;
      raw.channels = info.channels;
      raw.format = SF_FORMAT_RAW | (info.format & SF_FORMAT_SUBMASK) |
                   (wav.big_endian ? SF_ENDIAN_BIG : SF_ENDIAN_LITTLE);
      if ((info.format & SF_FORMAT_SUBMASK) == SF_FORMAT_PCM_U8 ||
          (info.format & SF_FORMAT_SUBMASK) == SF_FORMAT_PCM_S8)
        raw.format = SF_FORMAT_RAW | (info.format & SF_FORMAT_SUBMASK);
      sf_close(file);
      file = nullptr;
      in.base = wav.data_offset;
      in.pos = 0;
      file = sf_open_virtual(&vio, SFM_READ, &raw, &in);
      if (!file) fail(name, std::string("cannot read the stream's samples (") +
                                sf_strerror(nullptr) + ")");
      raw.frames = 0;
      info = raw;
    }
    in.opening = false;
  }

  // Declared frames, or 0 when unknown (streaming headers). On a stream only a WAV data length
  // (read here) and a FLAC STREAMINFO count are trusted: libsndfile makes up a count from the
  // stream's claimed length for other containers (AU's "unknown" 0xffffffff, for one).
  [[nodiscard]] std::int64_t declared_frames() const {
    if (wav.streaming() || info.frames <= 0 || info.frames >= kStreamLength / 2) return 0;
    const int major = info.format & SF_FORMAT_TYPEMASK;
    if (in.kind == Input::Kind::stream && !wav.wav && major != SF_FORMAT_FLAC) return 0;
    return info.frames;
  }

  // Reads up to `frames` interleaved frames; 0 at the end (and then truncation is known).
  std::size_t read(float* interleaved, std::size_t frames) {
    if (ended || frames == 0) return 0;
    const sf_count_t got = sf_readf_float(file, interleaved, static_cast<sf_count_t>(frames));
    if (!in.error.empty()) fail(in.name, in.error);
    if (const int err = sf_error(file); err != SF_ERR_NO_ERROR) {
      ended = true;
      truncated = true;
      warning = "truncated or damaged after " + std::to_string(position + std::max<sf_count_t>(got, 0)) +
                " frames (" + sf_error_number(err) + "); the rest is not read";
    }
    if (got <= 0) {
      ended = true;
      const std::int64_t declared = declared_frames();
      if (!truncated && declared > 0 && position < declared) {
        truncated = true;
        warning = "truncated: " + std::to_string(position) + " of the " +
                  std::to_string(declared) + " frames the header states";
      }
      return 0;
    }
    position += got;
    return static_cast<std::size_t>(got);
  }
};

void open_path(Decoder& d, const std::filesystem::path& path) {
  Input& in = d.in;
  in.name = path.string();
  const std::string& name = in.name;
  int fd = -1;
  bool owned = false;
  if (name == "-") {
    fd = STDIN_FILENO;
  } else {
    std::error_code ec;
    const auto status = std::filesystem::status(path, ec);
    if (ec || !std::filesystem::exists(status)) fail(name, "no such file");
    if (std::filesystem::is_directory(status)) fail(name, "is a directory, not an audio file");
    fd = ::open(name.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) fail(name, std::string("cannot open: ") + std::strerror(errno));
    owned = true;
  }
  struct stat st {};
  const off_t here = fstat(fd, &st) == 0 && S_ISREG(st.st_mode) ? lseek(fd, 0, SEEK_CUR) : -1;
  if (here >= 0) {
    in.kind = Input::Kind::file;
    in.fd = fd;
    in.own_fd = owned;
    in.file_offset = here;
    if (st.st_size <= here) {
      fail(name, name == "-" ? "empty input (no bytes)" : "empty file (0 bytes)");
    }
  } else {
    in.kind = Input::Kind::stream;
    in.source = std::make_unique<FdSource>(fd, owned, name);
  }
  d.open();
}

Buffer read_all(Decoder& d) {
  const auto channels = static_cast<std::size_t>(d.info.channels);
  Buffer out;
  out.sample_rate_hz = d.info.samplerate;
  out.channel.assign(channels, {});
  // The header's frame count is a claim, not a fact (a 100-byte garbage FLAC can claim 2^30
  // frames): reserve at most 16 MiB of samples up front and let the vectors grow past that
  // only as real samples arrive.
  if (const std::int64_t declared = d.declared_frames(); declared > 0 && channels > 0) {
    const std::size_t cap = (std::size_t{1} << 22) / channels;
    const std::size_t want =
        std::min(static_cast<std::size_t>(std::min<std::int64_t>(declared, std::int64_t{1} << 31)), cap);
    for (auto& c : out.channel) c.reserve(want);
  }
  constexpr std::size_t kChunk = 8192;
  std::vector<float> inter(kChunk * channels);
  while (const std::size_t got = d.read(inter.data(), kChunk)) {
    for (std::size_t c = 0; c < channels; ++c) {
      auto& dst = out.channel[c];
      for (std::size_t i = 0; i < got; ++i) dst.push_back(inter[i * channels + c]);
    }
  }
  if (d.truncated) fail(d.in.name, d.warning);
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

void set_stream_interrupt_check(bool (*stop_requested)() noexcept) noexcept {
  stream_interrupt_check().store(stop_requested, std::memory_order_release);
}

// ---- Public API -------------------------------------------------------------------------------

Buffer read_file(const std::filesystem::path& path) {
  Decoder d;
  open_path(d, path);
  return read_all(d);
}

Buffer read_memory(std::span<const std::byte> bytes, std::string_view name) {
  Decoder d;
  d.in.name = std::string(name);
  d.in.kind = Input::Kind::memory;
  d.in.data = bytes.data();
  d.in.size = static_cast<sf_count_t>(bytes.size());
  d.open();
  return read_all(d);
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

std::optional<Container> container_for(const std::filesystem::path& path) {
  if (path == "-") return Container::wav;
  const std::string ext = lower(path.extension().string());
  if (ext == ".wav" || ext == ".wave") return Container::wav;
  if (ext == ".flac") return Container::flac;
  return std::nullopt;
}

void write_file(const std::filesystem::path& path, const Buffer& buffer, SampleFormat format) {
  const std::string name = path.string();
  const std::optional<Container> chosen = container_for(path);
  if (!chosen)
    fail(name, "cannot write this kind of file (the name must end in .wav or .flac, or be - for "
               "WAV on standard output)");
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
  SF_INFO info = info_for(buffer, *chosen, format, name);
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
  Decoder d;
  std::vector<float> interleaved;
  std::vector<std::vector<float>> planar;
  std::vector<const float*> pointers;
  BlockView view{};

  void start() {
    const auto channels = static_cast<std::size_t>(d.info.channels);
    planar.assign(channels, {});
    pointers.assign(channels, nullptr);
  }
};

FileReader::FileReader(const std::filesystem::path& path) : impl_(std::make_unique<Impl>()) {
  open_path(impl_->d, path);
  impl_->start();
}

FileReader::FileReader(std::unique_ptr<ByteSource> source, std::string name)
    : impl_(std::make_unique<Impl>()) {
  if (!source) fail(name, "no byte source");
  impl_->d.in.name = std::move(name);
  impl_->d.in.kind = Input::Kind::stream;
  impl_->d.in.source = std::move(source);
  impl_->d.open();
  impl_->start();
}

FileReader::~FileReader() = default;

double FileReader::sample_rate_hz() const noexcept {
  return impl_->d.info.samplerate;
}
std::size_t FileReader::channels() const noexcept {
  return static_cast<std::size_t>(impl_->d.info.channels);
}
std::size_t FileReader::frames() const noexcept {
  return !is_stream() && impl_->d.info.frames > 0 ? static_cast<std::size_t>(impl_->d.info.frames)
                                                  : 0;
}
bool FileReader::is_stream() const noexcept {
  return impl_->d.in.kind == Input::Kind::stream;
}
bool FileReader::truncated() const noexcept {
  return impl_->d.truncated;
}
const std::string& FileReader::warning() const noexcept {
  return impl_->d.warning;
}

const BlockView* FileReader::read(std::size_t max_frames) {
  Impl& m = *impl_;
  if (max_frames == 0) return nullptr;
  const std::size_t channels = m.planar.size();
  if (m.interleaved.size() < max_frames * channels) {
    m.interleaved.resize(max_frames * channels);
    for (auto& c : m.planar) c.resize(max_frames);
  }
  const std::int64_t first = m.d.position;
  const std::size_t n = m.d.read(m.interleaved.data(), max_frames);
  if (n == 0) return nullptr;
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
  m.view.sample_rate_hz = m.d.info.samplerate;
  m.view.first_frame = first;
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
    const auto chosen = container_for(path);
    if (!chosen) fail(m.name, "cannot write this kind of file (.wav, .flac or -)");
    const Container container = *chosen;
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
