// USART driver (8N1, no flow control) for the board-to-host serial link. Register-level
// (registers in hal/stm32f4/include/hal/stm32f4/regs.hpp), no DMA. Transmit is polled (tx_ready / put) by the main loop. Receive is
// polled (get) or, on USART1, by the RXNE interrupt into a 256-byte ring (enable_rx_interrupt /
// get_buffered), so a host command that arrives while the main loop sleeps in WFI or runs a frame
// is not lost in the one-byte data register (QEMU 7.2 models RXNEIE, not TXEIE).
// Under QEMU (netduinoplus2) USART1 is the first -serial; QEMU ignores the baud rate and TX
// is always ready.
#pragma once

#include <cstdint>

namespace board {

enum class UsartPort : std::uint8_t { Usart1, Usart2 };

class Usart {
public:
    // Clocks the port and its pins (AF7), sets the baud rate from the APB clock of the port
    // (APB2 for USART1, APB1 for USART2) and enables TX and RX.
    void init(UsartPort port, std::uint32_t baud, std::uint32_t pclk_hz);
    bool tx_ready() const;
    void put(std::uint8_t b);  // only when tx_ready()
    // True and one byte when one arrived. Overrun / framing / noise errors are counted.
    bool get(std::uint8_t& b);
    // USART1 only: RXNE (and overrun) interrupt on, bytes kept in a ring for get_buffered().
    void enable_rx_interrupt();
    bool get_buffered(std::uint8_t& b);
    std::uint32_t rx_ring_overflows() const;  // bytes lost because the ring was full
    std::uint32_t rx_errors() const;  // polled errors + those seen by the interrupt
    std::uint32_t actual_baud() const { return actual_baud_; }

private:
    std::uint32_t base_ = 0;
    std::uint32_t rx_errors_ = 0;
    std::uint32_t actual_baud_ = 0;
};

// APB clocks of clock_init(): 84 MHz (APB2) and 42 MHz (APB1) on the PLL, 16 MHz on HSI.
std::uint32_t apb2_hz();
std::uint32_t apb1_hz();

}  // namespace board
