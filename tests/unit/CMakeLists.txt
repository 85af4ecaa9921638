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
  test_height_aid.cpp
)
target_link_libraries(test_nav_core PRIVATE insole_nav insole_warnings GTest::gtest_main)
gtest_discover_tests(test_nav_core PROPERTIES LABELS unit)

if(TARGET insole_synth)
  # The core variant compiled with EIGEN_RUNTIME_NO_MALLOC and eigen_assert live (-UNDEBUG), so
  # Eigen's heap check runs inside the navigator itself, not only in the test's own code. The
  # sanitizer build links the product's variant instead: ASan owns operator new there, so neither
  # heap check could run, and a third compile of the core under ASan cost two minutes of the
  # sanitizer stage; the replays still run there for memory errors.
  if(INSOLE_SANITIZE)
    set(_replay_core_nav insole_nav)
  else()
    set(_replay_core_nav insole_nav_nomalloc)
  endif()
  add_executable(test_replay_core test_replay_core.cpp)
  target_include_directories(test_replay_core PRIVATE ${PROJECT_SOURCE_DIR}/sim/app)
  target_link_libraries(test_replay_core PRIVATE ${_replay_core_nav} insole_synth Eigen3::Eigen insole_warnings
    GTest::gtest_main)
  gtest_discover_tests(test_replay_core PROPERTIES LABELS unit)
endif()

# firmware/protocol: the C++ codec and candump, and the serial link framing (serial_link.hpp):
# codecs, every decoder error class, resync.
add_executable(test_can_protocol test_can_protocol.cpp test_can_candump.cpp)
target_link_libraries(test_can_protocol PRIVATE insole_protocol_host insole_warnings GTest::gtest_main)
gtest_discover_tests(test_can_protocol PROPERTIES LABELS unit)
add_executable(test_serial_link test_serial_link.cpp)
target_link_libraries(test_serial_link PRIVATE insole_protocol insole_warnings GTest::gtest_main)
gtest_discover_tests(test_serial_link PROPERTIES LABELS unit)
add_executable(test_board_identity test_board_identity.cpp)
target_link_libraries(test_board_identity PRIVATE insole_protocol insole_app_common insole_hal insole_warnings
  GTest::gtest_main)
gtest_discover_tests(test_board_identity PROPERTIES LABELS unit)
# The bxCAN driver's software transmit queue (hal/include/hal/can_tx_queue.hpp) against a fake
# 3-mailbox controller, and the board's worst CAN burst per output against its depth.
add_executable(test_can_tx_queue test_can_tx_queue.cpp)
target_include_directories(test_can_tx_queue PRIVATE ${PROJECT_SOURCE_DIR}/hal/stm32f4/include)
target_link_libraries(test_can_tx_queue PRIVATE insole_protocol insole_app_common insole_hal insole_warnings
  GTest::gtest_main)
gtest_discover_tests(test_can_tx_queue PROPERTIES LABELS unit)

