# Fixed-point detectors against the float ones on the simulated mall (host), and the same check
# on the Cortex-M4 under QEMU (the image is built by tests/qemu in the stm32f405 preset). The
# program insole_fixed_agree: tests/tools.

set(fixed_script ${PROJECT_SOURCE_DIR}/tests/qemu/run_fixed_agree.sh)
# The first mall loop (11 simulated minutes: 259 149 samples, 640 steps) keeps the test short;
# the whole mall: run_fixed_agree.sh --loops 3 (docs/results.md#fixed-point). The QEMU test replays the
# vectors this test writes.
set(_fixed_loops 1)
add_test(NAME fixed_point_agreement_mall
  COMMAND bash ${fixed_script} --insole $<TARGET_FILE:insole> --agree $<TARGET_FILE:insole_fixed_agree>
    --source ${PROJECT_SOURCE_DIR} --work ${CMAKE_CURRENT_BINARY_DIR}/mall --loops ${_fixed_loops})
# Label long as well: eleven simulated minutes through the CLI, which the sanitizer preset leaves
# out (a minute each under ASan); test_nav_core's FixedPoint cases run the same detectors there.
set_tests_properties(fixed_point_agreement_mall PROPERTIES LABELS "unit;long" TIMEOUT 300
  FIXTURES_SETUP insole_fixed_vectors)
# The same with the optional fourth GLRT term on (the array-gradient spread; off by default), at
# a sigma_grad (0.034 uT, the mall's labelled figure) where it moves T by ~1-4 on many steps.
add_test(NAME fixed_point_agreement_mall_gradient
  COMMAND bash ${fixed_script} --insole $<TARGET_FILE:insole> --agree $<TARGET_FILE:insole_fixed_agree>
    --source ${PROJECT_SOURCE_DIR} --work ${CMAKE_CURRENT_BINARY_DIR}/mall_gradient --loops ${_fixed_loops}
    --config ${CMAKE_CURRENT_SOURCE_DIR}/gradient_on.json)
set_tests_properties(fixed_point_agreement_mall_gradient PROPERTIES LABELS "unit;long" TIMEOUT 300
  FIXTURES_SETUP insole_fixed_vectors_gradient)

find_program(INSOLE_QEMU_ARM qemu-system-arm)
find_program(INSOLE_ARM_GXX arm-none-eabi-g++)
if(INSOLE_QEMU_ARM AND INSOLE_ARM_GXX)
  add_test(NAME qemu_fixed_point_agreement_mall
    COMMAND bash ${fixed_script} --source ${PROJECT_SOURCE_DIR} --work ${CMAKE_CURRENT_BINARY_DIR}/qemu
      --vectors ${CMAKE_CURRENT_BINARY_DIR}/mall/mall_fixed.bin)
  set_tests_properties(qemu_fixed_point_agreement_mall PROPERTIES LABELS qemu TIMEOUT 900
    FIXTURES_REQUIRED "insole_fixed_vectors;insole_m4_images")
  add_test(NAME qemu_fixed_point_agreement_mall_gradient
    COMMAND bash ${fixed_script} --source ${PROJECT_SOURCE_DIR} --work ${CMAKE_CURRENT_BINARY_DIR}/qemu_gradient
      --vectors ${CMAKE_CURRENT_BINARY_DIR}/mall_gradient/mall_fixed.bin)
  set_tests_properties(qemu_fixed_point_agreement_mall_gradient PROPERTIES LABELS qemu TIMEOUT 900
    FIXTURES_REQUIRED "insole_fixed_vectors_gradient;insole_m4_images")
endif()
