// USART registers of the STM32F405 (RM0090 section 30.6), written from the reference manual.
#pragma once

#include <cstdint>

namespace board::reg::usart {
inline constexpr std::uint32_t USART1 = 0x40011000;  // APB2; TX PA9, RX PA10 (AF7)
inline constexpr std::uint32_t USART2 = 0x40004400;  // APB1; TX PA2, RX PA3 (AF7)
inline constexpr std::uint32_t SR = 0x00;
inline constexpr std::uint32_t DR = 0x04;
inline constexpr std::uint32_t BRR = 0x08;
inline constexpr std::uint32_t CR1 = 0x0C;
inline constexpr std::uint32_t CR2 = 0x10;
inline constexpr std::uint32_t CR3 = 0x14;
inline constexpr std::uint32_t SR_PE = 1u << 0;
inline constexpr std::uint32_t SR_FE = 1u << 1;
inline constexpr std::uint32_t SR_NF = 1u << 2;
inline constexpr std::uint32_t SR_ORE = 1u << 3;
inline constexpr std::uint32_t SR_RXNE = 1u << 5;
inline constexpr std::uint32_t SR_TC = 1u << 6;
inline constexpr std::uint32_t SR_TXE = 1u << 7;
inline constexpr std::uint32_t CR1_RE = 1u << 2;
inline constexpr std::uint32_t CR1_TE = 1u << 3;
inline constexpr std::uint32_t CR1_UE = 1u << 13;
// RCC enable bits of the two ports.
inline constexpr std::uint32_t APB2ENR_USART1 = 1u << 4;
inline constexpr std::uint32_t APB1ENR_USART2 = 1u << 17;
inline constexpr std::uint32_t kAf7 = 7;
}  // namespace board::reg::usart
