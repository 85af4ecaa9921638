// STM32F4 GPIO pins, register level (RM0090 section 8).
#pragma once

#include <cstdint>

namespace hal::stm32f4 {

enum class PinMode : std::uint8_t { Input = 0, Output = 1, Alternate = 2, Analog = 3 };
enum class PinSpeed : std::uint8_t { Low = 0, Medium = 1, High = 2, VeryHigh = 3 };

struct Pin {
    std::uint8_t port;  // 0 = A, 1 = B, ...
    std::uint8_t pin;   // 0..15
};

// Enables the port clock and sets mode, speed and (for Alternate) the function number 0..15.
void gpio_configure(Pin p, PinMode mode, PinSpeed speed = PinSpeed::High, std::uint8_t af = 0);
// Atomic set/reset through BSRR.
void gpio_write(Pin p, bool high);
bool gpio_read(Pin p);

}  // namespace hal::stm32f4
