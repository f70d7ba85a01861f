// The CLI on the inputs real users have: WAV streams from sox/arecord-style pipes, files cut
// short, endless standard input (constant memory, decoded as it arrives), /dev/zero and
// garbage, stereo files, and `say --out` names it cannot write. Runs the built `argonaut`
// (ARGONAUT_CLI) as a child process and looks at its exit status, output and peak RSS.
#include <fcntl.h>
#include <poll.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include <argonaut/audio/file.hpp>
#include <argonaut/phonemes.hpp>

namespace fs = std::filesystem;
using namespace argonaut;

namespace {

struct Result {
  int rc = -1;
  int signal = 0;
  std::string out, err;
  long max_rss_kb = 0;
  bool waited_line_seen = false;  // Feed::wait_for appeared while standard input was open
};

struct Feed {
  std::vector<std::byte> head;                               // written first
  std::function<std::size_t(std::byte*, std::size_t)> more;  // then this, until it gives 0
  std::string stdin_path;  // instead of a pipe: this file on standard input
  std::string wait_for;    // keep standard input open until stdout holds this
};

fs::path temp_dir() {
  const fs::path d =
      fs::temp_directory_path() / ("argonaut_listen_input_" + std::to_string(::getpid()));
  fs::create_directories(d);
  // One folder per test process (ctest runs each test in its own), removed when it exits.
  static const struct Remove {
    fs::path path;
    ~Remove() {
      std::error_code ignored;
      fs::remove_all(path, ignored);
    }
  } remove{d};
  return d;
}

// Runs a command line (argv[0] is a program path, "sh" runs /bin/sh). A hang guard of 120 s
// kills the child and fails the test: a command that never ends is the defect looked for.
Result run(const std::vector<std::string>& args, const Feed& feed = {}) {
  std::signal(SIGPIPE, SIG_IGN);
  int in[2], out[2], err[2];
  EXPECT_EQ(::pipe(in), 0);
  EXPECT_EQ(::pipe(out), 0);
  EXPECT_EQ(::pipe(err), 0);
  const pid_t pid = ::fork();
  if (pid == 0) {
    if (!feed.stdin_path.empty()) {
      const int fd = ::open(feed.stdin_path.c_str(), O_RDONLY);
      ::dup2(fd, 0);
    } else {
      ::dup2(in[0], 0);
    }
    ::dup2(out[1], 1);
    ::dup2(err[1], 2);
    for (int fd : {in[0], in[1], out[0], out[1], err[0], err[1]}) ::close(fd);
    std::vector<char*> argv;
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  ::close(in[0]);
  ::close(out[1]);
  ::close(err[1]);
  int to_child = in[1];
  if (!feed.stdin_path.empty()) {
    ::close(to_child);
    to_child = -1;
  } else {
    ::fcntl(to_child, F_SETFL, O_NONBLOCK);
  }
  Result r;
  std::vector<std::byte> pending = feed.head;
  std::size_t pending_at = 0;
  bool source_done = !feed.more;
  std::vector<std::byte> chunk(1 << 16);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  int open_outputs = 2;
  while (open_outputs > 0) {
    if (std::chrono::steady_clock::now() > deadline) {
      ::kill(pid, SIGKILL);
      ADD_FAILURE() << "the command did not end within 120 s: " << args.back();
      break;
    }
    if (to_child >= 0 && pending_at == pending.size() && !source_done) {
      const std::size_t n = feed.more(chunk.data(), chunk.size());
      if (n == 0) source_done = true;
      pending.assign(chunk.begin(), chunk.begin() + static_cast<std::ptrdiff_t>(n));
      pending_at = 0;
    }
    if (to_child >= 0 && pending_at == pending.size() && source_done &&
        (feed.wait_for.empty() || r.out.find(feed.wait_for) != std::string::npos)) {
      r.waited_line_seen = !feed.wait_for.empty();
      ::close(to_child);
      to_child = -1;
    }
    pollfd fds[3] = {{out[0], POLLIN, 0}, {err[0], POLLIN, 0}, {to_child, POLLOUT, 0}};
    const bool writing = to_child >= 0 && pending_at < pending.size();
    ::poll(fds, writing ? 3 : 2, 200);
    for (int k = 0; k < 2; ++k) {
      if (fds[k].fd < 0 || !(fds[k].revents & (POLLIN | POLLHUP))) continue;
      char buf[4096];
      const ssize_t n = ::read(fds[k].fd, buf, sizeof buf);
      if (n > 0) {
        (k == 0 ? r.out : r.err).append(buf, static_cast<std::size_t>(n));
      } else {
        ::close(fds[k].fd);
        (k == 0 ? out[0] : err[0]) = -1;
        --open_outputs;
      }
    }
    if (writing && (fds[2].revents & (POLLOUT | POLLERR | POLLHUP))) {
      const ssize_t n = ::write(to_child, pending.data() + pending_at, pending.size() - pending_at);
      if (n > 0) {
        pending_at += static_cast<std::size_t>(n);
      } else if (n < 0 && errno != EAGAIN && errno != EINTR) {  // the child stopped reading
        ::close(to_child);
        to_child = -1;
      }
    }
  }
  if (to_child >= 0) ::close(to_child);
  int status = 0;
  rusage ru{};
  ::wait4(pid, &status, 0, &ru);
  if (WIFEXITED(status)) r.rc = WEXITSTATUS(status);
  if (WIFSIGNALED(status)) r.signal = WTERMSIG(status);
  r.max_rss_kb = ru.ru_maxrss;
  return r;
}

const std::string kCli = ARGONAUT_CLI;

std::vector<std::string> cli(std::vector<std::string> args) {
  args.insert(args.begin(), kCli);
  return args;
}

// `count` messages "message 1".."message N" at 16 kHz, 0.3 s apart, with 0.5 s of silence at
// the end (so that the receiver has finished the last one before the input ends).
audio::Buffer messages(int count, double rate_hz = 16000) {
  const phonemes::Profile profile = phonemes::profile_by_name("default");
  audio::Buffer all(1, 0, rate_hz);
  for (int i = 1; i <= count; ++i) {
    phonemes::Message m;
    m.text = "message " + std::to_string(i);
    const audio::Buffer s = phonemes::synthesize(profile, m, rate_hz);
    auto& y = all.channel[0];
    y.insert(y.end(), s.channel[0].begin(), s.channel[0].end());
    y.resize(y.size() + static_cast<std::size_t>((i < count ? 0.3 : 0.5) * rate_hz), 0.0f);
  }
  return all;
}

std::size_t data_chunk(const std::vector<std::byte>& wav) {
  for (std::size_t i = 12; i + 4 <= wav.size(); ++i)
    if (std::memcmp(wav.data() + i, "data", 4) == 0) return i;
  ADD_FAILURE() << "no data chunk";
  return 0;
}

void put_u32(std::vector<std::byte>& b, std::size_t at, std::uint32_t v) {
  for (int i = 0; i < 4; ++i)
    b[at + static_cast<std::size_t>(i)] = static_cast<std::byte>(v >> (8 * i));
}

// The header a writer that does not know the length puts on a pipe.
std::vector<std::byte> streaming_header(std::vector<std::byte> wav, std::uint32_t length) {
  put_u32(wav, 4, length);
  put_u32(wav, data_chunk(wav) + 4, length);
  return wav;
}

void write_bytes(const fs::path& p, const std::vector<std::byte>& b) {
  FILE* f = std::fopen(p.c_str(), "wb");
  ASSERT_NE(f, nullptr);
  std::fwrite(b.data(), 1, b.size(), f);
  std::fclose(f);
}

std::string lines(int first, int last) {
  std::string s;
  for (int i = first; i <= last; ++i) s += "message " + std::to_string(i) + "\n";
  return s;
}

// Endless-looking audio: `seconds` of quiet white noise, 16-bit, `channels` at `rate_hz`.
std::function<std::size_t(std::byte*, std::size_t)> noise(double seconds, int channels,
                                                          double rate_hz) {
  auto left = std::make_shared<std::size_t>(static_cast<std::size_t>(seconds * rate_hz) *
                                            static_cast<std::size_t>(channels) * 2);
  auto rng = std::make_shared<std::mt19937>(3);
  return [left, rng](std::byte* dst, std::size_t n) {
    n = std::min(n, *left) & ~std::size_t{1};
    for (std::size_t i = 0; i < n; i += 2) {
      const auto v = static_cast<std::int16_t>(static_cast<int>((*rng)() % 2001) - 1000);
      dst[i] = static_cast<std::byte>(v & 0xff);
      dst[i + 1] = static_cast<std::byte>((v >> 8) & 0xff);
    }
    *left -= n;
    return n;
  };
}

std::vector<std::byte> header_only(int channels, double rate_hz) {
  audio::Buffer one(static_cast<std::size_t>(channels), 1, rate_hz);
  auto wav = audio::write_memory(one, audio::Container::wav, audio::SampleFormat::pcm_16);
  wav.resize(data_chunk(wav) + 8);
  return streaming_header(wav, 0xffffffffu);
}

}  // namespace

// What sox, arecord and ffmpeg write to a pipe: every message is heard, no warning.
TEST(ListenInput, StreamingHeadersOnAPipe) {
  const auto wav = audio::write_memory(messages(4), audio::Container::wav);
  for (const std::uint32_t length : {0u, 0x7ffff000u, 0xffffffffu}) {
    SCOPED_TRACE(length);
    Feed f;
    f.head = streaming_header(wav, length);
    const Result r = run(cli({"listen", "-"}), f);
    EXPECT_EQ(r.rc, 0) << r.err;
    EXPECT_EQ(r.out, lines(1, 4));
    EXPECT_EQ(r.err, "");
    // The same bytes as a file.
    const fs::path p = temp_dir() / ("streaming_" + std::to_string(length) + ".wav");
    write_bytes(p, f.head);
    const Result fr = run(cli({"listen", p.string()}));
    EXPECT_EQ(fr.rc, 0) << fr.err;
    EXPECT_EQ(fr.out, lines(1, 4));
    EXPECT_EQ(fr.err, "");
  }
}

// Real sox in the pipe: a known length, and an unknown one (raw input of unknown length).
TEST(ListenInput, SoxPipes) {
  const fs::path wav = temp_dir() / "sox_in.wav";
  audio::write_file(wav, messages(3));
  const Result known =
      run({"/bin/sh", "-c", "sox '" + wav.string() + "' -t wav - | '" + kCli + "' listen -"});
  EXPECT_EQ(known.rc, 0) << known.err;
  EXPECT_EQ(known.out, lines(1, 3));
  const Result unknown =
      run({"/bin/sh", "-c",
           "sox '" + wav.string() +
               "' -t raw - | sox -q -t raw -r 16000 -e signed -b 16 -c 1 - -t wav - | '" + kCli +
               "' listen -"});
  EXPECT_EQ(unknown.rc, 0) << unknown.err;
  EXPECT_EQ(unknown.out, lines(1, 3));
  EXPECT_EQ(unknown.err.find("warning"), std::string::npos) << unknown.err;
  // AU on a pipe says "length unknown" (0xffffffff) in its own way: no truncation either.
  const Result au =
      run({"/bin/sh", "-c", "sox '" + wav.string() + "' -t au - | '" + kCli + "' listen -"});
  EXPECT_EQ(au.rc, 0) << au.err;
  EXPECT_EQ(au.out, lines(1, 3));
  EXPECT_EQ(au.err, "");
}

// A file cut 0.3 s into its fourth message (about 70 % of the file): the three messages
// before the cut are printed, and stderr says it was cut (exit 0: what was there was read).
// The same through a pipe.
TEST(ListenInput, CutFileGivesTheMessagesBeforeTheCut) {
  const audio::Buffer five = messages(5);
  const std::size_t one = messages(1).frames() - static_cast<std::size_t>(0.5 * 16000);
  const std::size_t cut_frame = 3 * (one + static_cast<std::size_t>(0.3 * 16000)) + 4800;
  const auto wav = audio::write_memory(five, audio::Container::wav);
  const std::size_t cut_byte = data_chunk(wav) + 8 + 2 * cut_frame;
  const std::vector<std::byte> cut(wav.begin(),
                                   wav.begin() + static_cast<std::ptrdiff_t>(cut_byte));
  const double share = static_cast<double>(cut.size()) / static_cast<double>(wav.size());
  EXPECT_GT(share, 0.6);
  EXPECT_LT(share, 0.75);
  const fs::path p = temp_dir() / "cut.wav";
  write_bytes(p, cut);
  for (const bool pipe : {false, true}) {
    SCOPED_TRACE(pipe);
    Feed f;
    if (pipe) f.head = cut;
    const Result r = run(cli({"listen", pipe ? "-" : p.string()}), f);
    EXPECT_EQ(r.rc, 0) << r.err;
    EXPECT_EQ(r.out, lines(1, 3));
    EXPECT_NE(r.err.find("warning: truncated"), std::string::npos) << r.err;
  }
}

// Standard input is decoded as it arrives: a message is printed while the pipe is still open.
TEST(ListenInput, StdinIsDecodedAsItArrives) {
  Feed f;
  f.head = streaming_header(audio::write_memory(messages(1), audio::Container::wav), 0xffffffffu);
  // 1 s of silence after the message: full blocks beyond its end.
  f.head.resize(f.head.size() + 32000, std::byte{0});
  f.wait_for = "message 1\n";
  const Result r = run(cli({"listen", "-"}), f);
  EXPECT_TRUE(r.waited_line_seen);
  EXPECT_EQ(r.rc, 0) << r.err;
  EXPECT_EQ(r.out, lines(1, 1));
}

// Endless standard input in constant memory: peak RSS does not grow with the input's length
// and stays far below 100 MB (the whole of 150 s of 48 kHz stereo is 29 MB as bytes, 58 MB as
// float samples). The same for locate.
TEST(ListenInput, EndlessStdinInConstantMemory) {
  const fs::path array = temp_dir() / "pair.json";
  {
    FILE* f = std::fopen(array.c_str(), "w");
    ASSERT_NE(f, nullptr);
    std::fputs("{\"mics\": [[0.05, 0, 0], [-0.05, 0, 0]]}\n", f);
    std::fclose(f);
  }
  for (const bool locate : {false, true}) {
    SCOPED_TRACE(locate ? "locate" : "listen");
    const auto args =
        locate ? cli({"locate", "-", "--array", array.string()}) : cli({"listen", "-"});
    long rss_kb[2] = {0, 0};
    int k = 0;
    for (const double seconds : {20.0, 150.0}) {
      Feed f;
      f.head = header_only(2, 48000);
      f.more = noise(seconds, 2, 48000);
      const Result r = run(args, f);
      EXPECT_EQ(r.rc, 0) << r.err;
      EXPECT_EQ(r.signal, 0);
      rss_kb[k++] = r.max_rss_kb;
    }
#if defined(__SANITIZE_ADDRESS__)
    // Under ASan the sanitizer's shadow memory and allocator pools are most of the peak: argonaut
    // peaks at about 99 MB on a 0.1 s file there (10 MB in release), so the absolute bound is the
    // release build's; the growth bound below (constant memory) holds in both.
#else
    EXPECT_LT(rss_kb[1], 100 * 1024);
#endif
    EXPECT_LT(rss_kb[1] - rss_kb[0], 8 * 1024)
        << "20 s: " << rss_kb[0] << " kB, 150 s: " << rss_kb[1] << " kB";
  }
}

// /dev/zero (no header: all zeros) and endless garbage are refused promptly with exit 1.
TEST(ListenInput, ZerosAndGarbageAreNotAudio) {
  {
    const auto args = cli({"listen", "-"});
    Feed zero;
    zero.stdin_path = "/dev/zero";
    const Result z = run(args, zero);
    EXPECT_EQ(z.rc, 1);
    EXPECT_NE(z.err.find("not a readable audio file"), std::string::npos) << z.err;
    Feed garbage;
    garbage.more = [rng = std::make_shared<std::mt19937>(1)](std::byte* d, std::size_t n) {
      for (std::size_t i = 0; i < n; ++i) d[i] = static_cast<std::byte>((*rng)() & 0xff);
      return n;  // endless
    };
    const Result g = run(args, garbage);
    EXPECT_EQ(g.rc, 1);
    EXPECT_NE(g.err.find("argonaut listen: -: not"), std::string::npos) << g.err;
    Feed text;
    const std::string hello = "hello, this is not audio\n";
    for (char c : hello) text.head.push_back(static_cast<std::byte>(c));
    const Result t = run(args, text);
    EXPECT_EQ(t.rc, 1);
    EXPECT_NE(t.err.find("not a readable audio file"), std::string::npos) << t.err;
  }
  const fs::path array = temp_dir() / "pair.json";
  {
    FILE* f = std::fopen(array.c_str(), "w");
    std::fputs("{\"mics\": [[0.05, 0, 0], [-0.05, 0, 0]]}\n", f);
    std::fclose(f);
  }
  Feed zero;
  zero.stdin_path = "/dev/zero";
  const Result z = run(cli({"locate", "-", "--array", array.string()}), zero);
  EXPECT_EQ(z.rc, 1);
  EXPECT_NE(z.err.find("not a readable audio file"), std::string::npos) << z.err;
}

// Stereo: a message on the right only is heard (channel 1); one on both is printed once;
// --channel picks one; a channel the file lacks is an error.
TEST(ListenInput, EveryChannelIsHeardOnce) {
  const audio::Buffer m2 = messages(2);
  audio::Buffer right(2, m2.frames(), m2.sample_rate_hz);
  right.channel[1] = m2.channel[0];
  audio::Buffer both(2, m2.frames(), m2.sample_rate_hz);
  both.channel[0] = m2.channel[0];
  both.channel[1] = m2.channel[0];
  for (float& v : both.channel[1]) v *= 0.5f;
  const fs::path pr = temp_dir() / "right.wav", pb = temp_dir() / "both.wav";
  audio::write_file(pr, right);
  audio::write_file(pb, both);

  const Result r = run(cli({"listen", pr.string()}));
  EXPECT_EQ(r.rc, 0) << r.err;
  EXPECT_EQ(r.out, lines(1, 2));
  const Result rj = run(cli({"listen", "--json", pr.string()}));
  EXPECT_EQ(rj.rc, 0);
  EXPECT_NE(rj.out.find("\"channel\":1"), std::string::npos) << rj.out;
  EXPECT_EQ(rj.out.find("\"channel\":0"), std::string::npos) << rj.out;

  const Result b = run(cli({"listen", pb.string()}));
  EXPECT_EQ(b.rc, 0) << b.err;
  EXPECT_EQ(b.out, lines(1, 2));  // once each, not twice
  const Result bj = run(cli({"listen", "--json", pb.string()}));
  EXPECT_NE(bj.out.find("\"channel\":0"), std::string::npos) << bj.out;

  const Result c0 = run(cli({"listen", "--channel", "0", pr.string()}));
  EXPECT_EQ(c0.rc, 0);
  EXPECT_EQ(c0.out, "");
  const Result c1 = run(cli({"listen", "--channel", "1", pr.string()}));
  EXPECT_EQ(c1.out, lines(1, 2));
  const Result c2 = run(cli({"listen", "--channel", "2", pr.string()}));
  EXPECT_EQ(c2.rc, 1);
  EXPECT_NE(c2.err.find("--channel 2"), std::string::npos) << c2.err;
  const Result neg = run(cli({"listen", "--channel", "-1", pr.string()}));
  EXPECT_EQ(neg.rc, 2);
}

// A message damaged on the left and intact on the right: the intact copy is printed and no
// damaged frame is reported; damaged on both: one report, not two.
TEST(ListenInput, IntactCopyWinsOverADamagedOne) {
  const audio::Buffer m = messages(1);
  audio::Buffer damaged = m;
  const double rate = m.sample_rate_hz;
  for (std::size_t i = static_cast<std::size_t>(0.6 * rate);
       i < static_cast<std::size_t>(1.2 * rate); ++i)
    damaged.channel[0][i] =
        static_cast<float>(std::sin(2 * M_PI * 3000.0 * static_cast<double>(i) / rate));
  const fs::path alone = temp_dir() / "damaged.wav";
  audio::write_file(alone, damaged);
  const Result a = run(cli({"listen", alone.string()}));
  ASSERT_NE(a.err.find("damaged frame"), std::string::npos) << "the damage must be seen: " << a.err;
  EXPECT_EQ(a.out, "");

  audio::Buffer pair(2, m.frames(), rate);
  pair.channel[0] = damaged.channel[0];
  pair.channel[1] = m.channel[0];
  const fs::path mixed = temp_dir() / "damaged_left.wav";
  audio::write_file(mixed, pair);
  const Result r = run(cli({"listen", "--json", mixed.string()}));
  EXPECT_EQ(r.rc, 0);
  EXPECT_EQ(r.err, "");
  EXPECT_NE(r.out.find("\"channel\":1"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\"text\":\"message 1\""), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("\"ok\":false"), std::string::npos) << r.out;

  pair.channel[1] = damaged.channel[0];
  const fs::path both = temp_dir() / "damaged_both.wav";
  audio::write_file(both, pair);
  const Result b = run(cli({"listen", both.string()}));
  const std::size_t first = b.err.find("damaged frame");
  ASSERT_NE(first, std::string::npos) << b.err;
  EXPECT_EQ(b.err.find("damaged frame", first + 1), std::string::npos) << b.err;
}

// say writes WAV and FLAC only: any other name is refused before anything is written.
TEST(ListenInput, SayRefusesNamesItCannotWrite) {
  for (const char* name : {"x.mp3", "x.ogg", "noext"}) {
    const fs::path p = temp_dir() / name;
    const Result r = run(cli({"say", "--out", p.string(), "hi"}));
    EXPECT_EQ(r.rc, 2) << name;
    EXPECT_NE(r.err.find(".wav, .flac or -"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(p)) << name;
  }
  const fs::path ok = temp_dir() / "ok.FLAC";
  EXPECT_EQ(run(cli({"say", "--out", ok.string(), "hi"})).rc, 0);
  EXPECT_EQ(run(cli({"listen", ok.string()})).out, "hi\n");
}
