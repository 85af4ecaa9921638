#include "hal/stm32f4/timer.hpp"

#include "hal/stm32f4/regs.hpp"

namespace {
volatile std::uint32_t g_tim2_frames = 0;
}

extern "C" void TIM2_IRQHandler() {
    using namespace hal::stm32f4::reg;
    at(tim::TIM2 + tim::SR) = ~tim::SR_UIF;  // rc_w0: clear only the update flag
    g_tim2_frames = g_tim2_frames + 1u;
}

namespace hal::stm32f4 {
using namespace reg;

bool FrameTimer::start(std::uint32_t pclk1_timer_hz, std::uint32_t frame_hz) {
    if (frame_hz == 0 || pclk1_timer_hz % 1'000'000u != 0 || 1'000'000u % frame_hz != 0) return false;
    period_us_ = 1'000'000u / frame_hz;
    at(rcc::APB1ENR) |= rcc::APB1ENR_TIM2;
    const std::uint32_t t = tim::TIM2;
    at(t + tim::CR1) = 0;
    at(t + tim::PSC) = pclk1_timer_hz / 1'000'000u - 1u;
    at(t + tim::ARR) = period_us_ - 1u;
    at(t + tim::EGR) = tim::EGR_UG;  // load PSC/ARR now
    at(t + tim::SR) = 0;
    g_tim2_frames = 0;
    at(t + tim::DIER) = tim::DIER_UIE;
    at(nvic::ISER(tim::kIrqTim2)) = 1u << (tim::kIrqTim2 % 32u);
    at(t + tim::CR1) = tim::CR1_CEN;
    return true;
}

std::uint32_t FrameTimer::frames() const { return g_tim2_frames; }

std::uint64_t FrameTimer::now_us() const {
    // Re-read when the update interrupt ran in between, or the counter wrapped with the
    // interrupt still pending (flag set, count not yet incremented).
    for (;;) {
        const std::uint32_t f = g_tim2_frames;
        const std::uint32_t cnt = at(tim::TIM2 + tim::CNT);
        const bool pending = (at(tim::TIM2 + tim::SR) & tim::SR_UIF) != 0;
        if (f != g_tim2_frames) continue;
        const std::uint64_t frames = static_cast<std::uint64_t>(f) + (pending ? 1u : 0u);
        // CNT never exceeds ARR on silicon; QEMU 7.2's timer model can read past it, which would
        // make the time jump backwards at the next tick.
        const std::uint32_t within = pending && cnt > period_us_ / 2u ? 0u : (cnt < period_us_ ? cnt : period_us_ - 1u);
        return frames * period_us_ + within;
    }
}

void FrameTimer::delay_us(std::uint32_t us) {
    const std::uint64_t end = now_us() + us;
    while (now_us() < end) {}
}

}  // namespace hal::stm32f4
