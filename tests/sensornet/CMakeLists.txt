# sensornet tests: one executable per layer (unit), plus script-driven integration tests.
function(sensornet_test name)
  argonaut_test(${name} SOURCES ${ARGN} LIBS argonaut::sensornet LABELS sensornet)
  target_compile_options(${name} PRIVATE $<$<CXX_COMPILER_ID:GNU>:-Wno-null-dereference>)
endfunction()
sensornet_test(sensornet_core_test core_test.cpp)
sensornet_test(sensornet_serial_test serial_test.cpp)
pkg_check_modules(MODBUS_TEST REQUIRED IMPORTED_TARGET libmodbus)
sensornet_test(sensornet_modbus_test modbus_test.cpp)
target_link_libraries(sensornet_modbus_test PRIVATE PkgConfig::MODBUS_TEST)
sensornet_test(sensornet_star_test star_test.cpp)
sensornet_test(sensornet_can_test can_test.cpp)
if(ARGONAUT_BUILD_INTEGRATION_TESTS)
# The SocketCAN runner used by can_qemu.sh (inside the qemu guest, or directly on a host with vcan).
add_executable(sensornet_can_socket can_socket_run.cpp)
target_link_libraries(sensornet_can_socket PRIVATE argonaut::sensornet)
argonaut_warnings(sensornet_can_socket)
# CI size: 1e4 CAN frames per run (the 1e5 figure is a documented benchmark command).
add_test(NAME sensornet_can_qemu
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/can_qemu.sh $<TARGET_FILE:sensornet_can_socket> 10000)
set_tests_properties(sensornet_can_qemu PROPERTIES LABELS "integration;sensornet" SKIP_RETURN_CODE 77 TIMEOUT 300)
endif()
sensornet_test(sensornet_restart_test restart_test.cpp)
