# STM32F405 board support: startup + vector table, linker script, clock tree, SysTick, IWDG, and
# the semihosting I/O of the QEMU (netduinoplus2) replay variant. CPU flags: flags.cmake (applied
# to the whole cross build by tools/cmake/arm-none-eabi.cmake).
add_library(insole_board_stm32f405 STATIC src/clock.cpp src/usart.cpp)
target_include_directories(insole_board_stm32f405 PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(insole_board_stm32f405 PRIVATE insole_warnings PUBLIC insole_hal_stm32f4)
target_compile_options(insole_board_stm32f405 PRIVATE -Wconversion -Wsign-conversion)

# The startup code is an object library so the vector table is never dropped from an archive.
add_library(insole_board_stm32f405_startup OBJECT src/startup.cpp)
target_include_directories(insole_board_stm32f405_startup PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(insole_board_stm32f405_startup PRIVATE insole_warnings insole_hal_stm32f4)  # the register header

add_library(insole_board_semihosting STATIC src/semihosting.cpp)
target_include_directories(insole_board_semihosting PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(insole_board_semihosting PRIVATE insole_warnings)

# Linker scripts: stm32f405.ld (heel board, stack in CCM) and netduinoplus2_qemu.ld (QEMU).
# Interface targets so an image picks one: insole_board_ld_heel / insole_board_ld_qemu.
set(ld_dir ${CMAKE_CURRENT_SOURCE_DIR})
set(ld_common ${ld_dir}/memory.ld ${ld_dir}/sections.ld)
target_sources(insole_board_stm32f405 INTERFACE $<TARGET_OBJECTS:insole_board_stm32f405_startup>)
foreach(variant heel qemu)
  if(variant STREQUAL heel)
    set(script ${ld_dir}/stm32f405.ld)
  else()
    set(script ${ld_dir}/netduinoplus2_qemu.ld)
  endif()
  add_library(insole_board_ld_${variant} INTERFACE)
  target_link_options(insole_board_ld_${variant} INTERFACE -L${ld_dir} -T${script})
  set_property(TARGET insole_board_ld_${variant} APPEND PROPERTY INTERFACE_LINK_DEPENDS ${script} ${ld_common})
endforeach()
