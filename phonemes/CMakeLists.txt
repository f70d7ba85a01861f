argonaut_module(phonemes SOURCES
  src/alphabet.cpp src/profile.cpp src/frame.cpp src/coding.cpp src/synth.cpp src/wire.cpp
  src/receiver.cpp src/receiver_detect.cpp src/receiver_measure.cpp src/receiver_decode.cpp
  src/receiver_dsp.cpp src/assembler.cpp src/link.cpp)
target_link_libraries(argonaut_phonemes PUBLIC argonaut::audio)
# libfec: Reed-Solomon and Viterbi decoders (Phil Karn), as the imported target FEC::fec
# (cmake/FindFEC.cmake, installed with the package config so consumers find it the same way).
find_package(FEC REQUIRED)
target_link_libraries(argonaut_phonemes PRIVATE FEC::fec)
