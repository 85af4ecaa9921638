// STM32F4 peripheral registers driven by the HAL (addresses and bits from RM0090 rev 19:
// memory map section 2.3, RCC 7.3, GPIO 8.4, SPI 28.5, bxCAN 32.9, TIM2..5 18.4, IWDG 21.4,
// USART 30.6).
// Our own header: no vendor code. The clock tree and core registers are the board's
// (firmware/boards/stm32f405/include/board/stm32f405_regs.hpp).
#pragma once

#include <cstdint>

namespace hal::stm32f4::reg {

inline volatile std::uint32_t& at(std::uint32_t addr) {
    return *reinterpret_cast<volatile std::uint32_t*>(static_cast<std::uintptr_t>(addr));
}

// --- RCC clock enables ------------------------------------------------------------------
namespace rcc {
inline constexpr std::uint32_t AHB1ENR = 0x40023830;
inline constexpr std::uint32_t APB1ENR = 0x40023840;
inline constexpr std::uint32_t APB2ENR = 0x40023844;
constexpr std::uint32_t AHB1ENR_GPIO(unsigned port) { return 1u << port; }  // A = 0 .. I = 8
inline constexpr std::uint32_t APB1ENR_TIM2 = 1u << 0;
inline constexpr std::uint32_t APB1ENR_CAN1 = 1u << 25;
inline constexpr std::uint32_t APB2ENR_SPI1 = 1u << 12;
}  // namespace rcc

// --- GPIO (AHB1, port n at 0x4002 0000 + 0x400 n) -------------------------------------------
namespace gpio {
constexpr std::uint32_t port(unsigned index) { return 0x40020000u + 0x400u * index; }
inline constexpr std::uint32_t MODER = 0x00;
inline constexpr std::uint32_t OTYPER = 0x04;
inline constexpr std::uint32_t OSPEEDR = 0x08;
inline constexpr std::uint32_t PUPDR = 0x0C;
inline constexpr std::uint32_t IDR = 0x10;
inline constexpr std::uint32_t ODR = 0x14;
inline constexpr std::uint32_t BSRR = 0x18;
inline constexpr std::uint32_t AFRL = 0x20;
inline constexpr std::uint32_t AFRH = 0x24;
}  // namespace gpio

// --- SPI1 (APB2, 0x4001 3000) --------------------------------------------------------------
namespace spi {
inline constexpr std::uint32_t SPI1 = 0x40013000;
inline constexpr std::uint32_t CR1 = 0x00;
inline constexpr std::uint32_t SR = 0x08;
inline constexpr std::uint32_t DR = 0x0C;
inline constexpr std::uint32_t CR1_CPHA = 1u << 0;
inline constexpr std::uint32_t CR1_CPOL = 1u << 1;
inline constexpr std::uint32_t CR1_MSTR = 1u << 2;
inline constexpr std::uint32_t CR1_BR_SHIFT = 3;  // f_PCLK / 2^(BR+1)
inline constexpr std::uint32_t CR1_SPE = 1u << 6;
inline constexpr std::uint32_t CR1_SSI = 1u << 8;
inline constexpr std::uint32_t CR1_SSM = 1u << 9;
inline constexpr std::uint32_t SR_RXNE = 1u << 0;
inline constexpr std::uint32_t SR_TXE = 1u << 1;
inline constexpr std::uint32_t SR_BSY = 1u << 7;
}  // namespace spi

// --- bxCAN1 (APB1, 0x4000 6400) ------------------------------------------------------------
namespace can {
inline constexpr std::uint32_t CAN1 = 0x40006400;
inline constexpr std::uint32_t MCR = 0x000;
inline constexpr std::uint32_t MSR = 0x004;
inline constexpr std::uint32_t TSR = 0x008;
inline constexpr std::uint32_t RF0R = 0x00C;
inline constexpr std::uint32_t IER = 0x014;
inline constexpr std::uint32_t ESR = 0x018;
inline constexpr std::uint32_t BTR = 0x01C;
constexpr std::uint32_t TIR(unsigned mb) { return 0x180u + 0x10u * mb; }   // tx mailbox id
constexpr std::uint32_t TDTR(unsigned mb) { return 0x184u + 0x10u * mb; }  // length
constexpr std::uint32_t TDLR(unsigned mb) { return 0x188u + 0x10u * mb; }  // data 0..3
constexpr std::uint32_t TDHR(unsigned mb) { return 0x18Cu + 0x10u * mb; }  // data 4..7
inline constexpr std::uint32_t RI0R = 0x1B0;
inline constexpr std::uint32_t RDT0R = 0x1B4;
inline constexpr std::uint32_t RDL0R = 0x1B8;
inline constexpr std::uint32_t RDH0R = 0x1BC;
inline constexpr std::uint32_t FMR = 0x200;
inline constexpr std::uint32_t FM1R = 0x204;   // 0 = mask mode
inline constexpr std::uint32_t FS1R = 0x20C;   // 1 = single 32-bit scale
inline constexpr std::uint32_t FFA1R = 0x214;  // 0 = FIFO 0
inline constexpr std::uint32_t FA1R = 0x21C;   // filter active
constexpr std::uint32_t FR1(unsigned bank) { return 0x240u + 8u * bank; }
constexpr std::uint32_t FR2(unsigned bank) { return 0x244u + 8u * bank; }
inline constexpr unsigned kFilterBanks = 14;   // CAN1's share with the reset CAN2SB = 14

inline constexpr std::uint32_t MCR_INRQ = 1u << 0;
inline constexpr std::uint32_t MCR_SLEEP = 1u << 1;
inline constexpr std::uint32_t MCR_TXFP = 1u << 2;   // transmit in request order
inline constexpr std::uint32_t MCR_ABOM = 1u << 6;   // automatic bus-off recovery
inline constexpr std::uint32_t MSR_INAK = 1u << 0;
inline constexpr std::uint32_t MSR_SLAK = 1u << 1;
constexpr std::uint32_t TSR_TME(unsigned mb) { return 1u << (26u + mb); }
constexpr std::uint32_t TSR_RQCP(unsigned mb) { return 1u << (8u * mb); }  // request completed, w1c
inline constexpr std::uint32_t IER_TMEIE = 1u << 0;  // interrupt while an RQCPx bit is set
inline constexpr unsigned kIrqCan1Tx = 19;
inline constexpr std::uint32_t RF0R_FMP_MASK = 0x3u;
inline constexpr std::uint32_t RF0R_FOVR = 1u << 4;
inline constexpr std::uint32_t RF0R_RFOM = 1u << 5;
inline constexpr std::uint32_t ESR_BOFF = 1u << 2;
inline constexpr std::uint32_t IR_TXRQ = 1u << 0;    // TIxR
inline constexpr std::uint32_t IR_RTR = 1u << 1;
inline constexpr std::uint32_t IR_IDE = 1u << 2;
inline constexpr std::uint32_t IR_STID_SHIFT = 21;
inline constexpr std::uint32_t IR_EXID_SHIFT = 3;
inline constexpr std::uint32_t FMR_FINIT = 1u << 0;
constexpr std::uint32_t btr(std::uint32_t brp, std::uint32_t ts1, std::uint32_t ts2, std::uint32_t sjw) {
    return ((sjw - 1u) << 24) | ((ts2 - 1u) << 20) | ((ts1 - 1u) << 16) | (brp - 1u);
}
}  // namespace can

// --- TIM2 (APB1, 32-bit, 0x4000 0000) ------------------------------------------------------
namespace tim {
inline constexpr std::uint32_t TIM2 = 0x40000000;
inline constexpr std::uint32_t CR1 = 0x00;
inline constexpr std::uint32_t DIER = 0x0C;
inline constexpr std::uint32_t SR = 0x10;
inline constexpr std::uint32_t EGR = 0x14;
inline constexpr std::uint32_t CNT = 0x24;
inline constexpr std::uint32_t PSC = 0x28;
inline constexpr std::uint32_t ARR = 0x2C;
inline constexpr std::uint32_t CR1_CEN = 1u << 0;
inline constexpr std::uint32_t DIER_UIE = 1u << 0;
inline constexpr std::uint32_t SR_UIF = 1u << 0;
inline constexpr std::uint32_t EGR_UG = 1u << 0;
inline constexpr unsigned kIrqTim2 = 28;
}  // namespace tim

// --- NVIC ----------------------------------------------------------------------------------
namespace nvic {
constexpr std::uint32_t ISER(unsigned irq) { return 0xE000E100u + 4u * (irq / 32u); }
}  // namespace nvic

// --- USART1 (APB2, 0x4001 1000) and USART2 (APB1, 0x4000 4400) ---------------------------------
namespace usart {
inline constexpr std::uint32_t USART1 = 0x40011000;  // TX PA9, RX PA10 (AF7)
inline constexpr std::uint32_t USART2 = 0x40004400;  // TX PA2, RX PA3 (AF7)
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
inline constexpr std::uint32_t CR1_RXNEIE = 1u << 5;  // RXNE or ORE raise the interrupt
inline constexpr std::uint32_t CR1_UE = 1u << 13;
inline constexpr std::uint32_t APB2ENR_USART1 = 1u << 4;   // RCC enable bits of the two ports
inline constexpr std::uint32_t APB1ENR_USART2 = 1u << 17;
inline constexpr std::uint32_t kAf7 = 7;
inline constexpr unsigned kIrqUsart1 = 37;
}  // namespace usart

// --- IWDG (0x4000 3000), clocked by LSI ~32 kHz ----------------------------------------------
namespace iwdg {
inline constexpr std::uint32_t KR = 0x40003000;
inline constexpr std::uint32_t PR = 0x40003004;
inline constexpr std::uint32_t RLR = 0x40003008;
inline constexpr std::uint32_t KEY_START = 0xCCCC;
inline constexpr std::uint32_t KEY_RELOAD = 0xAAAA;
inline constexpr std::uint32_t KEY_UNLOCK = 0x5555;
}  // namespace iwdg

// --- Flash interface (RM0090 3.9) ------------------------------------------------------------
namespace flash {
inline constexpr std::uint32_t KEYR = 0x40023C04;
inline constexpr std::uint32_t SR = 0x40023C0C;
inline constexpr std::uint32_t CR = 0x40023C10;
inline constexpr std::uint32_t KEY1 = 0x45670123;
inline constexpr std::uint32_t KEY2 = 0xCDEF89AB;
inline constexpr std::uint32_t SR_BSY = 1u << 16;
inline constexpr std::uint32_t SR_ERRORS = 0xF0u;  // PGSERR, PGPERR, PGAERR, WRPERR
inline constexpr std::uint32_t SR_EOP = 1u << 0;
inline constexpr std::uint32_t CR_PG = 1u << 0;
inline constexpr std::uint32_t CR_SER = 1u << 1;
constexpr std::uint32_t CR_SNB(std::uint32_t n) { return (n & 0xFu) << 3; }
inline constexpr std::uint32_t CR_PSIZE_X32 = 2u << 8;
inline constexpr std::uint32_t CR_STRT = 1u << 16;
inline constexpr std::uint32_t CR_LOCK = 1u << 31;
}  // namespace flash

}  // namespace hal::stm32f4::reg
