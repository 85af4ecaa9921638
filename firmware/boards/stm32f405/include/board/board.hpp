// Board bring-up of the STM32F405: clock tree, SysTick time base, watchdog, reset.
// Register-level, no vendor code; addresses in stm32f405_regs.hpp.
#pragma once

#include <cstdint>

namespace board {

inline constexpr std::uint32_t kHseHz = 8'000'000;
inline constexpr std::uint32_t kHsiHz = 16'000'000;
inline constexpr std::uint32_t kSysclkHz = 168'000'000;

struct ClockStatus {
    bool hse_ready = false;  // crystal started within the timeout
    bool pll_locked = false;
    bool on_pll = false;     // SYSCLK switched to the PLL (else stays on HSI 16 MHz)
    std::uint32_t sysclk_hz = kHsiHz;
};

// HSE 8 MHz -> PLL (M 8, N 336, P 2, Q 7): SYSCLK 168 MHz, USB/SDIO 48 MHz, AHB 168, APB1 42,
// APB2 84, flash 5 wait states + caches. Every ready bit is polled with a timeout (QEMU does not
// model the RCC): on a timeout the core stays on HSI and the status says so.
ClockStatus clock_init();
std::uint32_t sysclk_hz();

// SysTick from the core clock. Periodic: an interrupt every 1/rate_hz s, counted by
// systick_irq_count(). Free running: reload 2^24 - 1, wraps counted, systick_cycles() monotonic.
void systick_start_periodic(std::uint32_t rate_hz);
void systick_start_free_running();
std::uint32_t systick_irq_count();
std::uint64_t systick_cycles();  // ticks of the SysTick clock since start (both modes)
// SysTick ticks that a loop of exactly 2 000 000 instructions takes: under QEMU's -icount every
// instruction takes the same virtual time, so this scales ticks to instructions.
std::uint64_t systick_ticks_per_2m_instructions();

// DWT cycle counter (real silicon only; QEMU does not model it).
void cycle_counter_enable();
std::uint32_t cycle_counter();

// The independent watchdog is the HAL's (hal/stm32f4/iwdg.hpp).

[[noreturn]] void system_reset();

// Wait for an interrupt (sleep until the next SysTick).
inline void wait_for_interrupt() { __asm volatile("wfi" ::: "memory"); }

// Stack high-water mark: bytes of the main stack ever used (the startup paints it).
std::uint32_t stack_used_bytes();
std::uint32_t stack_size_bytes();

}  // namespace board
