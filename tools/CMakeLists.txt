add_subdirectory(argonaut)
# The Python module over the public API and the hearing pipeline (issue 12).
if(ARGONAUT_BUILD_PYTHON)
  add_subdirectory(python)
endif()
