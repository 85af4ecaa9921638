# The board's application. Cross build: the heel-board image and the QEMU replay image.
# Host build: the replay reference tool (host/) and the QEMU ctest.
add_library(insole_app_common INTERFACE)
target_include_directories(insole_app_common INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(insole_app_common INTERFACE insole_nav)

if(CMAKE_CROSSCOMPILING)
  find_package(Python3 COMPONENTS Interpreter)

  # .elf -> .bin/.hex, size report, worst-case stack from the .su files, heap check.
  function(insole_firmware_image target)
    set_target_properties(${target} PROPERTIES SUFFIX ".elf")
    target_link_options(${target} PRIVATE -Wl,-Map=$<TARGET_FILE_DIR:${target}>/${target}.map)
    set(elf $<TARGET_FILE:${target}>)
    set(cmds
      COMMAND ${CMAKE_OBJCOPY} -O binary ${elf} $<TARGET_FILE_DIR:${target}>/${target}.bin
      COMMAND ${CMAKE_OBJCOPY} -O ihex ${elf} $<TARGET_FILE_DIR:${target}>/${target}.hex
      COMMAND ${CMAKE_SIZE} --format=berkeley ${elf})
    if(Python3_Interpreter_FOUND)
      list(APPEND cmds COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tools/stack_usage.py
           --nm ${CMAKE_NM} --elf ${elf} --map $<TARGET_FILE_DIR:${target}>/${target}.map
           ${CMAKE_BINARY_DIR})
    endif()
    add_custom_command(TARGET ${target} POST_BUILD ${cmds} VERBATIM)
  endfunction()

  add_executable(insole_fw_heel src/main_board.cpp)
  target_link_libraries(insole_fw_heel PRIVATE insole_app_common insole_board_stm32f405 insole_board_ld_heel
      insole_mpu9250 insole_hal_stm32f4 insole_hal insole_protocol insole_warnings)
  insole_firmware_image(insole_fw_heel)

  # The same heel image for QEMU netduinoplus2 (no CCM there: stack in SRAM), to test its main
  # loop and serial stream without a board (tests/qemu/run_heel_stream.py).
  add_executable(insole_fw_heel_qemu src/main_board.cpp)
  target_link_libraries(insole_fw_heel_qemu PRIVATE insole_app_common insole_board_stm32f405 insole_board_ld_qemu
      insole_mpu9250 insole_hal_stm32f4 insole_hal insole_protocol insole_warnings)
  insole_firmware_image(insole_fw_heel_qemu)

  add_executable(insole_fw_qemu_replay src/main_qemu_replay.cpp)
  target_link_libraries(insole_fw_qemu_replay PRIVATE insole_app_common insole_board_stm32f405 insole_board_ld_qemu
      insole_board_semihosting insole_protocol insole_hal insole_warnings)
  insole_firmware_image(insole_fw_qemu_replay)

  # Streaming variant: the same semihosted input, raw frames + pose as serial-link records on USART1.
  add_executable(insole_fw_qemu_stream src/main_qemu_stream.cpp)
  target_link_libraries(insole_fw_qemu_stream PRIVATE insole_app_common insole_board_stm32f405 insole_board_ld_qemu
      insole_board_semihosting insole_protocol insole_warnings)
  insole_firmware_image(insole_fw_qemu_stream)

  # The benchmark variant: the full 8-IMU pipeline on raw frames (INSRAW02), with the core's stage hooks compiled in
  # (INSOLE_NAV_PROFILE=1, firmware/nav/include/insole/nav/profile.hpp), the array fusion timed on
  # every frame, and the dense predict beside the structured one.
  # insole_nav_profiled comes first on the link line, so its Navigator is the one linked (but for
  # set_heading_from_mag, which has no hooks and comes from insole_nav's navigator_heading.cpp).
  add_library(insole_nav_profiled STATIC ${PROJECT_SOURCE_DIR}/firmware/nav/src/navigator.cpp)
  separate_arguments(_nav_hot UNIX_COMMAND "${INSOLE_NAV_HOT_FLAGS}")  # as insole_nav's
  target_link_libraries(insole_nav_profiled PUBLIC insole_nav)
  target_compile_definitions(insole_nav_profiled PUBLIC INSOLE_NAV_PROFILE=1)
  target_compile_options(insole_nav_profiled PRIVATE -fno-exceptions -fno-rtti ${_nav_hot})
  # The same benchmark without the hooks: the pipeline's cost as the product runs it.
  add_executable(insole_fw_qemu_pipeline src/main_qemu_bench.cpp)
  target_link_libraries(insole_fw_qemu_pipeline PRIVATE insole_app_common insole_board_stm32f405 insole_board_ld_qemu
      insole_board_semihosting insole_protocol insole_hal insole_warnings)
  insole_firmware_image(insole_fw_qemu_pipeline)
  add_executable(insole_fw_qemu_bench src/main_qemu_bench.cpp)
  target_link_libraries(insole_fw_qemu_bench PRIVATE insole_nav_profiled insole_app_common insole_board_stm32f405
      insole_board_ld_qemu insole_board_semihosting insole_protocol insole_hal insole_warnings)
  # Its main calls the filter's predict on a copy; with the core's flags that copy of the
  # template is the navigator's (the linker keeps one), so the predict stage times the same code.
  target_compile_options(insole_fw_qemu_bench PRIVATE ${_nav_hot})
  insole_firmware_image(insole_fw_qemu_bench)
elseif(NOT INSOLE_CORE_ONLY AND NOT INSOLE_SANITIZE)
  # The host reference of the QEMU replay (a third compile of navigator.cpp). Only the qemu label
  # uses it, and the sanitizer preset does not run that label, so a sanitizer build skips it.
  add_subdirectory(host)
endif()
