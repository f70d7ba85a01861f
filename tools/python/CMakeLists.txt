# The Python module `argonaut` (issue 12): pybind11 over the modules' public API and tools'
# hearing pipeline. Built and tested against Debian's interpreter, /usr/bin/python3 (with
# python3-numpy), never whatever python3 comes first on PATH (a pyenv shim may lack numpy).
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The interpreter the module is built for")
endif()
set(PYBIND11_FINDPYTHON ON)
find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 2.10 CONFIG REQUIRED)

# The hearing pipeline comes from the static argonaut_tools, linked into a shared module: its
# objects (and the motor drivers') must be position-independent.
set_target_properties(argonaut_tools PROPERTIES POSITION_INDEPENDENT_CODE ON)
if(TARGET argonaut_tools_motor)
  set_target_properties(argonaut_tools_motor PROPERTIES POSITION_INDEPENDENT_CODE ON)
endif()

# NO_EXTRAS: no LTO (its link step would cost CI a minute for nothing measurable here).
pybind11_add_module(argonaut_python MODULE NO_EXTRAS
  src/module.cpp src/py_audio.cpp src/py_phonemes.cpp src/py_direction.cpp src/py_motion.cpp
  src/py_hearing.cpp)
set_target_properties(argonaut_python PROPERTIES OUTPUT_NAME argonaut
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python)
target_link_libraries(argonaut_python PRIVATE argonaut_tools argonaut::audio argonaut::phonemes
                      argonaut::direction argonaut::motion)
argonaut_warnings(argonaut_python)
# The build tree's package dir holds the stubs next to the module, as an install does.
add_custom_command(TARGET argonaut_python POST_BUILD
  COMMAND ${CMAKE_COMMAND} -E copy_directory ${CMAKE_CURRENT_SOURCE_DIR}/stubs/argonaut
          ${PROJECT_BINARY_DIR}/python/argonaut-stubs)

# Where `cmake --install` puts it: Debian's python3 searches /usr/lib/python3/dist-packages for
# the /usr prefix and /usr/local/lib/python3.X/dist-packages for /usr/local (the default).
if(CMAKE_INSTALL_PREFIX STREQUAL "/usr")
  set(default_py_dir lib/python3/dist-packages)
else()
  set(default_py_dir lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/dist-packages)
endif()
set(ARGONAUT_PYTHON_INSTALL_DIR ${default_py_dir} CACHE STRING
    "Install directory of the Python module, relative to the prefix")
install(TARGETS argonaut_python LIBRARY DESTINATION ${ARGONAUT_PYTHON_INSTALL_DIR})
install(DIRECTORY stubs/argonaut/ DESTINATION ${ARGONAUT_PYTHON_INSTALL_DIR}/argonaut-stubs)

# A tiny C++ program printing solver results, which the tests compare with the module's.
if(ARGONAUT_BUILD_TESTS)
  add_executable(argonaut_py_solver_reference solver_reference.cpp)
  target_link_libraries(argonaut_py_solver_reference PRIVATE argonaut::motion)
  argonaut_warnings(argonaut_py_solver_reference)
endif()
