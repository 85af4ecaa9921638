find_package(GTest REQUIRED)
add_subdirectory(unit)
if(TARGET insole)
  add_subdirectory(realdata)
  add_subdirectory(fixed)
  # tools/plots on small synthetic inputs (PNG written, inputs counted).
  set(_plots_py ${INSOLE_PYTHON})
  if(NOT _plots_py)
    set(_plots_py ${PROJECT_SOURCE_DIR}/build/venv/bin/python)
  endif()
  add_test(NAME py_test_plots
    COMMAND ${_plots_py} -m pytest -q -rs -p no:cacheprovider ${PROJECT_SOURCE_DIR}/tests/py/test_plots.py)
  set_tests_properties(py_test_plots PROPERTIES LABELS py TIMEOUT 300 ENVIRONMENT "INSOLE_PYTHON=${_plots_py}")
endif()
