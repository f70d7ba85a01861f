# A project outside argonaut: one program per exported target, each linking only that target,
# so that a target whose dependencies the package config does not find fails here.
cmake_minimum_required(VERSION 3.25)
project(argonaut_consumer LANGUAGES CXX)
find_package(argonaut REQUIRED)

set(consumers audio phonemes direction_events direction sensornet motion)
foreach(name ${consumers})
  add_executable(consumer_${name} ${name}.cpp)
  target_link_libraries(consumer_${name} PRIVATE argonaut::${name})
endforeach()

# Every target the package exports has its consumer (a new module cannot be left out).
get_property(imported DIRECTORY PROPERTY IMPORTED_TARGETS)
foreach(target ${imported})
  if(target MATCHES "^argonaut::(.+)$" AND NOT CMAKE_MATCH_1 IN_LIST consumers)
    message(FATAL_ERROR "argonaut exports ${target} but tests/consumer has no ${CMAKE_MATCH_1}.cpp")
  endif()
endforeach()
file(WRITE ${CMAKE_BINARY_DIR}/consumers.txt "${consumers}")
