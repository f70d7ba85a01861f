// Live audio without a sound server: device listing and errors naming the device.
//
// A separate executable: PortAudio dlopens ALSA and JACK plugins whose allocations LeakSanitizer
// reports from an "<unknown module>" after they are unloaded, which no suppression can name. Leak
// checking is off in this binary only (ASan's other checks stay on).
#include <gtest/gtest.h>
#include <argonaut/audio/live.hpp>

#include <climits>
#include <string>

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

TEST(Live, AllDigitSpecsAreDeviceIndices) {
  EXPECT_EQ(parse_device_index("0"), 0);
  EXPECT_EQ(parse_device_index("7"), 7);
  EXPECT_EQ(parse_device_index("0012"), 12);
  EXPECT_EQ(parse_device_index("99999"), 99999);
  // Too large for an int: an index no device has, never a wrapped-around small one.
  EXPECT_EQ(parse_device_index("99999999999999999999999"), INT_MAX);
  EXPECT_EQ(parse_device_index(std::to_string(INT_MAX)), INT_MAX);
  // Names, not indices: empty (the default device), signs, spaces, letters, hw:0,0.
  for (const char* name : {"", "-1", "+1", " 1", "1 ", "1.0", "0x10", "pulse", "hw:0,0", "2a"})
    EXPECT_FALSE(parse_device_index(name).has_value()) << '"' << name << '"';
}

TEST(Live, AnIndexNoDeviceHasIsAClearError) {
  const auto devices = list_devices();
  const std::string past_end = std::to_string(devices.size());
  for (const bool input : {true, false}) {
    EXPECT_FALSE(find_device(past_end, input).has_value());
    try {
      (void)select_device("99999", input);
      ADD_FAILURE() << "no DeviceError";
    } catch (const DeviceError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("no device with index 99999"), std::string::npos) << what;
      EXPECT_NE(what.find("PortAudio sees " + std::to_string(devices.size()) + " device"),
                std::string::npos)
          << what;
    }
  }
  LiveConfig cfg;
  cfg.device = "99999";
  try {
    LiveInput in(cfg);
    ADD_FAILURE() << "no DeviceError";
  } catch (const DeviceError& e) {
    EXPECT_NE(std::string(e.what()).find("99999"), std::string::npos);
  }
  EXPECT_THROW(LiveOutput{cfg}, DeviceError);
  // Every listed device is found by its index, on the side(s) it has channels for, and refused
  // on a side it has none for, with a message naming the device.
  for (const auto& d : devices) {
    const std::string spec = std::to_string(d.index);
    for (const bool input : {true, false}) {
      const bool has = input ? d.max_input_channels > 0 : d.max_output_channels > 0;
      const auto found = find_device(spec, input);
      ASSERT_EQ(found.has_value(), has) << spec;
      if (has) {
        EXPECT_EQ(found->index, d.index);
        EXPECT_EQ(found->name, d.name);
        EXPECT_EQ(select_device(spec, input).index, d.index);
      } else {
        try {
          (void)select_device(spec, input);
          ADD_FAILURE() << "no DeviceError for " << spec;
        } catch (const DeviceError& e) {
          EXPECT_NE(std::string(e.what()).find(input ? "no input channels" : "no output channels"),
                    std::string::npos)
              << e.what();
        }
      }
    }
  }
}

TEST(Live, ANameNoDeviceHasIsAClearError) {
  for (const bool input : {true, false}) {
    try {
      (void)select_device("no-such-device-xyz", input);
      ADD_FAILURE() << "no DeviceError";
    } catch (const DeviceError& e) {
      EXPECT_NE(std::string(e.what()).find(std::string("no ") + (input ? "input" : "output") +
                                           " device matches \"no-such-device-xyz\""),
                std::string::npos)
          << e.what();
    }
  }
}
