# The Python module's tests (pytest, python3-pytest) and its examples, against Debian's
# interpreter and the module just built (PYTHONPATH = the build tree's python/ folder).
if(TARGET argonaut_python)
  add_test(NAME python_pytest
    COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(python_pytest PROPERTIES LABELS "python" TIMEOUT 300
    ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;ARGONAUT_PY_STUBS=${PROJECT_SOURCE_DIR}/tools/python/stubs;ARGONAUT_PY_EXAMPLES=${PROJECT_SOURCE_DIR}/tools/examples/python;ARGONAUT_PY_SOLVER_REFERENCE=$<TARGET_FILE:argonaut_py_solver_reference>;MPLBACKEND=Agg;PYTHONDONTWRITEBYTECODE=1;ARGONAUT_PY_CMAKE=${CMAKE_COMMAND};ARGONAUT_PY_BUILD=${PROJECT_BINARY_DIR}")
endif()
