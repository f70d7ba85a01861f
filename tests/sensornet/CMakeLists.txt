# sensornet tests: one executable per layer (unit), plus script-driven integration tests.
function(sensornet_test name)
  argonaut_test(${name} SOURCES ${ARGN} LIBS argonaut::sensornet LABELS sensornet)
  target_compile_options(${name} PRIVATE $<$<CXX_COMPILER_ID:GNU>:-Wno-null-dereference>)
endfunction()
sensornet_test(sensornet_core_test core_test.cpp)
sensornet_test(sensornet_serial_test serial_test.cpp)
