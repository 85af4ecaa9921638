# Cross build only: the fixed-point agreement image for qemu-system-arm -M netduinoplus2
# (run by tests/qemu/run_fixed_agree.sh --qemu, ctest qemu_fixed_point_agreement_mall).
add_executable(insole_fw_qemu_fixed main_fixed_agree.cpp)
target_include_directories(insole_fw_qemu_fixed PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(insole_fw_qemu_fixed PRIVATE insole_nav insole_board_stm32f405 insole_board_ld_qemu
  insole_board_semihosting insole_warnings)
target_compile_options(insole_fw_qemu_fixed PRIVATE -fno-exceptions -fno-rtti -Wconversion -Wsign-conversion)
if(COMMAND insole_firmware_image)
  insole_firmware_image(insole_fw_qemu_fixed)
endif()
