# The pytest suites of tests/py, each run with the venv's python from the source root.
if(NOT INSOLE_PYTHON)
  set(INSOLE_PYTHON ${PROJECT_SOURCE_DIR}/build/venv/bin/python)
endif()
set(_pytest ${INSOLE_PYTHON} -m pytest -q -rs -p no:cacheprovider)
set(_py ${CMAKE_CURRENT_SOURCE_DIR})
set(_lcmpy ${CMAKE_BINARY_DIR}/lcmtypes/python)

# firmware/protocol against the real clients: cantools against insole.dbc, python-can, can-utils
# log2asc on a log from insole_can_testlog (label unit).
set(_can_env "INSOLE_CAN_TESTLOG=$<TARGET_FILE:insole_can_testlog>;INSOLE_DBC=${INSOLE_DBC};INSOLE_BIN=$<TARGET_FILE:insole>;INSOLE_LCMTYPES_PY=${_lcmpy};${INSOLE_PYTHONPATH}")
foreach(_t can_dbc can_log)
  add_test(NAME py_test_${_t} COMMAND ${_pytest} ${_py}/test_${_t}.py WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(py_test_${_t} PROPERTIES LABELS unit ENVIRONMENT "${_can_env}" TIMEOUT 300)
endforeach()

# The LCM monitor (tools/monitor).
if(TARGET insole_lcmtypes)
  add_test(NAME py_test_monitor COMMAND ${_pytest} ${_py}/test_monitor.py WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(py_test_monitor PROPERTIES LABELS unit TIMEOUT 300
    ENVIRONMENT "INSOLE_LCMTYPES_PY=${_lcmpy};INSOLE_PYTHON=${INSOLE_PYTHON};${INSOLE_PYTHONPATH}")
  # The commander's view: the alert state machine, a scripted crew over memq and over UDP
  # multicast in a network namespace (RUN_SERIAL: real-time alerts), the mission replay and exports.
  add_test(NAME py_test_monitor_alerts COMMAND ${_pytest} ${_py}/test_monitor_alerts.py WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(py_test_monitor_alerts PROPERTIES LABELS unit TIMEOUT 120 ENVIRONMENT "${INSOLE_PYTHONPATH}")
  add_test(NAME py_test_monitor_crew COMMAND ${_pytest} ${_py}/test_monitor_crew.py WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(py_test_monitor_crew PROPERTIES LABELS unit TIMEOUT 300 RUN_SERIAL TRUE
    ENVIRONMENT "INSOLE_LCMTYPES_PY=${_lcmpy};INSOLE_PYTHON=${INSOLE_PYTHON};${INSOLE_PYTHONPATH}")
  # A real Tk window under Xvfb, checked on a screenshot (skipped without Xvfb / python3-tk): the
  # replay, and the live view of a crew over UDP multicast in a network namespace.
  add_test(NAME py_test_monitor_window COMMAND ${_pytest} ${_py}/test_monitor_window.py WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(py_test_monitor_window PROPERTIES LABELS unit TIMEOUT 180 RUN_SERIAL TRUE
    ENVIRONMENT "INSOLE_LCMTYPES_PY=${_lcmpy};INSOLE_PYTHON=${INSOLE_PYTHON};${INSOLE_PYTHONPATH}")
  # The crew load path, 8 streams at 50 Hz for 10 s: no loss, latency figures reported. The
  # 80-stream latency bound is a benchmark: python tests/py/test_monitor_latency.py (results.md#monitor).
  add_test(NAME py_test_monitor_latency COMMAND ${_pytest} -s ${_py}/test_monitor_latency.py WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(py_test_monitor_latency PROPERTIES LABELS unit TIMEOUT 300 RUN_SERIAL TRUE
    ENVIRONMENT "INSOLE_LCMTYPES_PY=${_lcmpy};INSOLE_PYTHON=${INSOLE_PYTHON};${INSOLE_PYTHONPATH}")
endif()

if(NOT TARGET insole)
  return()
endif()

# Interop with the stock LCM tools and the Python bindings, each run in its own network namespace.
find_program(LCM_LOGGER_EXECUTABLE lcm-logger)
find_program(LCM_LOGPLAYER_EXECUTABLE lcm-logplayer)
add_test(NAME py_test_lcm_interop COMMAND ${_pytest} ${_py}/test_lcm_interop.py WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(py_test_lcm_interop PROPERTIES LABELS unit TIMEOUT 600 RUN_SERIAL TRUE
  ENVIRONMENT "INSOLE_BIN=$<TARGET_FILE:insole>;INSOLE_LCMTYPES_PY=${_lcmpy};INSOLE_PYTHON=${INSOLE_PYTHON};${INSOLE_PYTHONPATH};LCM_LOGGER=${LCM_LOGGER_EXECUTABLE};LCM_LOGPLAYER=${LCM_LOGPLAYER_EXECUTABLE}")

# Link faults on a pty pair (host only): corrupted bytes, unknown record types, a cut, a replug.
# The three pty tests (this one, qemu_serial_stream and qemu_heel_stream in tests/qemu) hold
# RESOURCE_LOCK pty. The cut and replug cases close the board's pty and `insole record` reopens
# the same /dev/pts/N path; a pty another test allocates in that gap gets the freed number.
# Started together by ctest -j2 in a fresh clone (no cost data, so in test-number order),
# py_test_serial_link and qemu_serial_stream were both on /dev/pts/0 and read each other's bytes
# (thousands of CRC/COBS errors and link losses), and both failed.
add_test(NAME py_test_serial_link
  COMMAND ${INSOLE_PYTHON} -m pytest -q -rs -s -p no:cacheprovider ${_py}/test_serial_link.py
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(py_test_serial_link PROPERTIES LABELS unit TIMEOUT 300 RESOURCE_LOCK pty
  ENVIRONMENT "INSOLE_BIN=$<TARGET_FILE:insole>;INSOLE_LINK_TOOL=$<TARGET_FILE:insole_link_tool>")

# The board's identity over the serial link: an emulated board on a pty (insole_link_tool board)
# with a fake flash sector, `insole link set-identity`, `insole live --forward-pose` (label unit).
if(TARGET insole_lcmtypes)
  add_test(NAME py_test_board_identity
    COMMAND ${INSOLE_PYTHON} -m pytest -q -rs -s -p no:cacheprovider ${_py}/test_board_identity.py
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(py_test_board_identity PROPERTIES LABELS unit TIMEOUT 300 RESOURCE_LOCK pty
    ENVIRONMENT "INSOLE_BIN=$<TARGET_FILE:insole>;INSOLE_LINK_TOOL=$<TARGET_FILE:insole_link_tool>;INSOLE_LCMTYPES_PY=${_lcmpy};${INSOLE_PYTHONPATH}")
endif()

# The floor on the board's CAN and serial outputs, end to end on the simulated building (label unit,
# about 20 s): insole_replay_ref run-raw -> candump / PoseFloor stream -> can2lcm, against the navigator.
if(TARGET insole_lcmtypes AND NOT INSOLE_CORE_ONLY AND NOT INSOLE_SANITIZE)  # insole_replay_ref: tests/qemu
  add_test(NAME py_test_floor_outputs COMMAND ${_pytest} -s ${_py}/test_floor_outputs.py WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(py_test_floor_outputs PROPERTIES LABELS unit TIMEOUT 600
    ENVIRONMENT "INSOLE_BIN=$<TARGET_FILE:insole>;INSOLE_LINK_TOOL=$<TARGET_FILE:insole_link_tool>;INSOLE_REPLAY_REF=$<TARGET_FILE:insole_replay_ref>;INSOLE_LCMTYPES_PY=${_lcmpy};${INSOLE_PYTHONPATH}")
endif()

# The shared gait-statistics definition of tools/gait-stats, label unit.
if(EXISTS ${INSOLE_PYTHON})
  add_test(NAME py_test_gait_stats COMMAND ${_pytest} ${_py}/test_gait_stats.py)
  set_tests_properties(py_test_gait_stats PROPERTIES LABELS unit TIMEOUT 300 ENVIRONMENT "${INSOLE_PYTHONPATH}")
endif()

# tools/plots on small synthetic inputs (PNG written, inputs counted), and the field statistics
# of the real-data --mag tables on synthetic detector CSVs (label py).
add_test(NAME py_test_plots COMMAND ${_pytest} ${_py}/test_plots.py)
set_tests_properties(py_test_plots PROPERTIES LABELS py TIMEOUT 300 ENVIRONMENT "INSOLE_PYTHON=${INSOLE_PYTHON};${INSOLE_PYTHONPATH}")
add_test(NAME py_test_field_stats COMMAND ${_pytest} ${_py}/test_field_stats.py)
set_tests_properties(py_test_field_stats PROPERTIES LABELS py TIMEOUT 120 ENVIRONMENT "${INSOLE_PYTHONPATH}")
# The shoe's magnetometer iron from the gyro over strides (mag-iron), on synthetic strides.
add_test(NAME py_test_mag_iron COMMAND ${_pytest} ${_py}/test_mag_iron.py)
set_tests_properties(py_test_mag_iron PROPERTIES LABELS py TIMEOUT 120 ENVIRONMENT "${INSOLE_PYTHONPATH}")
# step-rise (a level walk's rise per step under gyro timing and scale perturbations): the perturbed
# copy of a recording and the refusal of bad arguments.
add_test(NAME py_test_step_rise COMMAND ${_pytest} ${_py}/test_step_rise.py)
set_tests_properties(py_test_step_rise PROPERTIES LABELS py TIMEOUT 120 ENVIRONMENT "INSOLE_LCMTYPES_PY=${_lcmpy};${INSOLE_PYTHONPATH}")
# The one trajectory/truth CSV reader of the Python tools: each error names file, line and field.
add_test(NAME py_test_csvio COMMAND ${_pytest} ${_py}/test_csvio.py)
set_tests_properties(py_test_csvio PROPERTIES LABELS py TIMEOUT 120 ENVIRONMENT "${INSOLE_PYTHONPATH}")
# No function in firmware/nav over 80 lines, Navigator::process at most 60.
add_test(NAME py_test_nav_function_length COMMAND ${_pytest} ${_py}/test_nav_function_length.py)
set_tests_properties(py_test_nav_function_length PROPERTIES LABELS py TIMEOUT 60)
# The README: at most 200 lines, its command table generated from this insole's --help, every
# command it quotes real; docs/results.md free of dates, hashes and machines; docs anchors exist.
add_test(NAME py_test_readme COMMAND ${_pytest} ${_py}/test_readme.py WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(py_test_readme PROPERTIES LABELS py TIMEOUT 300
  ENVIRONMENT "INSOLE_BIN=$<TARGET_FILE:insole>;${INSOLE_PYTHONPATH}")
# One CLI grammar across the Python tools: --help everywhere, -o, --truth, old spellings warn.
add_test(NAME py_test_cli_grammar COMMAND ${_pytest} ${_py}/test_cli_grammar.py)
set_tests_properties(py_test_cli_grammar PROPERTIES LABELS py TIMEOUT 300
  ENVIRONMENT "INSOLE_PYTHON=${INSOLE_PYTHON};${INSOLE_PYTHONPATH}")

# tools/mag-compare end to end on one seed of `straight` (about 10 s; label py): exit 0 and the
# aid-fired / precision columns filled although the trajectory CSVs are deleted once scored.
add_test(NAME py_test_mag_compare COMMAND ${_pytest} ${_py}/test_mag_compare.py WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
# Label long as well: the four methods over a simulated walk through the whole CLI (46 s under
# ASan, which the sanitizer stage leaves out like the other long runs of the same code).
set_tests_properties(py_test_mag_compare PROPERTIES LABELS "py;long" TIMEOUT 600
  ENVIRONMENT "INSOLE_BIN=$<TARGET_FILE:insole>;INSOLE_PYTHON=${INSOLE_PYTHON};${INSOLE_PYTHONPATH}")

# Identity: older senders' messages and a recording made by the previous code (docs/protocol.md#identity).
if(TARGET insole_lcmtypes)
  find_program(LCM_LOGGER_EXECUTABLE lcm-logger)
  add_test(NAME py_test_identity COMMAND ${_pytest} ${_py}/test_identity.py WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(py_test_identity PROPERTIES LABELS unit TIMEOUT 300 RUN_SERIAL TRUE
    ENVIRONMENT "INSOLE_BIN=$<TARGET_FILE:insole>;INSOLE_LCMTYPES_PY=${_lcmpy};INSOLE_PYTHON=${INSOLE_PYTHON};${INSOLE_PYTHONPATH};LCM_LOGGER=${LCM_LOGGER_EXECUTABLE}")
endif()

# insole export: GeoJSON and Foxglove MCAP read back with geojson and mcap (label unit).
add_test(NAME py_test_export COMMAND ${_pytest} ${_py}/test_export.py WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(py_test_export PROPERTIES LABELS unit TIMEOUT 300
  ENVIRONMENT "INSOLE_BIN=$<TARGET_FILE:insole>;INSOLE_LCMTYPES_PY=${_lcmpy};INSOLE_PYTHON=${INSOLE_PYTHON};${INSOLE_PYTHONPATH}")

# insole crew-sim: a 3-wearer crew with the incident (label unit; about 20 s of CPU).
add_test(NAME py_test_crew_sim COMMAND ${_pytest} ${_py}/test_crew_sim.py WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(py_test_crew_sim PROPERTIES LABELS unit TIMEOUT 900
  ENVIRONMENT "INSOLE_BIN=$<TARGET_FILE:insole>;INSOLE_LCMTYPES_PY=${_lcmpy};INSOLE_PYTHON=${INSOLE_PYTHON};${INSOLE_PYTHONPATH}")

# The crew bus across two network namespaces (40 wearers x 2 feet, 10 minutes at real time, loss
# per wearer, the monitor's latency) is a benchmark, not a ctest (about 13 minutes, as root, with
# --priority fifo on a shared computer): tests/tools/crew_load.py, its command in docs/results.md#crew-load.

# The suites that run no compiled code of ours (the monitor, the plots, the docs and CLI-grammar
# checks, the CSV and statistics helpers) get the label pyonly as well: the sanitizer preset
# leaves them out (tools/test), since nothing of theirs is instrumented there.
foreach(_t monitor monitor_alerts monitor_crew monitor_window monitor_latency gait_stats plots field_stats mag_iron
        csvio nav_function_length cli_grammar)
  if(TEST py_test_${_t})
    set_property(TEST py_test_${_t} APPEND PROPERTY LABELS pyonly)
  endif()
endforeach()
