# The install test: installs the build tree into a scratch prefix, moves the prefix elsewhere
# (a relocated install must still work), checks that the exported link interface names no
# absolute path (every dependency is an imported target found by argonautConfig.cmake on the
# consumer's machine), then configures, builds and runs tests/consumer: one program per exported
# target, each linking only that target.
#   cmake -DSOURCE_DIR=... -DBINARY_DIR=... -DWORK_DIR=... [-DCXX_COMPILER=...] -P run.cmake
function(run what)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "consumer: ${what} failed (${rc})")
  endif()
endfunction()

file(REMOVE_RECURSE ${WORK_DIR})
run("cmake --install" ${CMAKE_COMMAND} --install ${BINARY_DIR} --prefix ${WORK_DIR}/staging)
file(RENAME ${WORK_DIR}/staging ${WORK_DIR}/prefix)

file(GLOB_RECURSE exports ${WORK_DIR}/prefix/*/argonautTargets*.cmake)
if(NOT exports)
  message(FATAL_ERROR "consumer: no argonautTargets.cmake installed")
endif()
foreach(f ${exports})
  file(STRINGS ${f} lines REGEX "INTERFACE_LINK_LIBRARIES")
  foreach(line ${lines})
    if(line MATCHES "[\";]/" OR line MATCHES "${SOURCE_DIR}|${BINARY_DIR}")
      message(FATAL_ERROR "consumer: ${f} links by absolute path: ${line}")
    endif()
  endforeach()
endforeach()

set(configure ${CMAKE_COMMAND} -S ${SOURCE_DIR}/tests/consumer -B ${WORK_DIR}/build
    -DCMAKE_PREFIX_PATH=${WORK_DIR}/prefix -DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF
    -DCMAKE_BUILD_TYPE=Release)
if(CXX_COMPILER)
  list(APPEND configure -DCMAKE_CXX_COMPILER=${CXX_COMPILER})
endif()
if(GENERATOR)
  list(APPEND configure -G ${GENERATOR})
endif()
run("consumer configure" ${configure})
run("consumer build" ${CMAKE_COMMAND} --build ${WORK_DIR}/build)
file(READ ${WORK_DIR}/build/consumers.txt consumers)
foreach(name ${consumers})
  run("consumer_${name}" ${WORK_DIR}/build/consumer_${name})
endforeach()
list(LENGTH consumers n)
message(STATUS "consumer: ${n} exported targets each built and ran from a relocated install")
