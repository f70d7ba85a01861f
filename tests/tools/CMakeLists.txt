# Tests of the composition root (tools/argonaut): the hearing node's wire and register map, and
# the demo end to end.

# The wheel-motor drivers (tools/argonaut/motor_*): the sim driver and the Modbus driver's pure
# parts (unit), and the Modbus driver against motor_slave, a libmodbus slave that plays a pair of
# wheel-hub drives with a command watchdog, over socat pty pairs (integration).
if(TARGET argonaut_tools_motor)
  pkg_check_modules(MOTOR_MODBUS REQUIRED IMPORTED_TARGET libmodbus)
  add_executable(motor_slave motor_slave.c)
  target_link_libraries(motor_slave PRIVATE PkgConfig::MOTOR_MODBUS m)
  target_compile_options(motor_slave PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
                         $<$<BOOL:${ARGONAUT_WERROR}>:-Werror>)
  # The test peer's own exit codes: 2 for bad options, 1 for a port that cannot be opened.
  add_test(NAME motor_slave_exit_codes COMMAND sh -c
    "$<TARGET_FILE:motor_slave> --bogus 2>/dev/null; a=$?; \
     $<TARGET_FILE:motor_slave> --path /dev/null --watchdog-ms 0 2>/dev/null; b=$?; \
     $<TARGET_FILE:motor_slave> --path /dev/null --map quad 2>/dev/null; c=$?; \
     $<TARGET_FILE:motor_slave> --path /nonexistent/ttyMOTOR 2>/dev/null; d=$?; \
     echo $a $b $c $d; test $a -eq 2 && test $b -eq 2 && test $c -eq 2 && test $d -eq 1")
  set_tests_properties(motor_slave_exit_codes PROPERTIES LABELS unit TIMEOUT 30)
  argonaut_test(tools_motor_unit_test SOURCES motor_unit_test.cpp LIBS argonaut_tools_motor)
  argonaut_test(tools_motor_modbus_test SOURCES motor_modbus_test.cpp LIBS argonaut_tools_motor
                LABELS integration)
  if(TARGET tools_motor_modbus_test)  # not made when integration tests are off
    target_compile_definitions(tools_motor_modbus_test PRIVATE
                               MOTOR_SLAVE="$<TARGET_FILE:motor_slave>")
    add_dependencies(tools_motor_modbus_test motor_slave)
  endif()
  argonaut_alloc_test(tools_motor_alloc_test SOURCES motor_alloc_test.cpp LIBS argonaut_tools_motor)
  if(TARGET tools_motor_alloc_test)
    target_compile_definitions(tools_motor_alloc_test PRIVATE MOTOR_SLAVE="$<TARGET_FILE:motor_slave>")
    add_dependencies(tools_motor_alloc_test motor_slave)
  endif()
endif()
if(TARGET argonaut::phonemes)
  argonaut_test(phonemes_wire_test SOURCES phonemes_wire_test.cpp LIBS argonaut::phonemes)
  argonaut_test(tools_text_escape_test SOURCES text_escape_test.cpp)
  target_include_directories(tools_text_escape_test PRIVATE ${PROJECT_SOURCE_DIR}/tools/argonaut)
  target_compile_features(tools_text_escape_test PRIVATE cxx_std_20)
endif()
if(TARGET argonaut::direction AND TARGET argonaut::sensornet AND TARGET argonaut::motion)
  argonaut_test(tools_hearing_test
    SOURCES hearing_test.cpp
    LIBS argonaut_tools argonaut::phonemes argonaut::direction argonaut::sensornet)
  target_include_directories(tools_hearing_test PRIVATE ${PROJECT_SOURCE_DIR}/tools/argonaut)
  # The one hearing pipeline: history ring, frame-to-Cue, listen's and the node's paths agree.
  argonaut_test(tools_hearing_pipeline_test
    SOURCES hearing_pipeline_test.cpp
    LIBS argonaut_tools argonaut::audio argonaut::phonemes argonaut::direction argonaut::sensornet)
  target_include_directories(tools_hearing_pipeline_test PRIVATE
                             ${PROJECT_SOURCE_DIR}/tools/argonaut)
  # Its steady state allocates nothing (malloc counted; not in the ASan build).
  argonaut_alloc_test(tools_pipeline_alloc_test
    SOURCES pipeline_alloc_test.cpp
    LIBS argonaut_tools argonaut::audio argonaut::phonemes argonaut::direction)
  if(TARGET tools_pipeline_alloc_test)
    target_include_directories(tools_pipeline_alloc_test PRIVATE
                               ${PROJECT_SOURCE_DIR}/tools/argonaut)
  endif()
