// TIM2 as the 400 Hz frame clock and the microsecond time base (hal::Clock), register level
// (RM0090 section 18). The 32-bit counter runs at 1 MHz and wraps at the frame period; the
// update interrupt counts frames, so now_us() = frames * period + counter.
#pragma once

#include "hal/clock.hpp"

#include <cstdint>

extern "C" void TIM2_IRQHandler();

namespace hal::stm32f4 {

class FrameTimer final : public hal::Clock {
public:
    // pclk1_timer_hz: the APB1 timer clock (2 x APB1 when APB1 is divided: 84 MHz on the heel
    // board). false when the rate does not divide 1 MHz into whole microseconds.
    bool start(std::uint32_t pclk1_timer_hz, std::uint32_t frame_hz);
    std::uint64_t now_us() const override;
    void delay_us(std::uint32_t us) override;
    // Frame ticks since start (the update interrupt's count).
    std::uint32_t frames() const;
    std::uint32_t period_us() const { return period_us_; }

private:
    std::uint32_t period_us_ = 2500;
};

}  // namespace hal::stm32f4
