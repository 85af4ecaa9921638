# Helper programs that only the tests run (the scripts and pytest files that drive them name them):
#   insole_can_testlog  a candump log of known frames for the CAN clients (tests/py/test_can_log.py)
#   insole_link_tool    the serial link's board side: raw files of the QEMU streaming/benchmark
#                       images, a board on a pty (tests/py/test_serial_link.py, tests/qemu)
#   insole_fixed_agree  the fixed-point detectors against the float ones (tests/fixed, tests/qemu)
# The QEMU replay's host reference (insole_replay_ref) is in tests/qemu, the fuzzers and
# fuzz_make_seeds in tests/fuzz.
add_executable(insole_can_testlog can_testlog.cpp)
target_link_libraries(insole_can_testlog PRIVATE insole_protocol_host insole_warnings)

if(TARGET insole)
  add_executable(insole_link_tool link_tool.cpp)
  target_link_libraries(insole_link_tool PRIVATE insole_protocol insole_app_common insole_hal insole_recording
    insole_world util insole_warnings)

  add_executable(insole_fixed_agree fixed_agree.cpp)
  target_include_directories(insole_fixed_agree PRIVATE ${PROJECT_SOURCE_DIR}/sim/app)
  target_link_libraries(insole_fixed_agree PRIVATE insole_config_json insole_recording insole_world insole_nav
    insole_warnings)
endif()
