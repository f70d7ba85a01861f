# FindFEC: Phil Karn's libfec (Reed-Solomon and Viterbi decoders). Debian's libfec-dev ships
# neither a pkg-config file nor a CMake package, so this module finds the header and library and
# makes the imported target FEC::fec. It is installed with argonaut's package config, so that a
# consumer of the static argonaut::phonemes finds libfec on its own machine instead of inheriting
# the absolute path of the machine that built argonaut.
find_path(FEC_INCLUDE_DIR fec.h)
find_library(FEC_LIBRARY NAMES fec)
include(FindPackageHandleStandardArgs)
find_package_handle_standard_args(FEC REQUIRED_VARS FEC_LIBRARY FEC_INCLUDE_DIR)
if(FEC_FOUND AND NOT TARGET FEC::fec)
  add_library(FEC::fec UNKNOWN IMPORTED)
  set_target_properties(FEC::fec PROPERTIES IMPORTED_LOCATION "${FEC_LIBRARY}"
                        INTERFACE_INCLUDE_DIRECTORIES "${FEC_INCLUDE_DIR}")
endif()
mark_as_advanced(FEC_INCLUDE_DIR FEC_LIBRARY)
