include(GoogleTest)
add_executable(test_nav_core
  test_strapdown.cpp
  test_jacobian.cpp
  test_ekf.cpp
  test_navigator.cpp
  test_array_fusion.cpp
  test_array_fusion_robust.cpp
  test_mag.cpp
  test_detmath.cpp
  test_fixed_point.cpp
  test_step_cov.cpp
)
target_link_libraries(test_nav_core PRIVATE insole_nav insole_warnings GTest::gtest_main)
gtest_discover_tests(test_nav_core PROPERTIES LABELS unit)

if(TARGET insole_synth)
  # The core's sources are compiled into this test with EIGEN_RUNTIME_NO_MALLOC, so Eigen's
  # heap check is live inside the navigator itself, not only in the test's own code.
  add_executable(test_replay_core test_replay_core.cpp ${PROJECT_SOURCE_DIR}/firmware/nav/src/navigator.cpp
    ${PROJECT_SOURCE_DIR}/firmware/nav/src/navigator_heading.cpp)
  target_include_directories(test_replay_core PRIVATE ${PROJECT_SOURCE_DIR}/firmware/nav/include
    ${PROJECT_SOURCE_DIR}/sim/app)
  target_compile_definitions(test_replay_core PRIVATE EIGEN_RUNTIME_NO_MALLOC)
  target_compile_options(test_replay_core PRIVATE -UNDEBUG)  # keep eigen_assert live
  target_link_libraries(test_replay_core PRIVATE insole_synth Eigen3::Eigen insole_warnings GTest::gtest_main)
  gtest_discover_tests(test_replay_core PROPERTIES LABELS unit)
endif()

include(${PROJECT_SOURCE_DIR}/firmware/protocol/tests.cmake)

# Magnetic heading aid end to end on the simulator (calibration walk, short office run).
if(TARGET insole)
  add_test(NAME mag_sim_calibration_and_office
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_mag_sim.sh $<TARGET_FILE:insole> ${CMAKE_CURRENT_BINARY_DIR}/mag_sim)
  set_tests_properties(mag_sim_calibration_and_office PROPERTIES LABELS unit TIMEOUT 300)
  add_test(NAME mag_roc_mall_short
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_mag_roc.sh $<TARGET_FILE:insole> ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/mag_roc)
  set_tests_properties(mag_roc_mall_short PROPERTIES LABELS unit TIMEOUT 300)
  # valgrind memcheck of calibrate and replay (uninitialised reads): label memcheck, which the
  # sanitizer preset leaves out (valgrind cannot run an ASan binary).
  add_test(NAME memcheck_replay_and_calibrate
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_memcheck.sh $<TARGET_FILE:insole> ${CMAKE_CURRENT_BINARY_DIR}/memcheck)
  set_tests_properties(memcheck_replay_and_calibrate PROPERTIES LABELS memcheck TIMEOUT 900 SKIP_RETURN_CODE 77)
endif()

# Invalid magnetometer calibration files are refused by name (insole replay --calib).
if(TARGET insole)
  add_test(NAME mag_calibration_file_invalid
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_mag_calib_file.sh $<TARGET_FILE:insole> ${CMAKE_CURRENT_BINARY_DIR}/mag_calib_file)
  set_tests_properties(mag_calibration_file_invalid PROPERTIES LABELS unit TIMEOUT 120)
  add_test(NAME mag_calibration_residual_gate
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_mag_calib_gate.sh $<TARGET_FILE:insole> ${CMAKE_CURRENT_BINARY_DIR}/mag_calib_gate)
  set_tests_properties(mag_calibration_residual_gate PROPERTIES LABELS unit TIMEOUT 120)
endif()
