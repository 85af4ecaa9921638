#include "hal/stm32f4/gpio.hpp"

#include "hal/stm32f4/regs.hpp"

namespace hal::stm32f4 {
using namespace reg;

void gpio_configure(Pin p, PinMode mode, PinSpeed speed, std::uint8_t af) {
    at(rcc::AHB1ENR) |= rcc::AHB1ENR_GPIO(p.port);
    const std::uint32_t base = gpio::port(p.port);
    const std::uint32_t two = 2u * p.pin;
    at(base + gpio::MODER) = (at(base + gpio::MODER) & ~(3u << two)) |
                             (static_cast<std::uint32_t>(mode) << two);
    at(base + gpio::OSPEEDR) = (at(base + gpio::OSPEEDR) & ~(3u << two)) |
                               (static_cast<std::uint32_t>(speed) << two);
    if (mode == PinMode::Alternate) {
        const std::uint32_t afr = p.pin < 8 ? gpio::AFRL : gpio::AFRH;
        const std::uint32_t four = 4u * (p.pin & 7u);
        at(base + afr) = (at(base + afr) & ~(0xFu << four)) | ((af & 0xFu) << four);
    }
}

void gpio_write(Pin p, bool high) {
    at(gpio::port(p.port) + gpio::BSRR) = high ? (1u << p.pin) : (1u << (16u + p.pin));
}

bool gpio_read(Pin p) { return (at(gpio::port(p.port) + gpio::IDR) & (1u << p.pin)) != 0; }

}  // namespace hal::stm32f4
