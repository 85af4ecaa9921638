// Polled USART driver (8N1, no flow control) for the board-to-host serial link. Register-level
// (usart_regs.hpp); no interrupts, no DMA: the main loop moves bytes with poll_tx / poll_rx.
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
    std::uint32_t rx_errors() const { return rx_errors_; }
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
