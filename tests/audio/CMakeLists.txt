argonaut_test(audio_test
  SOURCES file_test.cpp resample_test.cpp levels_test.cpp room_test.cpp simulate_test.cpp
          interferers_test.cpp
  LIBS argonaut::audio)
