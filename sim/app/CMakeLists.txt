# Parameter JSON <-> NavConfig, reused by tests and tools.
find_package(nlohmann_json 3 REQUIRED)
# The one range table (param_ranges.json) is compiled in; tools/import reads the same file.
set(_ranges_json ${CMAKE_CURRENT_SOURCE_DIR}/param_ranges.json)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${_ranges_json})
file(READ ${_ranges_json} INSOLE_PARAM_RANGES_JSON)
configure_file(param_ranges_text.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/param_ranges_text.cpp @ONLY)
add_library(insole_config_json STATIC config_json.cpp config_ranges.cpp ${CMAKE_CURRENT_BINARY_DIR}/param_ranges_text.cpp)
target_include_directories(insole_config_json PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(insole_config_json PUBLIC insole_nav nlohmann_json::nlohmann_json PRIVATE insole_warnings)

# Command-line toolkit (argument parsing, exit codes).
add_library(insole_cli STATIC cli.cpp)
target_include_directories(insole_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(insole_cli PRIVATE insole_warnings)

# The after-the-mission smoother (issue 23): also linked by tests/unit/test_smoother.
add_library(insole_smoother STATIC smoother.cpp checkins.cpp)
target_include_directories(insole_smoother PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(insole_smoother PUBLIC insole_nav PRIVATE insole_cli insole_warnings)

add_executable(insole
  main.cpp
  cmd_smooth.cpp
  cmd_bench.cpp
  cmd_soak.cpp
  pipeline.cpp
  cmd_config.cpp
  cmd_replay.cpp
  cmd_synth.cpp
  cmd_sim.cpp
  cmd_crew_sim.cpp
  cmd_export.cpp
  cmd_eval.cpp
  cmd_calibrate.cpp
  cmd_roc.cpp
  cmd_imu_calib.cpp
  nav_report.cpp
  # The LCM/CAN harness (issue 6): replay --lcm / --candump-out / --speed, live, can2lcm, lcm-bench.
  lcm_publisher.cpp
  replay_driver.cpp
  cmd_live.cpp
  cmd_can2lcm.cpp
  cmd_link.cpp
  # The board-to-host serial link (issue 8): record --serial, live --serial.
  serial_host.cpp
  cmd_record.cpp
)
# liblcm 1.3 ships no CMake config: found as a plain library (also by tests/unit, test_lcm_publisher).
find_library(LCM_LIBRARY lcm REQUIRED)
find_path(LCM_CPP_INCLUDE_DIR lcm/lcm-cpp.hpp REQUIRED)
target_include_directories(insole SYSTEM PRIVATE ${LCM_CPP_INCLUDE_DIR})
# `insole export` runs tools/py/run export (cmd_export.cpp).
set_source_files_properties(cmd_export.cpp PROPERTIES COMPILE_DEFINITIONS INSOLE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(insole PRIVATE insole_protocol_host insole_hal_linux ${LCM_LIBRARY})
target_link_libraries(insole PRIVATE insole_smoother insole_cli insole_config_json insole_recording insole_synth insole_world insole_nav
  insole_warnings)
# Its tests: tests/ (unit, py, realdata, faults, qemu, ...).
