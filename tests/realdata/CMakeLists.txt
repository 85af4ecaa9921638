# Real-data replay tests (label realdata) and importer unit tests (label unit).
# Datasets: ../shared/datasets relative to the source root, or INSOLE_DATASETS in the
# environment; absent -> the driver prints "SKIP: ..." and exits 77, which ctest shows as skipped.
#
# Acceptance bounds the navigator does not meet yet are registered DISABLED, so ctest lists them
# as "Not Run (Disabled)" instead of hiding them; -DINSOLE_OPEN_ACCEPTANCE=ON runs them.
if(NOT INSOLE_PYTHON)
  set(INSOLE_PYTHON ${CMAKE_SOURCE_DIR}/build/venv/bin/python)
endif()
set(_lcmpy ${CMAKE_BINARY_DIR}/lcmtypes/python)
file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/realdata)

# name | driver | arguments | open (known not to meet its bound yet)
# mti_mag_field takes about 45 s: it imports all 23 mti_g710_foot recordings (the claim is about
# every recording with a magnetometer) and fits each one's iron on the others of its session.
set(_realdata
  "pyshoe_vicon_armse|pyshoe_vicon|armse|0"
  "pyshoe_vicon_stance_agreement|pyshoe_vicon|stance|1"
  "openshoe_gx2_loop|openshoe_gx2_loop||0"
  "xio_ngimu_long_walk|xio_ngimu_loops|long_walk|0"
  "xio_ngimu_short_walk|xio_ngimu_loops|short_walk|1"
  "gx5_hallway|gx5_hallway||0"
  "xio_ximu|xio_ximu||0"
  "gx5_hallway_mag_within|gx5_hallway|--mag|0"
  "gx5_hallway_mag_better|gx5_hallway|--mag-better|1"
  "openshoe_gx2_loop_mag_within|openshoe_gx2_loop|--mag|0"
  "openshoe_gx2_loop_mag_better|openshoe_gx2_loop|--mag-better|1"
  "xio_ximu_mag_within|xio_ximu|--mag|0"
  "mti_mag_field|mti_mag|field|0"
  "mti_mag_outdoor|mti_mag|outdoor|0"
  "rates_pyshoe_vicon_100hz|rates|--rates 100|0"
  "rates_pyshoe_vicon_60hz|rates|--rates 60|0"
  "smooth_xio_ngimu|smooth|ngimu|1"
  "smooth_pyshoe_vicon|smooth|vicon|1"
  "stance_gaits_vicon|stance_gaits|vicon|0"
  "stance_gaits_gx5|stance_gaits|gx5|1"
  "stance_gaits_mti|stance_gaits|mti|1"
  "stance_gaits_run|stance_gaits|run|0"
  "stance_gaits_fast|stance_gaits|fast|0"
  "mti_stairs_met|mti_stairs|--met|0"
  "mti_flat_met|mti_stairs|--flat|0"
  "mti_stairs|mti_stairs||1")
foreach(entry ${_realdata})
  string(REPLACE "|" ";" f "${entry}")
  list(GET f 0 name)
  list(GET f 1 driver)
  list(GET f 2 args)
  list(GET f 3 open)
  separate_arguments(args)
  add_test(NAME realdata_${name}
           COMMAND ${INSOLE_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/run_${driver}.py ${args}
           WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
  set_tests_properties(realdata_${name} PROPERTIES
    LABELS realdata
    SKIP_RETURN_CODE 77
    TIMEOUT 1800
    ENVIRONMENT "INSOLE_BIN=$<TARGET_FILE:insole>;INSOLE_WORKDIR=${CMAKE_BINARY_DIR}/realdata/${name};INSOLE_LCMTYPES_PY=${_lcmpy};INSOLE_PYTHON=${INSOLE_PYTHON};${INSOLE_PYTHONPATH}")
  if(open AND NOT INSOLE_OPEN_ACCEPTANCE)
    set_tests_properties(realdata_${name} PROPERTIES DISABLED TRUE)
  endif()
endforeach()

# Simulated `straight` gait against the pyshoe_vicon / gx5_hallway walks (tools/gait-stats).
add_test(NAME realdata_gait_stats
         COMMAND ${INSOLE_PYTHON} -m insole_tools gait-stats
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
set_tests_properties(realdata_gait_stats PROPERTIES
  LABELS realdata
  SKIP_RETURN_CODE 77
  TIMEOUT 1800
  ENVIRONMENT "INSOLE_BIN=$<TARGET_FILE:insole>;INSOLE_WORKDIR=${CMAKE_BINARY_DIR}/realdata/gait_stats;INSOLE_LCMTYPES_PY=${_lcmpy};INSOLE_PYTHON=${INSOLE_PYTHON};${INSOLE_PYTHONPATH}")

add_test(NAME importer_unit
         COMMAND ${INSOLE_PYTHON} -m pytest -q ${CMAKE_CURRENT_SOURCE_DIR}/test_importer.py
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
set_tests_properties(importer_unit PROPERTIES
  LABELS unit
  ENVIRONMENT "INSOLE_BIN=$<TARGET_FILE:insole>;INSOLE_LCMTYPES_PY=${_lcmpy};INSOLE_PYTHON=${INSOLE_PYTHON};${INSOLE_PYTHONPATH}")

# Simulated stances against the walking stances of pyshoe_vicon (tools/py/run stance-realism check,
# docs/results.md#stance-motion): the zero-rate gate passes 10-60 % of the stance samples of
# `straight` (seeds 1, 2) and `office` (seed 1), and the gate share, median and quartiles of
# |w - b| in walking stances are within 30 % of the VICON set's. Uses the replays that
# realdata_gait_stats leaves (skips, 77, without them). About 2 minutes.
add_test(NAME realdata_stance_realism
         COMMAND ${INSOLE_PYTHON} -m insole_tools stance-realism check --real ${CMAKE_BINARY_DIR}/realdata/gait_stats/pyshoe_vicon
                 --insole $<TARGET_FILE:insole>
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
set_tests_properties(realdata_stance_realism PROPERTIES
  LABELS realdata
  SKIP_RETURN_CODE 77
  TIMEOUT 1200
  DEPENDS realdata_gait_stats
  ENVIRONMENT "INSOLE_LCMTYPES_PY=${_lcmpy};INSOLE_PYTHON=${INSOLE_PYTHON};${INSOLE_PYTHONPATH}")
