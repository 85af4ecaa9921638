# Host reference of the QEMU replay. The navigator is compiled again from the same source with
# the board's numerics: no FMA contraction and no SIMD (the M4F has none), so the host float
# build does the same operations in the same order as the Cortex-M4 image.
add_library(insole_nav_scalar STATIC ${PROJECT_SOURCE_DIR}/firmware/nav/src/navigator.cpp
    ${PROJECT_SOURCE_DIR}/firmware/nav/src/navigator_heading.cpp ${PROJECT_SOURCE_DIR}/firmware/nav/src/array_fusion.cpp)
target_include_directories(insole_nav_scalar PUBLIC ${PROJECT_SOURCE_DIR}/firmware/nav/include)
target_link_libraries(insole_nav_scalar PUBLIC Eigen3::Eigen)
target_compile_definitions(insole_nav_scalar PUBLIC EIGEN_NO_AUTOMATIC_RESIZING EIGEN_MPL2_ONLY
    EIGEN_DONT_VECTORIZE)
target_compile_options(insole_nav_scalar PUBLIC -ffp-contract=off PRIVATE -fno-exceptions -fno-rtti)

add_executable(insole_replay_ref replay_ref.cpp)
target_include_directories(insole_replay_ref PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../include)
target_link_libraries(insole_replay_ref PRIVATE insole_nav_scalar insole_synth insole_recording
    insole_protocol_host insole_hal insole_warnings)

# The QEMU replay test: builds the cross image (preset stm32f405) when missing, boots it under
# qemu-system-arm -M netduinoplus2 and compares its poses with this reference.
find_program(INSOLE_QEMU_ARM qemu-system-arm)
find_program(INSOLE_ARM_GXX arm-none-eabi-g++)
if(INSOLE_QEMU_ARM AND INSOLE_ARM_GXX)
  set(_qemu_python ${INSOLE_PYTHON})
  if(NOT _qemu_python)
    set(_qemu_python ${PROJECT_SOURCE_DIR}/build/venv/bin/python)
  endif()
  add_test(NAME qemu_replay_walk60
    COMMAND ${PROJECT_SOURCE_DIR}/tests/qemu/run_replay.sh
      --ref $<TARGET_FILE:insole_replay_ref> --source ${PROJECT_SOURCE_DIR}
      --work ${CMAKE_CURRENT_BINARY_DIR}/qemu_replay --seconds 60 --python ${_qemu_python} --bit-identical)
  set_tests_properties(qemu_replay_walk60 PROPERTIES LABELS qemu TIMEOUT 900 FIXTURES_REQUIRED insole_m4_images)
endif()
