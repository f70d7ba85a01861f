# sensornet: payload-agnostic transport over serial (RS-232/RS-485), Modbus RTU, CAN, star hubs
# and TCP telemetry, on one Boost.Asio io_context. Depends on no other argonaut module.
find_package(Boost 1.81 REQUIRED)
find_package(Threads REQUIRED)
pkg_check_modules(MODBUS REQUIRED IMPORTED_TARGET libmodbus)
argonaut_module(sensornet SOURCES
  src/clock.cpp src/core.cpp src/loopback.cpp src/node.cpp src/serial.cpp src/fault.cpp src/modbus.cpp src/star.cpp src/can.cpp)
# Asio types (io_context, stream_descriptor, steady_timer) appear in the public headers.
target_link_libraries(argonaut_sensornet PUBLIC Boost::headers Threads::Threads
                                         PRIVATE PkgConfig::MODBUS util)
# GCC 12 at -O3 reports -Wnull-dereference inside Asio's scheduler (inlined into our code): a
# known false positive of Boost 1.81 headers, not of our code.
target_compile_options(argonaut_sensornet PRIVATE $<$<CXX_COMPILER_ID:GNU>:-Wno-null-dereference>)
# The same false positive appears in every consumer that instantiates Asio through our headers.
target_compile_options(argonaut_sensornet INTERFACE
  $<BUILD_INTERFACE:$<$<CXX_COMPILER_ID:GNU>:-Wno-null-dereference>>)