# The host tools (sim/): recordings, the CLI toolkit and its reports.
if(TARGET insole)
  add_executable(test_sim_tools
    test_recording.cpp
    test_recording_csv.cpp
    test_recording_synth.cpp
    test_cli_config.cpp
    test_cli.cpp
    test_cli_grammar.cpp
    test_nav_report.cpp
    ${PROJECT_SOURCE_DIR}/sim/app/nav_report.cpp
  )
  target_include_directories(test_sim_tools PRIVATE ${PROJECT_SOURCE_DIR}/sim/testing)
  target_link_libraries(test_sim_tools PRIVATE insole_cli insole_recording insole_synth insole_config_json Eigen3::Eigen
    GTest::gtest_main insole_warnings)
  target_compile_definitions(test_sim_tools PRIVATE INSOLE_CLI_PATH="$<TARGET_FILE:insole>"
    INSOLE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(test_sim_tools insole)
  gtest_discover_tests(test_sim_tools PROPERTIES LABELS unit DISCOVERY_MODE PRE_TEST)

  # The after-the-mission smoother and the check-ins (issue 23).
  add_executable(test_smoother test_smoother.cpp)
  target_link_libraries(test_smoother PRIVATE insole_smoother insole_cli insole_synth insole_lcmtypes Eigen3::Eigen GTest::gtest_main
    insole_warnings)
  gtest_discover_tests(test_smoother PROPERTIES LABELS unit)

  # The simulated world (sim/world).
  add_executable(test_world
    test_world.cpp
    test_world_sensors.cpp
    test_world_e2e.cpp
    test_world_emulated.cpp
    test_world_vertical.cpp
    test_world_stance.cpp
    test_world_environment.cpp
  )
  target_include_directories(test_world PRIVATE ${PROJECT_SOURCE_DIR}/sim/testing)
  target_link_libraries(test_world PRIVATE insole_world GTest::gtest_main insole_warnings)
  target_compile_definitions(test_world PRIVATE INSOLE_CLI_PATH="$<TARGET_FILE:insole>")
  add_dependencies(test_world insole)
  gtest_discover_tests(test_world PROPERTIES LABELS unit DISCOVERY_MODE PRE_TEST)

  # The LCM publisher of `insole` (in-process memq:// bus, no network).
  set(_app ${PROJECT_SOURCE_DIR}/sim/app)
  add_executable(test_lcm_publisher test_lcm_publisher.cpp test_covariance_health.cpp
    ${_app}/lcm_publisher.cpp
    ${_app}/cli.cpp)
  target_include_directories(test_lcm_publisher PRIVATE ${_app})
  target_include_directories(test_lcm_publisher SYSTEM PRIVATE ${LCM_CPP_INCLUDE_DIR})
  target_link_libraries(test_lcm_publisher PRIVATE insole_nav insole_lcmtypes insole_protocol ${LCM_LIBRARY}
    GTest::gtest_main insole_warnings)
  gtest_discover_tests(test_lcm_publisher PROPERTIES LABELS unit DISCOVERY_MODE PRE_TEST)
endif()

# HAL and MPU9250 driver (hal/) against the register-level emulator (sim/emul).
if(TARGET insole_mpu9250_emul)
  add_executable(test_mpu9250
    test_mpu9250_decode.cpp
    test_mpu9250_driver.cpp
    test_mpu9250_faults.cpp
    test_mpu9250_sequence.cpp
    test_hal_transport.cpp
  )
  target_link_libraries(test_mpu9250 PRIVATE insole_mpu9250_emul insole_mpu9250 GTest::gtest_main insole_warnings)
  target_compile_options(test_mpu9250 PRIVATE -fno-rtti)
  gtest_discover_tests(test_mpu9250 PROPERTIES LABELS unit)

  if(TARGET insole_hal_linux)
    add_executable(test_hal_linux test_hal_socketcan.cpp test_hal_linux_clock.cpp)
    target_link_libraries(test_hal_linux PRIVATE insole_hal_linux GTest::gtest_main insole_warnings)
    target_compile_options(test_hal_linux PRIVATE -fno-rtti)
    gtest_discover_tests(test_hal_linux PROPERTIES LABELS unit)
  endif()
endif()

# Magnetic heading aid end to end on the simulator (calibration walk, short office run). Label
# long as well: minutes of simulated walking through the whole CLI, which the sanitizer preset
# leaves out (tools/test) like the other long replays of the same code.
if(TARGET insole)
  if(NOT INSOLE_PYTHON)
    set(INSOLE_PYTHON ${PROJECT_SOURCE_DIR}/build/venv/bin/python)
  endif()
  # The magnetometer chain's heading error on a disturbance-free field (the toe-off tilt).
  add_test(NAME mag_clean_field_heading
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_mag_clean_field.sh $<TARGET_FILE:insole> ${PROJECT_SOURCE_DIR}
      ${INSOLE_PYTHON} ${CMAKE_CURRENT_BINARY_DIR}/mag_clean_field)
  set_tests_properties(mag_clean_field_heading PROPERTIES LABELS "unit;long" TIMEOUT 300)
  add_test(NAME mag_sim_calibration_and_office
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_mag_sim.sh $<TARGET_FILE:insole> ${CMAKE_CURRENT_BINARY_DIR}/mag_sim)
  set_tests_properties(mag_sim_calibration_and_office PROPERTIES LABELS "unit;long" TIMEOUT 300)
  add_test(NAME mag_roc_mall_short
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_mag_roc.sh $<TARGET_FILE:insole> ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/mag_roc)
  set_tests_properties(mag_roc_mall_short PROPERTIES LABELS "unit;long" TIMEOUT 300)
  # Two check-ins make the pure-ZUPT office track better with the observability-constrained ZUPT
  # (issue 23; a 12-minute simulated walk smoothed twice, about 10 s).
  add_test(NAME smooth_checkins_office
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_smooth_checkins.sh $<TARGET_FILE:insole> ${CMAKE_CURRENT_BINARY_DIR}/smooth_checkins)
  set_tests_properties(smooth_checkins_office PROPERTIES LABELS "unit;long" TIMEOUT 300)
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
  # tools/calib-gate on two seeds: the heading error against the gyro tracks the true one, and the
  # gate each seed chooses keeps the other seed's clean fit and refuses its four disturbed ones.
  add_test(NAME calib_gate_two_folds
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_calib_gate.sh ${PROJECT_SOURCE_DIR}/tools/calib-gate ${CMAKE_CURRENT_BINARY_DIR}/calib_gate)
  set_tests_properties(calib_gate_two_folds PROPERTIES LABELS unit TIMEOUT 120
    ENVIRONMENT "INSOLE=$<TARGET_FILE:insole>;INSOLE_PYTHON=${INSOLE_PYTHON}")
endif()
