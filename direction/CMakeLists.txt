# Header-only event types (std only): what motion links.
argonaut_module(direction_events HEADER_ONLY)

# The estimators, tracker, cue locator and wire codec.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json CONFIG REQUIRED)
pkg_check_modules(FFTW3F REQUIRED IMPORTED_TARGET fftw3f)
argonaut_module(direction SOURCES
  src/geometry.cpp src/estimator.cpp src/pairs.cpp src/srp_phat.cpp src/gcc_phat.cpp
  src/music.cpp src/factory.cpp src/tracker.cpp src/cue.cpp src/wire.cpp)
if(TARGET argonaut::audio)
  target_link_libraries(argonaut_direction PUBLIC argonaut::audio)
else()
  # Until audio's implementation is merged: its headers only (BlockView, Buffer, Vec3).
  target_include_directories(argonaut_direction PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/audio/include>)
endif()
target_link_libraries(argonaut_direction
  PUBLIC argonaut::direction_events
  PRIVATE Eigen3::Eigen PkgConfig::FFTW3F nlohmann_json::nlohmann_json)
# UBSan flags Eigen's SSE complex<float> broadcast (pset1<Packet2cf> is _mm_load_sd through a
# double*, inside SelfAdjointEigenSolver): the intrinsic has no alignment requirement, so this is
# a false positive of the alignment check in GCC's header. Only the alignment check is turned
# off, only for the one file that uses Eigen; every other UBSan check stays on.
if(ARGONAUT_SANITIZE OR CMAKE_CXX_FLAGS MATCHES "undefined")
  set_source_files_properties(src/music.cpp PROPERTIES COMPILE_OPTIONS "-fno-sanitize=alignment")
endif()
# The per-bin weights of PairCorrelator::compute() take square roots, divisions and min/max on
# every hop. Without errno and floating-point traps (no direction code reads either; results are
# the same) GCC vectorises that loop instead of branching per bin.
set_source_files_properties(src/pairs.cpp PROPERTIES COMPILE_OPTIONS
                            "-fno-math-errno;-fno-trapping-math")
