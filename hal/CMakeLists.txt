# Hardware seams (interfaces only), the MPU9250 + AK8963 driver over them, and the Linux
# implementations. Firmware-side code: no exceptions, no RTTI, -Wconversion.
add_library(insole_hal INTERFACE)
target_include_directories(insole_hal INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)

# Flags for HAL code compiled into the firmware (interface target so the Linux backend shares it).
add_library(insole_hal_flags INTERFACE)
target_compile_options(insole_hal_flags INTERFACE -fno-exceptions -fno-rtti -Wconversion -Wsign-conversion)

add_library(insole_mpu9250 STATIC
  mpu9250/src/aux_i2c.cpp
  mpu9250/src/mpu9250.cpp
  mpu9250/src/imu_array.cpp
)
target_include_directories(insole_mpu9250 PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/mpu9250/include)
target_link_libraries(insole_mpu9250 PUBLIC insole_hal PRIVATE insole_warnings insole_hal_flags)

if(CMAKE_SYSTEM_NAME STREQUAL "Linux" AND NOT CMAKE_CROSSCOMPILING)
  add_library(insole_hal_linux STATIC linux/src/socketcan.cpp linux/src/clock.cpp linux/src/serial_port.cpp)
  target_include_directories(insole_hal_linux PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/linux/include)
  target_link_libraries(insole_hal_linux PUBLIC insole_hal PRIVATE insole_warnings insole_hal_flags)
endif()

# STM32F4 register-level implementations of the seams (SPI1 + 8 chip selects, bxCAN1, TIM2
# frame clock, GPIO, IWDG): only in the cross build of a board that has one.
if(CMAKE_CROSSCOMPILING AND INSOLE_BOARD STREQUAL "stm32f405")
  add_library(insole_hal_stm32f4 STATIC
    stm32f4/src/gpio.cpp stm32f4/src/spi.cpp stm32f4/src/bxcan.cpp stm32f4/src/timer.cpp
    stm32f4/src/iwdg.cpp stm32f4/src/flash.cpp)
  target_include_directories(insole_hal_stm32f4 PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/stm32f4/include)
  target_link_libraries(insole_hal_stm32f4 PUBLIC insole_hal PRIVATE insole_warnings insole_hal_flags)
endif()
