#include "hal/stm32f4/spi.hpp"

#include "hal/stm32f4/gpio.hpp"
#include "hal/stm32f4/regs.hpp"

namespace hal::stm32f4 {
namespace {
using namespace reg;
constexpr std::uint32_t kSpiTimeout = 10'000;  // status polls per byte before giving up
constexpr std::uint8_t kCsPort = 1;            // GPIOB
constexpr std::uint8_t kSpiAf = 5;
}  // namespace

void Spi1::init(std::uint32_t pclk_hz) {
    pclk_hz_ = pclk_hz;
    at(rcc::APB2ENR) |= rcc::APB2ENR_SPI1;
    for (std::uint8_t pin = 5; pin <= 7; ++pin)
        gpio_configure(Pin{0, pin}, PinMode::Alternate, PinSpeed::VeryHigh, kSpiAf);
    for (std::uint8_t cs = 0; cs < kChipSelects; ++cs) {
        gpio_write(Pin{kCsPort, cs}, true);  // deselected before it becomes an output
        gpio_configure(Pin{kCsPort, cs}, PinMode::Output, PinSpeed::High);
    }
}

bool Spi1::exchange(std::uint8_t out, std::uint8_t& in) {
    const std::uint32_t base = spi::SPI1;
    std::uint32_t n = 0;
    while ((at(base + spi::SR) & spi::SR_TXE) == 0)
        if (++n > kSpiTimeout) return false;
    at(base + spi::DR) = out;
    n = 0;
    while ((at(base + spi::SR) & spi::SR_RXNE) == 0)
        if (++n > kSpiTimeout) return false;
    in = static_cast<std::uint8_t>(at(base + spi::DR));
    return true;
}

bool Spi1::transfer(std::uint8_t cs, std::uint32_t clock_hz, const std::uint8_t* send,
                    std::size_t send_len, std::uint8_t* recv, std::size_t recv_len) {
    if (cs >= kChipSelects) return false;
    // Smallest divider 2^(br+1) whose clock does not exceed the request.
    std::uint32_t br = 0;
    while (br < 7 && (pclk_hz_ >> (br + 1)) > clock_hz) ++br;
    const std::uint32_t base = spi::SPI1;
    at(base + spi::CR1) = 0;
    at(base + spi::CR1) = spi::CR1_CPHA | spi::CR1_CPOL | spi::CR1_MSTR | (br << spi::CR1_BR_SHIFT) |
                          spi::CR1_SSM | spi::CR1_SSI | spi::CR1_SPE;
    gpio_write(Pin{kCsPort, cs}, false);  // select
    bool ok = true;
    std::uint8_t dummy = 0;
    for (std::size_t i = 0; ok && i < send_len; ++i) ok = exchange(send[i], dummy);
    for (std::size_t i = 0; ok && i < recv_len; ++i) ok = exchange(0xFF, recv[i]);
    std::uint32_t n = 0;
    while ((at(base + spi::SR) & spi::SR_BSY) != 0 && ++n < kSpiTimeout) {}
    gpio_write(Pin{kCsPort, cs}, true);  // deselect
    if (!ok) ++errors_;
    return ok;
}

}  // namespace hal::stm32f4
