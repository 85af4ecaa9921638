// Clock tree, SysTick, DWT, IWDG and reset of the STM32F405 (RM0090 sections 6, 7, 21).
#include "board/board.hpp"
#include "board/stm32f405_regs.hpp"

namespace board {
namespace {
using namespace reg;

// Ready bits polled at most this many times (~a few ms at 16 MHz; HSE starts in < 2 ms).
constexpr std::uint32_t kReadyTimeout = 50'000;

bool wait_set(std::uint32_t addr, std::uint32_t mask, std::uint32_t value) {
    for (std::uint32_t i = 0; i < kReadyTimeout; ++i)
        if ((at(addr) & mask) == value) return true;
    return false;
}

std::uint32_t g_sysclk_hz = kHsiHz;
volatile std::uint32_t g_systick_irqs = 0;
std::uint32_t g_systick_reload = systick::kMaxReload;
bool g_free_running = false;
}  // namespace

ClockStatus clock_init() {
    ClockStatus st;
    at(rcc::APB1ENR) |= rcc::APB1ENR_PWR;
    at(pwr::CR) |= pwr::CR_VOS_SCALE1;

    at(rcc::CR) |= rcc::CR_HSEON;
    st.hse_ready = wait_set(rcc::CR, rcc::CR_HSERDY, rcc::CR_HSERDY);
    if (!st.hse_ready) {
        at(rcc::CR) &= ~rcc::CR_HSEON;
        g_sysclk_hz = st.sysclk_hz;
        return st;
    }
    // 8 MHz / M 8 = 1 MHz VCO input; x N 336 = 336 MHz; / P 2 = 168 MHz; / Q 7 = 48 MHz.
    at(rcc::PLLCFGR) = rcc::pllcfgr(8, 336, 2, 7) | rcc::PLLCFGR_SRC_HSE;
    at(rcc::CR) |= rcc::CR_PLLON;
    st.pll_locked = wait_set(rcc::CR, rcc::CR_PLLRDY, rcc::CR_PLLRDY);
    if (!st.pll_locked) {
        g_sysclk_hz = st.sysclk_hz;
        return st;
    }
    // Wait states before the clock goes up; read back as RM0090 asks.
    at(flash::ACR) = flash::ACR_LATENCY_5WS | flash::ACR_PRFTEN | flash::ACR_ICEN | flash::ACR_DCEN;
    if ((at(flash::ACR) & flash::ACR_LATENCY_MASK) != flash::ACR_LATENCY_5WS) {
        g_sysclk_hz = st.sysclk_hz;
        return st;
    }
    at(rcc::CFGR) = rcc::CFGR_HPRE_DIV1 | rcc::CFGR_PPRE1_DIV4 | rcc::CFGR_PPRE2_DIV2 |
                    rcc::CFGR_SW_PLL;
    st.on_pll = wait_set(rcc::CFGR, rcc::CFGR_SWS_MASK, rcc::CFGR_SWS_PLL);
    st.sysclk_hz = st.on_pll ? kSysclkHz : kHsiHz;
    g_sysclk_hz = st.sysclk_hz;
    return st;
}

std::uint32_t sysclk_hz() { return g_sysclk_hz; }

void systick_start_periodic(std::uint32_t rate_hz) {
    g_free_running = false;
    g_systick_reload = g_sysclk_hz / rate_hz - 1u;
    at(systick::CTRL) = 0;
    at(systick::LOAD) = g_systick_reload;
    at(systick::VAL) = 0;
    at(systick::CTRL) = systick::CTRL_CLKSOURCE_CPU | systick::CTRL_TICKINT | systick::CTRL_ENABLE;
}

void systick_start_free_running() {
    g_free_running = true;
    g_systick_reload = systick::kMaxReload;
    at(systick::CTRL) = 0;
    at(systick::LOAD) = g_systick_reload;
    at(systick::VAL) = 0;
    at(systick::CTRL) = systick::CTRL_CLKSOURCE_CPU | systick::CTRL_TICKINT | systick::CTRL_ENABLE;
}

std::uint32_t systick_irq_count() { return g_systick_irqs; }

std::uint64_t systick_cycles() {
    // Re-read when the interrupt count changed under us (a wrap between the two reads).
    for (;;) {
        const std::uint32_t n = g_systick_irqs;
        const std::uint32_t val = at(systick::VAL);
        if (n == g_systick_irqs)
            return static_cast<std::uint64_t>(n) * (g_systick_reload + 1u) + (g_systick_reload - val);
    }
}

std::uint64_t systick_ticks_per_2m_instructions() {
    const std::uint64_t c0 = systick_cycles();
    std::uint32_t n = 1'000'000;
    __asm volatile("1: subs %0, %0, #1\n bne 1b\n" : "+r"(n) : : "cc");  // 2 instructions a turn
    return systick_cycles() - c0;
}

void cycle_counter_enable() {
    at(scb::DEMCR) |= scb::DEMCR_TRCENA;
    at(dwt::CYCCNT) = 0;
    at(dwt::CTRL) |= dwt::CTRL_CYCCNTENA;
}
std::uint32_t cycle_counter() { return at(dwt::CYCCNT); }

void system_reset() {
    __asm volatile("dsb" ::: "memory");
    at(scb::AIRCR) = scb::AIRCR_SYSRESET;
    __asm volatile("dsb" ::: "memory");
    for (;;) {}
}

}  // namespace board

extern "C" void SysTick_Handler() { ++board::g_systick_irqs; }
