# The fleet bridges (issue 11, docs/FLEET.md): DDS (Cyclone DDS with ROS 2's wire conventions),
# MQTT (libmosquitto) and a Foxglove WebSocket server (Boost.Beast).
#
# argonaut_fleet_common: the events, commands and the strict "fleet" config reader, which need no
#   engine; robot.json's loader (argonaut_tools) and the plugin both use it.
# argonaut_fleet: the plugin (a MODULE library next to the argonaut program) holding the bridges
#   and their engines. argonaut loads it with dlopen only when a config has a "fleet" section
#   (fleet_abi.h says why), so no other command pays for Cyclone's dozen libraries at start-up.
add_library(argonaut_fleet_common STATIC events.cpp fleet_config.cpp dds_config.cpp
                                         mqtt_config.cpp foxglove_config.cpp)
set_target_properties(argonaut_fleet_common PROPERTIES POSITION_INDEPENDENT_CODE ON
                      CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
target_include_directories(argonaut_fleet_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}
                                                        ${PROJECT_SOURCE_DIR}/tools/argonaut)
target_link_libraries(argonaut_fleet_common PUBLIC nlohmann_json::nlohmann_json)
argonaut_warnings(argonaut_fleet_common)

# Foxglove: what events become on the WebSocket protocol (no networking: unit-tested alone).
add_library(argonaut_fleet_foxglove STATIC foxglove_channels.cpp)
set_target_properties(argonaut_fleet_foxglove PROPERTIES POSITION_INDEPENDENT_CODE ON
                      CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
target_link_libraries(argonaut_fleet_foxglove PUBLIC argonaut_fleet_common)
target_compile_features(argonaut_fleet_foxglove PUBLIC cxx_std_20)
argonaut_warnings(argonaut_fleet_foxglove)
find_package(Boost 1.81 REQUIRED)  # Beast and Asio, header-only

add_library(argonaut_fleet MODULE fleet_plugin.cpp dds_backend.cpp mqtt_backend.cpp
                                  foxglove_backend.cpp)
target_link_libraries(argonaut_fleet PRIVATE argonaut_fleet_common Threads::Threads)
# MQTT: libmosquitto (Debian libmosquitto-dev), found through pkg-config.
find_package(PkgConfig REQUIRED)
pkg_check_modules(MOSQUITTO REQUIRED IMPORTED_TARGET libmosquitto)
target_link_libraries(argonaut_fleet PRIVATE PkgConfig::MOSQUITTO)
target_link_libraries(argonaut_fleet PRIVATE argonaut_fleet_foxglove Boost::headers)
# GCC 12 at -O3 reports -Wnull-dereference inside Asio's scheduler: the false positive of Boost
# 1.81 that sensornet/CMakeLists.txt describes.
set_source_files_properties(foxglove_backend.cpp PROPERTIES
                            COMPILE_OPTIONS $<$<CXX_COMPILER_ID:GNU>:-Wno-null-dereference>)
# Only the C interface is exported; the plugin sits next to the program that loads it.
set_target_properties(argonaut_fleet PROPERTIES CXX_VISIBILITY_PRESET hidden
                      VISIBILITY_INLINES_HIDDEN ON
                      LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tools/argonaut)
argonaut_warnings(argonaut_fleet)

# --- DDS (helper dds): the ROS 2 types and argonaut_msgs, generated from msgs/dds/*.idl by
# Cyclone's idlc at build time, compiled once (position-independent, for the plugin and tests).
find_package(CycloneDDS CONFIG REQUIRED)
idlc_generate(TARGET argonaut_dds_idl INCLUDES ${CMAKE_CURRENT_SOURCE_DIR}/msgs/dds
              FILES ${CMAKE_CURRENT_SOURCE_DIR}/msgs/dds/ros2_std.idl
                    ${CMAKE_CURRENT_SOURCE_DIR}/msgs/dds/argonaut_msgs.idl)
get_target_property(argonaut_dds_idl_sources argonaut_dds_idl INTERFACE_SOURCES)
get_target_property(argonaut_dds_idl_include argonaut_dds_idl INTERFACE_INCLUDE_DIRECTORIES)
# idlc's generated C (not held to our C++ warning flags) in a library of its own.
add_library(argonaut_dds_idl_c STATIC ${argonaut_dds_idl_sources})
add_dependencies(argonaut_dds_idl_c argonaut_dds_idl_generate)
set_target_properties(argonaut_dds_idl_c PROPERTIES POSITION_INDEPENDENT_CODE ON
                      C_VISIBILITY_PRESET hidden)
target_include_directories(argonaut_dds_idl_c PUBLIC ${argonaut_dds_idl_include})
target_link_libraries(argonaut_dds_idl_c PUBLIC CycloneDDS::ddsc)
add_library(argonaut_dds_types STATIC dds_convert.cpp)
add_dependencies(argonaut_dds_types argonaut_dds_idl_generate)  # dds_convert.hpp includes them
set_target_properties(argonaut_dds_types PROPERTIES POSITION_INDEPENDENT_CODE ON
                      CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
target_compile_features(argonaut_dds_types PUBLIC cxx_std_20)
target_link_libraries(argonaut_dds_types PUBLIC argonaut_dds_idl_c argonaut_fleet_common)
argonaut_warnings(argonaut_dds_types)
target_link_libraries(argonaut_fleet PRIVATE argonaut_dds_types)
# --- end DDS
install(TARGETS argonaut_fleet LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/argonaut)
