// STM32F405 / Cortex-M4 register addresses and bits used by this board, written from the
// STM32F4 reference manual (RM0090) and the ARMv7-M architecture manual. Only what we use; the
// peripherals the HAL drives (GPIO, SPI, bxCAN, TIM2, USART, IWDG, the RCC enables) are in
// hal/stm32f4/include/hal/stm32f4/regs.hpp, and so is the one register accessor.
#pragma once

#include "hal/stm32f4/regs.hpp"

#include <cstdint>

namespace board::reg {

using hal::stm32f4::reg::at;

// --- Cortex-M4 system control space -------------------------------------------------------
namespace scb {
inline constexpr std::uint32_t VTOR = 0xE000ED08;
inline constexpr std::uint32_t AIRCR = 0xE000ED0C;
inline constexpr std::uint32_t CPACR = 0xE000ED88;
inline constexpr std::uint32_t DEMCR = 0xE000EDFC;
inline constexpr std::uint32_t CPACR_CP10_CP11_FULL = 0xFu << 20;
inline constexpr std::uint32_t AIRCR_SYSRESET = (0x05FAu << 16) | (1u << 2);
inline constexpr std::uint32_t DEMCR_TRCENA = 1u << 24;
}  // namespace scb

namespace systick {
inline constexpr std::uint32_t CTRL = 0xE000E010;
inline constexpr std::uint32_t LOAD = 0xE000E014;
inline constexpr std::uint32_t VAL = 0xE000E018;
inline constexpr std::uint32_t CTRL_ENABLE = 1u << 0;
inline constexpr std::uint32_t CTRL_TICKINT = 1u << 1;
inline constexpr std::uint32_t CTRL_CLKSOURCE_CPU = 1u << 2;
inline constexpr std::uint32_t CTRL_COUNTFLAG = 1u << 16;
inline constexpr std::uint32_t kMaxReload = 0x00FFFFFF;
}  // namespace systick

namespace dwt {
inline constexpr std::uint32_t CTRL = 0xE0001000;
inline constexpr std::uint32_t CYCCNT = 0xE0001004;
inline constexpr std::uint32_t CTRL_CYCCNTENA = 1u << 0;
}  // namespace dwt

// --- RCC (0x4002 3800) ---------------------------------------------------------------------
namespace rcc {
inline constexpr std::uint32_t BASE = 0x40023800;
inline constexpr std::uint32_t CR = BASE + 0x00;
inline constexpr std::uint32_t PLLCFGR = BASE + 0x04;
inline constexpr std::uint32_t CFGR = BASE + 0x08;
using hal::stm32f4::reg::rcc::AHB1ENR;  // BASE + 0x30
using hal::stm32f4::reg::rcc::APB1ENR;  // BASE + 0x40
using hal::stm32f4::reg::rcc::APB2ENR;  // BASE + 0x44
inline constexpr std::uint32_t CSR = BASE + 0x74;

inline constexpr std::uint32_t CR_HSION = 1u << 0;
inline constexpr std::uint32_t CR_HSIRDY = 1u << 1;
inline constexpr std::uint32_t CR_HSEON = 1u << 16;
inline constexpr std::uint32_t CR_HSERDY = 1u << 17;
inline constexpr std::uint32_t CR_PLLON = 1u << 24;
inline constexpr std::uint32_t CR_PLLRDY = 1u << 25;

inline constexpr std::uint32_t PLLCFGR_SRC_HSE = 1u << 22;
constexpr std::uint32_t pllcfgr(std::uint32_t m, std::uint32_t n, std::uint32_t p, std::uint32_t q) {
    // PLLM[5:0], PLLN[14:6], PLLP[17:16] = p/2 - 1, PLLQ[27:24]
    return (m << 0) | (n << 6) | (((p / 2u) - 1u) << 16) | (q << 24);
}

inline constexpr std::uint32_t CFGR_SW_MASK = 0x3u << 0;
inline constexpr std::uint32_t CFGR_SW_HSI = 0x0u << 0;
inline constexpr std::uint32_t CFGR_SW_PLL = 0x2u << 0;
inline constexpr std::uint32_t CFGR_SWS_MASK = 0x3u << 2;
inline constexpr std::uint32_t CFGR_SWS_PLL = 0x2u << 2;
inline constexpr std::uint32_t CFGR_HPRE_DIV1 = 0x0u << 4;
inline constexpr std::uint32_t CFGR_PPRE1_DIV4 = 0x5u << 10;  // APB1 42 MHz (max 42)
inline constexpr std::uint32_t CFGR_PPRE2_DIV2 = 0x4u << 13;  // APB2 84 MHz (max 84)

inline constexpr std::uint32_t APB1ENR_PWR = 1u << 28;
}  // namespace rcc

namespace pwr {
inline constexpr std::uint32_t CR = 0x40007000;
inline constexpr std::uint32_t CR_VOS_SCALE1 = 1u << 14;  // needed for 168 MHz
}  // namespace pwr

namespace flash {
inline constexpr std::uint32_t ACR = 0x40023C00;
inline constexpr std::uint32_t ACR_LATENCY_5WS = 5u << 0;  // 150 < HCLK <= 168 MHz at 2.7-3.6 V
inline constexpr std::uint32_t ACR_LATENCY_MASK = 0x7u << 0;
inline constexpr std::uint32_t ACR_PRFTEN = 1u << 8;
inline constexpr std::uint32_t ACR_ICEN = 1u << 9;
inline constexpr std::uint32_t ACR_DCEN = 1u << 10;
}  // namespace flash


}  // namespace board::reg
