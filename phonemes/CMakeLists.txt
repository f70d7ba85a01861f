argonaut_module(phonemes SOURCES
  src/alphabet.cpp src/profile.cpp src/frame.cpp src/coding.cpp src/synth.cpp src/wire.cpp
  src/receiver.cpp src/receiver_detect.cpp src/receiver_measure.cpp src/receiver_decode.cpp
  src/receiver_dsp.cpp src/assembler.cpp)
target_link_libraries(argonaut_phonemes PUBLIC argonaut::audio)
# libfec: Reed-Solomon and Viterbi decoders (Phil Karn). Debian ships no pkg-config file.
find_library(FEC_LIBRARY NAMES fec REQUIRED)
find_path(FEC_INCLUDE_DIR fec.h REQUIRED)
target_include_directories(argonaut_phonemes PRIVATE ${FEC_INCLUDE_DIR})
target_link_libraries(argonaut_phonemes PRIVATE ${FEC_LIBRARY})
