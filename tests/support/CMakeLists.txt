# Test support. argonaut_alloc_hooks: the process-wide malloc replacement of allocation tests
# (alloc_hooks.hpp). Not built with the sanitizers: ASan's interceptors own malloc there.
if(NOT ARGONAUT_SANITIZE)
  add_library(argonaut_alloc_hooks OBJECT alloc_hooks.cpp)
  target_include_directories(argonaut_alloc_hooks PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_features(argonaut_alloc_hooks PUBLIC cxx_std_20)
  argonaut_warnings(argonaut_alloc_hooks)
endif()

# The hooks see malloc inside FFTW, libsoxr and libfec (the libraries under the alloc tests).
if(NOT ARGONAUT_SANITIZE)
  find_package(FEC REQUIRED)
  pkg_check_modules(ALLOC_FFTW3F REQUIRED IMPORTED_TARGET fftw3f)
  pkg_check_modules(ALLOC_SOXR REQUIRED IMPORTED_TARGET soxr)
  argonaut_alloc_test(alloc_hooks_test SOURCES alloc_hooks_test.cpp
                      LIBS FEC::fec PkgConfig::ALLOC_FFTW3F PkgConfig::ALLOC_SOXR)
endif()
