# libFuzzer targets: one per parser. Each module adds its fuzz_<name>.cpp here; a target is
# built when the module it needs exists. Build with the `fuzz` preset (clang).
file(GLOB fuzz_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp)
foreach(source ${fuzz_sources})
  get_filename_component(name ${source} NAME_WE)
  # The first line of each source names its module: "// fuzz: <module>".
  file(STRINGS ${source} first_line LIMIT_COUNT 1)
  string(REGEX REPLACE "^// fuzz: *([a-z_]+).*" "\\1" module "${first_line}")
  if(module STREQUAL "tools")
    # "// fuzz: tools a.cpp b.cpp": a parser of the composition root, built from its sources.
    string(REGEX REPLACE "^// fuzz: *tools *" "" tool_sources "${first_line}")
    separate_arguments(tool_sources)
    list(TRANSFORM tool_sources PREPEND ${PROJECT_SOURCE_DIR}/tools/argonaut/)
    add_executable(${name} ${source} ${tool_sources})
    target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tools/argonaut)
    target_compile_features(${name} PRIVATE cxx_std_20)
    target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  elseif(TARGET argonaut::${module})
    add_executable(${name} ${source})
    target_link_libraries(${name} PRIVATE argonaut::${module})
    target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  endif()
endforeach()
# robot.json (issue 10) is parsed in tools/, not in a module: its target builds the parser's
# source and links what that needs.
if(TARGET fuzz_robot_config)
  find_package(nlohmann_json CONFIG REQUIRED)
  target_sources(fuzz_robot_config PRIVATE ${PROJECT_SOURCE_DIR}/tools/argonaut/robot_config.cpp)
  foreach(f events fleet_config dds_config mqtt_config foxglove_config)  # its "fleet" section
    target_sources(fuzz_robot_config PRIVATE ${PROJECT_SOURCE_DIR}/tools/fleet/${f}.cpp)
  endforeach()
  target_include_directories(fuzz_robot_config PRIVATE ${PROJECT_SOURCE_DIR}/tools/argonaut
                             ${PROJECT_SOURCE_DIR}/tools/fleet)
  target_link_libraries(fuzz_robot_config PRIVATE argonaut::phonemes argonaut::motion
                        argonaut::sensornet nlohmann_json::nlohmann_json)
endif()
