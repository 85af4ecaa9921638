// Bounded software transmit queue in front of a CAN controller's transmit mailboxes (bxCAN has
// three): a static ring of N frames, no heap, no hardware. The driver pushes every frame it is
// given and drains the ring into the mailboxes whenever one is empty (bxCAN: from send() and from
// the transmit-mailbox-empty interrupt). Frames leave in the order they were pushed (the driver
// keeps that order on the bus: bxCAN with TXFP sends its mailboxes in request order), so the
// order per id is kept; a frame is handed to a mailbox exactly once.
// Full queue: the frame being pushed is refused and counted (`dropped`); frames already queued
// are never discarded, so the newest frames are the ones lost first and the order stays whole.
// Not thread-safe by itself: the driver serializes push and drain (bxCAN: interrupts masked
// around the main loop's part).
#pragma once

#include "hal/can.hpp"

#include <cstddef>
#include <cstdint>

namespace hal {

// What a transmit mailbox needs of a frame (16 bytes; the receive timestamp is not kept).
struct CanTxEntry {
    std::uint32_t id = 0;
    bool extended = false;
    bool rtr = false;
    std::uint8_t dlc = 0;
    std::uint8_t data[8] = {};
};

struct CanTxQueueCounters {
    std::uint32_t queued = 0;      // frames accepted into the ring
    std::uint32_t loaded = 0;      // frames handed to a mailbox (each exactly once)
    std::uint32_t dropped = 0;     // frames refused because the ring was full
    std::uint32_t high_water = 0;  // most frames waiting at once
};

template <std::size_t N> class CanTxQueue {
    static_assert(N >= 1 && N <= 255 && (N & (N - 1)) == 0, "depth: a power of two below 256");

public:
    static constexpr std::size_t kDepth = N;

    // False (and counted) when the ring is full: the new frame is the one dropped.
    bool push(const CanFrame& f) {
        if (size() == N) {
            ++counters_.dropped;
            return false;
        }
        CanTxEntry& e = ring_[head_ % N];
        e.id = f.id;
        e.extended = f.extended;
        e.rtr = f.rtr;
        e.dlc = f.dlc;
        for (int i = 0; i < 8; ++i) e.data[i] = f.data[i];
        ++head_;
        ++counters_.queued;
        if (size() > counters_.high_water) counters_.high_water = size();
        return true;
    }

    // Moves waiting frames, oldest first, into the port's empty mailboxes. The port provides
    // `int empty_mailbox()` (an empty mailbox's index, or -1 when all are busy) and
    // `void load(unsigned mailbox, const CanTxEntry&)` (write it and request transmission).
    // Returns the number of frames loaded.
    template <typename Port> std::size_t drain(Port& port) {
        std::size_t n = 0;
        while (size() > 0) {
            const int mb = port.empty_mailbox();
            if (mb < 0) break;
            port.load(static_cast<unsigned>(mb), ring_[tail_ % N]);
            ++tail_;
            ++n;
        }
        counters_.loaded += static_cast<std::uint32_t>(n);
        return n;
    }

    std::uint32_t size() const { return static_cast<std::uint32_t>(head_ - tail_); }
    const CanTxQueueCounters& counters() const { return counters_; }

private:
    CanTxEntry ring_[N] = {};
    std::uint32_t head_ = 0;  // next slot to write (free-running; N divides 2^32)
    std::uint32_t tail_ = 0;  // oldest waiting frame
    CanTxQueueCounters counters_{};
};

}  // namespace hal
