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

# The Cortex-M4 images of the qemu-labelled tests, built once as their fixture (see
# tests/qemu/build_images.sh): two of those tests started together by ctest -j2 otherwise ran two
# ninja builds in the one build/stm32f405 tree.
find_program(INSOLE_QEMU_ARM qemu-system-arm)
find_program(INSOLE_ARM_GXX arm-none-eabi-g++)
if(INSOLE_QEMU_ARM AND INSOLE_ARM_GXX AND NOT INSOLE_CORE_ONLY)
  add_test(NAME stm32f405_images COMMAND bash ${PROJECT_SOURCE_DIR}/tests/qemu/build_images.sh ${PROJECT_SOURCE_DIR})
  set_tests_properties(stm32f405_images PROPERTIES LABELS qemu TIMEOUT 1800 FIXTURES_SETUP insole_m4_images)
endif()
