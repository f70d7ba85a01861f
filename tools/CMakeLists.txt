# The fleet bridges first: argonaut_tools links their config reader, argonaut loads the plugin.
find_package(nlohmann_json CONFIG REQUIRED)
find_package(Threads REQUIRED)
add_subdirectory(fleet)
add_subdirectory(argonaut)
# The Python module over the public API and the hearing pipeline (issue 12).
if(ARGONAUT_BUILD_PYTHON)
  add_subdirectory(python)
endif()