endif()
if(TARGET argonaut::direction AND TARGET argonaut::motion)
  # Several robots in one room (issue 14): the world, and the link benchmarks' short forms.
  argonaut_test(tools_multi_world_test SOURCES multi_world_test.cpp
    LIBS argonaut_tools argonaut::motion argonaut::phonemes LABELS integration)
  if(TARGET tools_multi_world_test)
    target_include_directories(tools_multi_world_test PRIVATE ${PROJECT_SOURCE_DIR}/tools/argonaut)
  endif()
endif()
if(ARGONAUT_BUILD_INTEGRATION_TESTS AND TARGET argonaut AND TARGET argonaut::direction)
  # Every SVG the CLI writes: well-formed (xmllint) with ticks, axis labels and a legend.
  argonaut_test(tools_svg_test
    SOURCES svg_test.cpp
    LIBS argonaut_tools argonaut::audio argonaut::phonemes argonaut::direction LABELS integration)
  target_include_directories(tools_svg_test PRIVATE ${PROJECT_SOURCE_DIR}/tools/argonaut)
  target_compile_definitions(tools_svg_test PRIVATE ARGONAUT_BIN="$<TARGET_FILE:argonaut>")
  add_dependencies(tools_svg_test argonaut)
  # GCC 12 at -O1 with the sanitizers warns maybe-uninitialized inside libstdc++'s <regex>
  # (std::function in its NFA states): a false positive in the library, not in this test.
  target_compile_options(tools_svg_test PRIVATE $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)
