// Live audio without a sound server: device listing and errors naming the device.
//
// A separate executable: PortAudio dlopens ALSA and JACK plugins whose allocations LeakSanitizer
// reports from an "<unknown module>" after they are unloaded, which no suppression can name. Leak
// checking is off in this binary only (ASan's other checks stay on).
#include <gtest/gtest.h>
#include <argonaut/audio/live.hpp>

extern "C" const char* __lsan_default_options() {
  return "detect_leaks=0";
}

using namespace argonaut::audio;

TEST(Live, ListingWorksAndUnknownDevicesAreNamed) {
  std::vector<DeviceInfo> devices;
  EXPECT_NO_THROW(devices = list_devices());
  for (const auto& d : devices) EXPECT_GE(d.index, 0);
  EXPECT_FALSE(find_device("no-such-device-xyz", true).has_value());
  LiveConfig cfg;
  cfg.device = "no-such-device-xyz";
  try {
    LiveInput in(cfg);
    ADD_FAILURE() << "no DeviceError";
  } catch (const DeviceError& e) {
    EXPECT_NE(std::string(e.what()).find("no-such-device-xyz"), std::string::npos);
  }
  EXPECT_THROW(LiveOutput{cfg}, DeviceError);
  cfg.channels = 0;
  EXPECT_THROW(LiveInput{cfg}, std::invalid_argument);
}
