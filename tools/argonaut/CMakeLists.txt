# The argonaut program: the composition root, the only place where modules meet (DESIGN.md 2).
# Each subcommand lives in its own cmd_<name>.cpp and registers itself (command.hpp).
find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json CONFIG REQUIRED)
file(GLOB command_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cpp)
# Everything but main.cpp and the subcommands is one static library, argonaut_tools, which the
# program and the tests link, so each source is compiled once per build. (The cmd_*.cpp files
# register themselves from static initialisers, which a static library would drop: they stay in
# the program.)
set(tools_sources svg.cpp plots.cpp file_source.cpp live_source.cpp live_link.cpp fleet_client.cpp)
if(TARGET argonaut::direction)
  # listen --array, and the hearing node / simulated world behind `demo` and `seek`
  list(APPEND tools_sources listen_direction.cpp hearing_pipeline.cpp hearing_node.cpp
       seek_world.cpp world_svg.cpp multi_world.cpp demo_world.cpp demo_svg.cpp world_bench.cpp robot_config.cpp robot_motion.cpp robot_safety.cpp
       robot_runtime.cpp robot_extsim.cpp robot_drivers.cpp extsim_protocol.cpp)
else()
  list(APPEND tools_sources listen_plain.cpp)
endif()
add_library(argonaut_tools STATIC ${tools_sources})
# multi_world convolves the room's cached responses (FFTW, as audio does)
pkg_check_modules(TOOLS_FFTW3F REQUIRED IMPORTED_TARGET fftw3f)
target_link_libraries(argonaut_tools PRIVATE PkgConfig::TOOLS_FFTW3F)
include(GNUInstallDirs)
target_compile_definitions(argonaut_tools PRIVATE
                           ARGONAUT_FLEET_INSTALL_LIBDIR="${CMAKE_INSTALL_LIBDIR}")
target_include_directories(argonaut_tools PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}
                           PRIVATE ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(argonaut_tools PUBLIC CLI11::CLI11 nlohmann_json::nlohmann_json
                      argonaut_fleet_common ${CMAKE_DL_LIBS})
foreach(module audio phonemes direction direction_events sensornet motion)
  if(TARGET argonaut::${module})
    target_link_libraries(argonaut_tools PUBLIC argonaut::${module})
  endif()
endforeach()
argonaut_warnings(argonaut_tools)
add_executable(argonaut main.cpp ${command_sources})
target_link_libraries(argonaut PRIVATE argonaut_tools)
add_dependencies(argonaut argonaut_fleet)  # the plugin it loads for "fleet" configs
# Start-up (issue 13): the C++ runtime linked in resolves its symbols at link time, not at every
# run (21.0 -> 18.8 M instructions for `listen` on 0.1 s); -O1 makes the linker optimise the
# symbol tables. The sanitizer builds keep the shared runtime (ASan needs it).
if(NOT ARGONAUT_SANITIZE AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_link_options(argonaut PRIVATE -static-libstdc++ -static-libgcc -Wl,-O1)
endif()
target_include_directories(argonaut PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR})
# FFTW wisdom for the receivers' FFTs, made at build time and imported by main.cpp (start-up:
# FFTW_ESTIMATE rebuilds the plans from it instead of searching; fftw_wisdom_gen.cpp says why).
pkg_check_modules(TOOLS_FFTW3F REQUIRED IMPORTED_TARGET fftw3f)
add_executable(argonaut_fftw_wisdom fftw_wisdom_gen.cpp)
target_link_libraries(argonaut_fftw_wisdom PRIVATE argonaut::phonemes PkgConfig::TOOLS_FFTW3F)
if(TARGET argonaut::direction)
  target_link_libraries(argonaut_fftw_wisdom PRIVATE argonaut_tools)
  target_compile_definitions(argonaut_fftw_wisdom PRIVATE ARGONAUT_WISDOM_DIRECTION)
endif()
argonaut_warnings(argonaut_fftw_wisdom)
add_custom_command(OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/fftw_wisdom.inc
                   COMMAND argonaut_fftw_wisdom ${CMAKE_CURRENT_BINARY_DIR}/fftw_wisdom.inc
                   DEPENDS argonaut_fftw_wisdom VERBATIM)
target_sources(argonaut PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/fftw_wisdom.inc)
target_link_libraries(argonaut PRIVATE PkgConfig::TOOLS_FFTW3F)
# `argonaut robot --print-example NAME`: the shipped tools/examples/robot-NAME.json compiled in.
set(robot_examples "")
foreach(name sim hearing motion modbus)
  set(example ${PROJECT_SOURCE_DIR}/tools/examples/robot-${name}.json)
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${example})
  file(READ ${example} text)
  string(APPEND robot_examples "  {\"${name}\", R\"robotjson(${text})robotjson\"},\n")
endforeach()
file(CONFIGURE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/robot_examples.inc CONTENT "${robot_examples}"
     @ONLY)
argonaut_warnings(argonaut)
install(TARGETS argonaut RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# The wheel-motor drivers (issue 10): `modbus` on sensornet's RTU master, `sim` for the simulator.
# A library of their own, so that the tests link exactly what the program runs.
if(TARGET argonaut::sensornet AND TARGET argonaut::motion)
  add_library(argonaut_tools_motor STATIC motor_modbus.cpp motor_sim.cpp)
  target_include_directories(argonaut_tools_motor PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(argonaut_tools_motor PUBLIC argonaut::sensornet argonaut::motion)
  argonaut_warnings(argonaut_tools_motor)
  target_link_libraries(argonaut_tools PUBLIC argonaut_tools_motor)
endif()
