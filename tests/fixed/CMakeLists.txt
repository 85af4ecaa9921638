# Fixed-point detectors against the float ones on the simulated mall (host), and the same check
# on the Cortex-M4 under QEMU (the image is built by tests/qemu in the stm32f405 preset).
add_executable(insole_fixed_agree fixed_agree.cpp)
target_include_directories(insole_fixed_agree PRIVATE ${PROJECT_SOURCE_DIR}/sim/app)
target_link_libraries(insole_fixed_agree PRIVATE insole_config_json insole_recording insole_world insole_nav
  insole_warnings)

set(fixed_script ${PROJECT_SOURCE_DIR}/tests/qemu/run_fixed_agree.sh)
# The whole mall (3 loops) in the optimised build; the sanitizer build checks the first loop.
if(INSOLE_SANITIZE)
  set(_fixed_loops 1)
else()
  set(_fixed_loops 3)
endif()
add_test(NAME fixed_point_agreement_mall
  COMMAND bash ${fixed_script} --insole $<TARGET_FILE:insole> --agree $<TARGET_FILE:insole_fixed_agree>
    --source ${PROJECT_SOURCE_DIR} --work ${CMAKE_CURRENT_BINARY_DIR}/mall --loops ${_fixed_loops})
set_tests_properties(fixed_point_agreement_mall PROPERTIES LABELS unit TIMEOUT 300)

find_program(INSOLE_QEMU_ARM qemu-system-arm)
find_program(INSOLE_ARM_GXX arm-none-eabi-g++)
if(INSOLE_QEMU_ARM AND INSOLE_ARM_GXX)
  add_test(NAME qemu_fixed_point_agreement_mall
    COMMAND bash ${fixed_script} --insole $<TARGET_FILE:insole> --agree $<TARGET_FILE:insole_fixed_agree>
      --source ${PROJECT_SOURCE_DIR} --work ${CMAKE_CURRENT_BINARY_DIR}/qemu --loops 1 --qemu)
  set_tests_properties(qemu_fixed_point_agreement_mall PROPERTIES LABELS qemu TIMEOUT 900)
endif()
