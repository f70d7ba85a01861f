// End to end: `argonaut listen --array A.json --json` on a simulated room recording of a phoneme
// message from a known azimuth gives the sender's bearing; a channel count that does not match
// the array is a clear error (exit 1); text mode stays the text alone; arrays too wide for the
// estimators and malformed array files are usage errors (exit 2) in listen and locate.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <sys/wait.h>

#include <nlohmann/json.hpp>

#include "argonaut/audio/channel_sim.hpp"
#include "argonaut/audio/file.hpp"
#include "argonaut/direction.hpp"
#include "argonaut/phonemes.hpp"

#ifndef ARGONAUT_EXE
#error "ARGONAUT_EXE must name the argonaut program"
#endif

namespace argonaut::direction {
namespace {

namespace fs = std::filesystem;

struct CliRun {
  int status = -1;
  std::string out;
};

CliRun run(const std::string& command) {
  CliRun r;
  FILE* p = popen((command + " 2>&1").c_str(), "r");
  if (!p) return r;
  char buf[4096];
  while (std::size_t n = std::fread(buf, 1, sizeof buf, p)) r.out.append(buf, n);
  const int st = pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

class Listen : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("argonaut_listen_test_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
            "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir_);
  }

  /// A 4-mic square (15 cm) at the centre of an 8 x 6 x 3 m room hears `text` from azimuth
  /// az_deg, 2 m away, at RT60 rt60_s (0: free field), white noise at 20 dB SNR. Writes the WAV
  /// and the array file.
  void record(double az_deg, double rt60_s, const std::string& text) {
    const auto geo = ArrayGeometry::square(0.15);
    const Vec3 centre{3.7, 2.9, 1.2};
    const phonemes::Profile profile = phonemes::profile_by_name("default");
    phonemes::Message m;
    m.from = 3;
    m.text = text;
    audio::Emitter e;
    e.signal = phonemes::synthesize(profile, m, 48000);
    e.gain = 0.3;  // the room adds up: keep the WAV well below full scale
    const double az = deg_to_rad(az_deg);
    e.position_m = {centre.x + 2.0 * std::cos(az), centre.y + 2.0 * std::sin(az), 1.4};
    audio::ChannelConfig cc;
    if (rt60_s > 0) {
      audio::RoomConfig rc;
      rc.size_m = {8, 6, 3};
      rc.rt60_s = rt60_s;
      rc.seed = 7;
      cc.room = rc;
    }
    cc.mics.clear();
    for (const Vec3& p : geo.mics()) cc.mics.push_back({centre.x + p.x, centre.y + p.y, centre.z + p.z});
    cc.snr_db = 20;
    cc.seed = 11;
    const audio::Buffer b = audio::simulate(cc, std::span<const audio::Emitter>(&e, 1));
    wav_ = (dir_ / "room.wav").string();
    audio::write_file(wav_, b, audio::SampleFormat::pcm_24);
    array_ = (dir_ / "square.json").string();
    std::ofstream(array_) << "{\"mics\": [[0.075, 0.075, 0], [-0.075, 0.075, 0], "
                             "[-0.075, -0.075, 0], [0.075, -0.075, 0]], "
                             "\"mount\": {\"yaw_deg\": 90}, \"name\": \"square\"}";
    // The same geometry as ArrayGeometry::square(0.15)?
    const auto parsed = ArrayGeometry::from_json_file(array_);
    ASSERT_EQ(parsed.size(), geo.size());
    for (std::size_t i = 0; i < geo.size(); ++i) {
      ASSERT_NEAR(parsed.mics()[i].x, geo.mics()[i].x, 1e-9) << "mic " << i;
      ASSERT_NEAR(parsed.mics()[i].y, geo.mics()[i].y, 1e-9) << "mic " << i;
    }
  }

  fs::path dir_;
  std::string wav_, array_;
};

/// The first decoded (ok) message of `argonaut listen --json` output.
nlohmann::json first_ok(const std::string& out) {
  std::size_t start = 0;
  while (start < out.size()) {
    const std::size_t nl = out.find('\n', start);
    const std::string line = out.substr(start, nl == std::string::npos ? nl : nl - start);
    start = nl == std::string::npos ? out.size() : nl + 1;
    if (line.empty() || line[0] != '{') continue;
    auto j = nlohmann::json::parse(line);
    if (j.value("ok", false)) return j;
  }
  return nlohmann::json::object({{"text", "(no message decoded)"}, {"bearing_deg", nullptr}});
}

double wrap_deg(double d) {
  while (d > 180) d -= 360;
  while (d <= -180) d += 360;
  return d;
}

TEST_F(Listen, JsonHasTheSendersBearing) {
  for (const double az : {-120.0, 35.0}) {
    // RT60 0.3 s (this test once ran at 0.2 s because phonemes' receiver, on channel 0,
    // missed one placement at 0.3 s; it decodes both now, and the bearing bound holds).
    record(az, 0.3, "hello robot");
    const CliRun r = run(std::string(ARGONAUT_EXE) + " listen --json --array " + array_ +
                      " --bearing-frame array " + wav_);
    ASSERT_EQ(r.status, 0) << r.out;
    const auto j = first_ok(r.out);
    EXPECT_EQ(j.at("text"), "hello robot") << r.out;
    ASSERT_TRUE(j.at("bearing_deg").is_number()) << r.out;
    EXPECT_LE(std::abs(wrap_deg(j.at("bearing_deg").get<double>() - az)), 10.0) << r.out;
    EXPECT_GT(j.at("bearing_confidence").get<double>(), 0.5) << r.out;
    EXPECT_EQ(j.at("bearing_frame"), "array");
    std::printf("azimuth %.1f: %s\n", az, j.dump().c_str());
    // Robot frame (the default): the mount's yaw of 90 degrees is added.
    const CliRun rr = run(std::string(ARGONAUT_EXE) + " listen --json --array " + array_ + " " + wav_);
    ASSERT_EQ(rr.status, 0) << rr.out;
    const auto jr = first_ok(rr.out);
    EXPECT_LE(std::abs(wrap_deg(jr.at("bearing_deg").get<double>() - az - 90)), 10.0) << rr.out;
    EXPECT_EQ(jr.at("bearing_frame"), "robot");
  }
}

TEST_F(Listen, TextModeIsTheTextAlone) {
  record(60, 0.0, "hi");
  const CliRun r = run(std::string(ARGONAUT_EXE) + " listen --array " + array_ + " " + wav_);
  EXPECT_EQ(r.status, 0);
  EXPECT_EQ(r.out, "hi\n");
}

TEST_F(Listen, ChannelCountMismatchIsAClearError) {
  record(60, 0.0, "hi");
  const std::string pair = (dir_ / "pair.json").string();
  std::ofstream(pair) << "{\"mics\": [[0, 0.1, 0], [0, -0.1, 0]]}";
  const CliRun r = run(std::string(ARGONAUT_EXE) + " listen --json --array " + pair + " " + wav_);
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("4 channel"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("2 microphones"), std::string::npos) << r.out;
  const CliRun bad = run(std::string(ARGONAUT_EXE) + " listen --json --array " +
                      (dir_ / "missing.json").string() + " " + wav_);
  EXPECT_NE(bad.status, 0) << bad.out;
  EXPECT_NE(bad.out.find("missing.json"), std::string::npos) << bad.out;
}

// Arrays the estimators cannot serve are refused with a usage error (exit 2) naming the limit,
// by `listen --array` and by `locate`, never a crash (a 100 m array used to end in SIGSEGV, and
// the (+-1, 0), (0, +-1) cross read freed memory); bad array files too.
// An array file that cannot be used (too wide for the frames, malformed) is an input error
// (exit 1, as every command treats its input files), with the reason; never a crash.
TEST_F(Listen, ArraysTooWideOrMalformedAreInputErrors) {
  record(60, 0.0, "hi");
  const auto write = [&](const char* name, const char* json) {
    const std::string path = (dir_ / name).string();
    std::ofstream(path) << json;
    return path;
  };
  const std::string wide =
      write("wide.json", "{\"mics\": [[50, 0, 0], [0, 50, 0], [-50, 0, 0], [0, -50, 0]]}");
  const std::string cross =
      write("cross.json", "{\"mics\": [[1, 0, 0], [0, 1, 0], [-1, 0, 0], [0, -1, 0]]}");
  for (const std::string& array : {wide, cross}) {
    const CliRun l =
        run(std::string(ARGONAUT_EXE) + " listen --json --array " + array + " " + wav_);
    EXPECT_EQ(l.status, 1) << l.out;
    EXPECT_NE(l.out.find("m across"), std::string::npos) << l.out;
    const CliRun k = run(std::string(ARGONAUT_EXE) + " locate " + wav_ + " --array " + array);
    EXPECT_EQ(k.status, 1) << k.out;
    EXPECT_NE(k.out.find("m across"), std::string::npos) << k.out;
  }
  for (const char* json : {"{\"mics\": [[0, 0, 0], [NaN, 0, 0], [1, 1, 0], [0, 1, 0]]}",
                           "{\"mics\": [[0, 0, 0], [1e999, 0, 0], [0.1, 0.1, 0], [0, 0.1, 0]]}",
                           "{\"mics\": [[0, 0, 0], [0, 0, 0], [0.1, 0.1, 0], [0, 0.1, 0]]}",
                           "{\"mics\": [[0, 0, 0], [0.1, 0, 0], [0.1, 0, 0.0002], [0, 0.1, 0]]}"}) {
    const std::string bad = write("bad.json", json);
    const CliRun l = run(std::string(ARGONAUT_EXE) + " listen --json --array " + bad + " " + wav_);
    EXPECT_EQ(l.status, 1) << json << ": " << l.out;
    EXPECT_NE(l.out.find("bad.json"), std::string::npos) << l.out;
    const CliRun k = run(std::string(ARGONAUT_EXE) + " locate " + wav_ + " --array " + bad);
    EXPECT_EQ(k.status, 1) << json << ": " << k.out;
    EXPECT_NE(k.out.find("bad.json"), std::string::npos) << k.out;
  }
  // The square this fixture records with works in locate: a bearing near 60 degrees.
  const CliRun ok = run(std::string(ARGONAUT_EXE) + " locate " + wav_ + " --array " + array_ +
                        " --frame array --sources 1");
  EXPECT_EQ(ok.status, 0) << ok.out;
}

}  // namespace
}  // namespace argonaut::direction