endif()
if(TARGET argonaut)
  # Issue 13: start-up and decode cost in callgrind instructions (never wall time), under 10 s.
  # The bounds are for the optimised build (sanitizers multiply the counts; valgrind cannot run
  # them).
  if(NOT ARGONAUT_SANITIZE AND CMAKE_BUILD_TYPE STREQUAL "Release")
    add_test(NAME decode_instructions COMMAND bash
             ${CMAKE_CURRENT_SOURCE_DIR}/decode_instructions_test.sh $<TARGET_FILE:argonaut>)
    set_tests_properties(decode_instructions PROPERTIES LABELS integration TIMEOUT 120)
  endif()
  # Never a wrong text: spliced, jammed and mixed multi-frame texts, wrong alphabets, binary.
  add_test(NAME cli_trust COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/trust_cli_test.sh
           $<TARGET_FILE:argonaut>)
  set_tests_properties(cli_trust PROPERTIES LABELS "cli" TIMEOUT 300)
  # Live audio in the CLI through a private PulseAudio null sink: devices, --device, say --play
  # into listen --live, Ctrl-C, pipes into listen - (77 only when PulseAudio is not installed).
  # No leak check: PortAudio's dlopened ALSA/JACK plugins leak from an "<unknown module>".
  add_test(NAME cli_live COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/live_cli_test.sh
           $<TARGET_FILE:argonaut>)
  # RUN_SERIAL (also cli_link, audio_live_overrun): real-time audio keeps its margins when the
  # suite's own other test does not compete for the second core.
  set_tests_properties(cli_live PROPERTIES LABELS "cli" TIMEOUT 180 SKIP_RETURN_CODE 77 RUN_SERIAL TRUE
                       ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0")
  # The link layer live: say --ack and its peer listen --live --ack-as through a private
  # PulseAudio null sink; no peer: exit 1 after the retries (77 only without PulseAudio).
  add_test(NAME cli_link COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/link_cli_test.sh
           $<TARGET_FILE:argonaut>)
  set_tests_properties(cli_link PROPERTIES LABELS "cli" TIMEOUT 180 SKIP_RETURN_CODE 77 RUN_SERIAL TRUE
                       ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0")
  # The CLI on real users' inputs: streams, cut files, endless stdin, stereo (runs the binary).
  argonaut_test(listen_input_test SOURCES listen_input_test.cpp
    LIBS argonaut::audio argonaut::phonemes)
  target_compile_definitions(listen_input_test PRIVATE ARGONAUT_CLI="$<TARGET_FILE:argonaut>")
  add_dependencies(listen_input_test argonaut)
  # the five stages of the conversation, in order, and what each robot heard (issue 14)
  add_test(NAME demo_end_to_end
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/demo_test.sh $<TARGET_FILE:argonaut>
                   ${CMAKE_CURRENT_BINARY_DIR}/demo-out)
  set_tests_properties(demo_end_to_end PROPERTIES LABELS integration TIMEOUT 300)
  # the demo's robustness over seeds that failed before (stage 5's clearances, a wall, a stop
  # on two bearings): each exits 0 with every stage ok (~15 s of CPU)
  add_test(NAME demo_seeds
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/demo_seeds_test.sh $<TARGET_FILE:argonaut>
                   ${CMAKE_CURRENT_BINARY_DIR}/demo-seeds-out 3 5 15)
  set_tests_properties(demo_seeds PROPERTIES LABELS integration TIMEOUT 300)
  add_test(NAME seek_fast COMMAND $<TARGET_FILE:argonaut> seek --fast --quiet
           --csv ${CMAKE_CURRENT_BINARY_DIR}/seek.csv --svg ${CMAKE_CURRENT_BINARY_DIR}/seek.svg)
  set_tests_properties(seek_fast PROPERTIES LABELS integration TIMEOUT 120)
  # homing on the audio path, a few fixed scenes (issue 14; the full run: tools/bench-homing.sh)
  add_test(NAME seek_homing COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/seek_homing_test.sh
           $<TARGET_FILE:argonaut> 1002 1008 1011)
  set_tests_properties(seek_homing PROPERTIES LABELS integration TIMEOUT 180)
  # the SVGs those two wrote are well-formed XML
  set_tests_properties(demo_end_to_end PROPERTIES FIXTURES_SETUP demo_out)
  set_tests_properties(seek_fast PROPERTIES FIXTURES_SETUP seek_out)
  add_test(NAME demo_svg_xml COMMAND xmllint --noout ${CMAKE_CURRENT_BINARY_DIR}/demo-out/path.svg)
  set_tests_properties(demo_svg_xml PROPERTIES LABELS integration FIXTURES_REQUIRED demo_out)
  add_test(NAME seek_svg_xml COMMAND xmllint --noout ${CMAKE_CURRENT_BINARY_DIR}/seek.svg)
  set_tests_properties(seek_svg_xml PROPERTIES LABELS integration FIXTURES_REQUIRED seek_out)
  # plan and seek: bad numbers -> 2, unwritable output -> 1, nothing written unasked, the
  # README's and --help's examples (issue 9)
  add_test(NAME cli_plan_seek
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_plan_seek_test.sh $<TARGET_FILE:argonaut>
                   ${PROJECT_SOURCE_DIR}/README.md)
  set_tests_properties(cli_plan_seek PROPERTIES LABELS integration TIMEOUT 300)
endif()
# The program end to end (tests/tools/cli_test.py): every example of README.md and of every
# --help, the exit codes of say/listen/locate/bus/phonemes, and seeded random options for every
# command (exit 0/1/2 only, peak RSS <= 200 MB). Label "cli": also run by the ASan preset, there
# without the full simulations among the examples and without the RSS bound (ASan's shadow memory).
if(TARGET argonaut)
  find_package(Python3 COMPONENTS Interpreter REQUIRED)
  set(cli_test ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.py
      --argonaut $<TARGET_FILE:argonaut> --source-dir ${PROJECT_SOURCE_DIR})
  if(ARGONAUT_SANITIZE)
    set(cli_env ARGONAUT_TEST_TIME_SCALE=6)
    add_test(NAME cli_examples COMMAND ${cli_test} examples --fast-only)
    add_test(NAME cli_fuzz COMMAND ${cli_test} fuzz --seed 9 --runs 96 --rss-limit-mb 0 --budget-s 180)
  else()
    set(cli_env ARGONAUT_TEST_TIME_SCALE=1)
    add_test(NAME cli_examples COMMAND ${cli_test} examples)
    add_test(NAME cli_fuzz COMMAND ${cli_test} fuzz --seed 9 --runs 160 --rss-limit-mb 200 --budget-s 100)
  endif()
  add_test(NAME cli_e2e COMMAND ${cli_test} e2e)
  set_tests_properties(cli_examples cli_fuzz cli_e2e PROPERTIES LABELS cli TIMEOUT 900
                       ENVIRONMENT "${cli_env}")
endif()
# The external-simulator protocol's codec (docs/EXTSIM.md).
argonaut_test(tools_extsim_test SOURCES extsim_test.cpp LIBS argonaut_tools)
target_include_directories(tools_extsim_test PRIVATE ${PROJECT_SOURCE_DIR}/tools/argonaut)
target_compile_features(tools_extsim_test PRIVATE cxx_std_20)
# `argonaut robot` (issue 10): robot.json parsed strictly, and the motion-control node with its
# safety stops and latency on an injected clock (a fake motor driver, no bus, no sleeps).
if(TARGET argonaut::direction AND TARGET argonaut::sensornet AND TARGET argonaut::motion)
  find_package(nlohmann_json CONFIG REQUIRED)
  argonaut_test(tools_robot_motion_test
    SOURCES robot_motion_test.cpp
    LIBS argonaut_tools argonaut::motion nlohmann_json::nlohmann_json)
  target_include_directories(tools_robot_motion_test PRIVATE ${PROJECT_SOURCE_DIR}/tools/argonaut)
  argonaut_test(tools_robot_config_test
    SOURCES robot_config_test.cpp
    LIBS argonaut_tools argonaut::direction argonaut::phonemes argonaut::motion argonaut::sensornet
         nlohmann_json::nlohmann_json)
  target_include_directories(tools_robot_config_test PRIVATE ${PROJECT_SOURCE_DIR}/tools/argonaut)
  target_compile_definitions(tools_robot_config_test PRIVATE
    ARGONAUT_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/tools/examples")
endif()
if(TARGET argonaut)
  # `argonaut robot`: --check, one process vs two over a pty pair (same events, same order),
  # two over TCP, three (with a central node), e-stop over the bus and on stdin, SIGTERM (socat,
  # about 60 s of mostly waiting: the audio runs in real time).
  add_test(NAME cli_robot COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/robot_test.sh
           $<TARGET_FILE:argonaut> ${PROJECT_SOURCE_DIR})
  set_tests_properties(cli_robot PROPERTIES LABELS integration TIMEOUT 180)
  # `argonaut robot` with a fleet (issue 11), hermetic: a fake fleet plugin (a MODULE library
  # implementing tools/fleet/fleet_abi.h) records the events and injects estop/twist/say/goal
  # commands; seeking and teleop runs (about 12 s, the audio in real time).
  find_package(Threads REQUIRED)
  find_package(nlohmann_json CONFIG REQUIRED)
  add_library(fake_fleet_plugin MODULE fake_fleet_plugin.cpp)
  target_include_directories(fake_fleet_plugin PRIVATE ${PROJECT_SOURCE_DIR}/tools/fleet)
  target_link_libraries(fake_fleet_plugin PRIVATE nlohmann_json::nlohmann_json Threads::Threads)
  set_target_properties(fake_fleet_plugin PROPERTIES CXX_VISIBILITY_PRESET hidden
                        VISIBILITY_INLINES_HIDDEN ON)
  argonaut_warnings(fake_fleet_plugin)
  add_test(NAME cli_robot_fleet COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/robot_fleet_test.sh
           $<TARGET_FILE:argonaut> $<TARGET_FILE:fake_fleet_plugin> ${PROJECT_SOURCE_DIR})
  set_tests_properties(cli_robot_fleet PROPERTIES LABELS cli TIMEOUT 120)
  # Issue 14's live pair: two `argonaut robot` processes with phonemes.link on one private
  # PulseAudio null sink exchange acknowledged messages both ways (each hears both speakers);
  # delivered once each, none taken from its own speaker (77 only without PulseAudio; about
  # 40 s of real-time audio, so release only: label integration).
  add_test(NAME cli_robot_link COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/robot_link_test.sh
           $<TARGET_FILE:argonaut>)
  set_tests_properties(cli_robot_link PROPERTIES LABELS integration TIMEOUT 300 SKIP_RETURN_CODE 77
                       RUN_SERIAL TRUE ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0")
  # `argonaut bus send / echo / nodes / --monitor --json` over loopback TCP links (connect,
  # listen, reconnect), config errors, and `bus send --estop` into a running robot (about 20 s).
  add_test(NAME cli_bus COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/bus_cli_test.sh
           $<TARGET_FILE:argonaut> ${PROJECT_SOURCE_DIR})
  set_tests_properties(cli_bus PROPERTIES LABELS cli TIMEOUT 120)
endif()
if(TARGET argonaut)
  # `argonaut robot --extsim -` stepped by the example simulator (tools/examples/extsim_client.py),
  # and hostile streams (docs/EXTSIM.md).
  add_test(NAME cli_extsim COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/extsim_cli_test.py
           $<TARGET_FILE:argonaut> ${PROJECT_SOURCE_DIR})
  set_tests_properties(cli_extsim PROPERTIES LABELS integration TIMEOUT 300)
endif()
if(TARGET argonaut AND TARGET motor_slave)
  # `argonaut robot` on Modbus drives (motor_slave over a socat pty): set-points, encoders to
  # odometry, a stop at the end, and kill -9 leaving the drives' watchdog to stop the wheels.
  add_test(NAME cli_robot_modbus COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/robot_modbus_test.sh
           $<TARGET_FILE:argonaut> $<TARGET_FILE:motor_slave>)
  set_tests_properties(cli_robot_modbus PROPERTIES LABELS integration TIMEOUT 180)
endif()
