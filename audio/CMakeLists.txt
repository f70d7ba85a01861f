# argonaut::audio: planar float blocks, files (libsndfile), resampling (libsoxr), the channel
# simulator (FFTW for convolution) and live devices (PortAudio). DESIGN.md section 3, audio/.
find_package(Threads REQUIRED)
pkg_check_modules(SNDFILE REQUIRED IMPORTED_TARGET sndfile)
pkg_check_modules(SOXR REQUIRED IMPORTED_TARGET soxr)
pkg_check_modules(FFTW3F REQUIRED IMPORTED_TARGET fftw3f)
pkg_check_modules(PORTAUDIO REQUIRED IMPORTED_TARGET portaudio-2.0)

argonaut_module(audio SOURCES
  src/file.cpp
  src/resample.cpp
  src/levels.cpp
  src/room.cpp
  src/interferers.cpp
  src/simulate.cpp
  src/diffuse.cpp
  src/live.cpp
  src/portaudio_loader.cpp
)
target_link_libraries(argonaut_audio PRIVATE PkgConfig::SNDFILE PkgConfig::SOXR PkgConfig::FFTW3F
                                             Threads::Threads ${CMAKE_DL_LIBS})
# PortAudio's headers only: src/portaudio_loader.cpp opens the library when a live command runs.
target_include_directories(argonaut_audio PRIVATE ${PORTAUDIO_INCLUDE_DIRS})
