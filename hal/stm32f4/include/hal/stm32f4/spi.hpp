// Polled SPI1 master with eight GPIO chip selects (hal::SpiBus), register level (RM0090 28).
// Heel board rev A pin-out: SCK PA5, MISO PA6, MOSI PA7 (AF5), chip selects PB0..PB7 active
// low. MPU9250: SPI mode 3, MSB first.
#pragma once

#include "hal/spi.hpp"

#include <cstdint>

namespace hal::stm32f4 {

class Spi1 final : public hal::SpiBus {
public:
    static constexpr std::uint8_t kChipSelects = 8;
    void init(std::uint32_t pclk_hz);
    // Never blocks for long: every status poll has a bound; a timeout counts an error.
    bool transfer(std::uint8_t cs, std::uint32_t clock_hz, const std::uint8_t* send,
                  std::size_t send_len, std::uint8_t* recv, std::size_t recv_len) override;
    std::uint32_t errors() const { return errors_; }

private:
    bool exchange(std::uint8_t out, std::uint8_t& in);
    std::uint32_t pclk_hz_ = 84'000'000;
    std::uint32_t errors_ = 0;
};

}  // namespace hal::stm32f4
