// Independent watchdog (hal::Watchdog), register level (RM0090 section 21): clocked by the
// LSI (~32 kHz), resets the chip after about timeout_ms without a kick; cannot be stopped.
#pragma once

#include "hal/clock.hpp"

#include <cstdint>

namespace hal::stm32f4 {

class Iwdg final : public hal::Watchdog {
public:
    void start(std::uint32_t timeout_ms);
    void kick() override;
    std::uint32_t kicks() const { return kicks_; }

private:
    std::uint32_t kicks_ = 0;
};

}  // namespace hal::stm32f4
