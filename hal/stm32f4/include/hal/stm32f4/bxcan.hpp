// bxCAN1 (hal::CanBus), register level (RM0090 section 32): classic frames, three transmit
// mailboxes sent in request order, receive FIFO 0 polled, up to 14 mask filters, automatic
// bus-off recovery. Heel board pins: CAN1_RX PB8, CAN1_TX PB9 (AF9).
#pragma once

#include "hal/can.hpp"

#include <cstdint>

namespace hal::stm32f4 {

struct BxCanCounters {
    std::uint32_t sent = 0;
    std::uint32_t tx_full = 0;       // send() found no empty mailbox (WouldBlock)
    std::uint32_t rx_overruns = 0;   // FIFO 0 overflowed: frames lost in hardware
    std::uint32_t bus_off = 0;       // send() saw the controller bus-off
};

class BxCan1 final : public hal::CanBus {
public:
    // APB1 clock and bit rate (1 Mbit/s on 42 MHz: 3 x 14 time quanta, sample point 86 %).
    // Timeout (status polls) when the controller does not leave/enter initialization (no
    // transceiver, bus stuck): returns Timeout and the bus stays unusable, never blocks.
    Status init(std::uint32_t pclk1_hz, std::uint32_t bitrate = 1'000'000);
    Status send(const CanFrame& frame) override;
    Status receive(CanFrame& frame) override;
    Status set_filters(const CanFilter* filters, std::size_t n) override;
    const BxCanCounters& counters() const { return counters_; }

private:
    bool ready_ = false;
    BxCanCounters counters_{};
};

}  // namespace hal::stm32f4
