find_package(GTest CONFIG REQUIRED)
# Integration tests (label "integration": real peers, long scenes) are built and registered
# unless this is OFF, as in the asan preset, which runs only the unit and CLI tests.
option(ARGONAUT_BUILD_INTEGRATION_TESTS "Build the integration tests" ON)
include(GoogleTest)

# argonaut_test(<name> SOURCES ... LIBS ...): one GoogleTest executable, registered with CTest.
function(argonaut_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS;LABELS" ${ARGN})
  # The sanitizer build runs only the unit and CLI tests: it does not build the others.
  if("integration" IN_LIST ARG_LABELS AND NOT ARGONAUT_BUILD_INTEGRATION_TESTS)
    return()
  endif()
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE GTest::gtest GTest::gtest_main ${ARG_LIBS})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../support)
  argonaut_warnings(${name})
  # Allocation-counting tests replace the global operator new/delete; GCC 12 then reports
  # -Wmismatched-new-delete on gtest's own `new TestClass` (a false positive, seen at -O1).
  target_compile_options(${name} PRIVATE $<$<CXX_COMPILER_ID:GNU>:-Wno-mismatched-new-delete>)
  # Every test is a unit test (also run under ASan in CI) unless it says "integration" or
  # "alloc" (argonaut_alloc_test: never in the ASan build).
  if("integration" IN_LIST ARG_LABELS OR "alloc" IN_LIST ARG_LABELS)
    set(labels ${ARG_LABELS})
  else()
    set(labels unit ${ARG_LABELS})
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  # Labels are set after discovery: gtest_discover_tests(PROPERTIES LABELS "a;b") keeps only
  # the first label (CMake 3.25 re-splits the list when it writes the test file), so a file
  # included after its own sets every label on the tests it found (${name}_TESTS).
  set(label_file ${CMAKE_CURRENT_BINARY_DIR}/${name}_labels.cmake)
  file(WRITE ${label_file}
       "if(DEFINED ${name}_TESTS)\n  set_tests_properties(\${${name}_TESTS} PROPERTIES LABELS \"${labels}\")\nendif()\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${label_file})
endfunction()

# argonaut_alloc_test(<name> SOURCES ... LIBS ...): a test that counts allocations with the
# process-wide malloc replacement (support/alloc_hooks.hpp), which sees operator new and the
# malloc calls inside libfec, FFTW and libsoxr. Label "alloc". It runs in every build except the
# ASan one, where it is neither built nor registered: ASan's interceptors own malloc there.
function(argonaut_alloc_test name)
  if(ARGONAUT_SANITIZE)
    return()
  endif()
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  argonaut_test(${name} SOURCES ${ARG_SOURCES} LIBS ${ARG_LIBS} argonaut_alloc_hooks LABELS alloc)
endfunction()

# One folder per module, mirroring the module's headers.
foreach(module support audio phonemes direction sensornet motion tools fleet python)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()

# find_package(argonaut) from another CMake project, against a relocated install of this build
# tree: one consumer program per exported target (tests/consumer/run.cmake).
if(NOT ARGONAUT_SANITIZE AND TARGET argonaut_phonemes)
  add_test(NAME consumer_find_package
    COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DBINARY_DIR=${PROJECT_BINARY_DIR}
            -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer -DCXX_COMPILER=${CMAKE_CXX_COMPILER}
            "-DGENERATOR=${CMAKE_GENERATOR}" -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run.cmake)
  set_tests_properties(consumer_find_package PROPERTIES LABELS "integration" TIMEOUT 600)
endif()
