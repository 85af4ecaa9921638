// bxCAN1 (hal::CanBus), register level (RM0090 section 32): classic frames, three transmit
// mailboxes sent in request order behind a 16-frame software queue (hal::CanTxQueue) drained by
// send() and by the transmit-mailbox-empty interrupt (CAN1_TX), receive FIFO 0 polled, up to 14
// mask filters, automatic bus-off recovery. Heel board pins: CAN1_RX PB8, CAN1_TX PB9 (AF9).
#pragma once

#include "hal/can.hpp"
#include "hal/can_tx_queue.hpp"

#include <cstdint>

namespace hal::stm32f4 {

struct BxCanCounters {
    std::uint32_t sent = 0;          // frames written to a mailbox (each once)
    std::uint32_t tx_full = 0;       // send() found the software queue full (WouldBlock)
    std::uint32_t rx_overruns = 0;   // FIFO 0 overflowed: frames lost in hardware
    std::uint32_t bus_off = 0;       // send() saw the controller bus-off
};

class BxCan1 final : public hal::CanBus {
public:
    // One pose epoch's worst burst is 9 frames (3 pose, floor, step, health, board health,
    // heartbeat, identity): 3 in the mailboxes, 6 waiting; 16 leaves room for a second burst
    // while the bus is slow (docs/firmware.md#heel-board).
    static constexpr std::size_t kTxQueueDepth = 16;

    // APB1 clock and bit rate (1 Mbit/s on 42 MHz: 3 x 14 time quanta, sample point 86 %).
    // Timeout (status polls) when the controller does not leave/enter initialization (no
    // transceiver, bus stuck): returns Timeout and the bus stays unusable, never blocks.
    Status init(std::uint32_t pclk1_hz, std::uint32_t bitrate = 1'000'000);
    // Queues the frame (WouldBlock, counted, when the queue is full: the newest frame is the one
    // dropped) and loads empty mailboxes; the CAN1_TX interrupt loads the rest as they empty.
    Status send(const CanFrame& frame) override;
    Status receive(CanFrame& frame) override;
    Status set_filters(const CanFilter* filters, std::size_t n) override;
    const BxCanCounters& counters() const { return counters_; }
    const CanTxQueueCounters& tx_queue() const;
    // The CAN1_TX interrupt: acknowledges the completed mailboxes and refills them.
    void on_tx_interrupt();

private:
    void load_mailboxes();  // caller holds interrupts off (or is the interrupt)

    bool ready_ = false;
    BxCanCounters counters_{};
    // The queue itself is a static of bxcan.cpp (one CAN1): zero-initialized RAM, where a member
    // would put its 256 bytes of zeros in .data (the object has a vtable) and so in flash.
};

}  // namespace hal::stm32f4
