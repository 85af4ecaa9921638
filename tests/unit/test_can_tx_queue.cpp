// hal::CanTxQueue, the software transmit queue of the bxCAN driver, against a fake controller
// with three mailboxes that, like bxCAN with TXFP, sends its mailboxes in request order: a burst
// leaves whole and in order as mailboxes free, a full queue refuses (and counts) the newest
// frames, no frame is sent twice; and the board's real worst burst per pose epoch (CanEmitter)
// fits the driver's depth.
#include "hal/can_tx_queue.hpp"
#include "hal/stm32f4/bxcan.hpp"  // kTxQueueDepth only (the driver itself is cross-build only)
#include "insole/app/can_emit.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <cstdio>
#include <map>
#include <random>
#include <set>
#include <vector>

namespace {

constexpr std::size_t kDepth = hal::stm32f4::BxCan1::kTxQueueDepth;
using Queue = hal::CanTxQueue<kDepth>;

// Three mailboxes; complete_one() puts the oldest requested one on the "bus".
struct FakeMailboxes {
    struct Box {
        bool busy = false;
        std::uint32_t order = 0;
        hal::CanTxEntry e;
    };
    Box box[3];
    std::uint32_t requests = 0;
    std::vector<hal::CanTxEntry> bus;

    int empty_mailbox() const {
        for (int i = 0; i < 3; ++i)
            if (!box[i].busy) return i;
        return -1;
    }
    void load(unsigned mb, const hal::CanTxEntry& e) {
        ASSERT_LT(mb, 3u);
        ASSERT_FALSE(box[mb].busy) << "mailbox " << mb << " loaded while busy";
        box[mb] = Box{true, requests++, e};
    }
    bool complete_one() {
        int oldest = -1;
        for (int i = 0; i < 3; ++i)
            if (box[i].busy && (oldest < 0 || box[i].order < box[oldest].order)) oldest = i;
        if (oldest < 0) return false;
        bus.push_back(box[oldest].e);
        box[oldest].busy = false;
        return true;
    }
    int busy() const { return box[0].busy + box[1].busy + box[2].busy; }
};

// Frame `seq` of id `id`: the sequence number in data[0..1] identifies it on the bus.
hal::CanFrame frame(std::uint32_t id, std::uint16_t seq) {
    hal::CanFrame f;
    f.id = id;
    f.dlc = 8;
    f.data[0] = static_cast<std::uint8_t>(seq & 0xFF);
    f.data[1] = static_cast<std::uint8_t>(seq >> 8);
    for (int i = 2; i < 8; ++i) f.data[i] = static_cast<std::uint8_t>(id + static_cast<std::uint32_t>(i));
    return f;
}
std::uint16_t seq_of(const hal::CanTxEntry& e) {
    return static_cast<std::uint16_t>(e.data[0] | (e.data[1] << 8));
}

// The driver's send(): push, then load what mailboxes are empty.
bool send(Queue& q, FakeMailboxes& mb, const hal::CanFrame& f) {
    const bool ok = q.push(f);
    q.drain(mb);
    return ok;
}

TEST(CanTxQueue, BurstLeavesWholeAndInOrderAsMailboxesFree) {
    Queue q;
    FakeMailboxes mb;
    const std::size_t n = 3 + kDepth;  // the most that can be in flight at once
    for (std::size_t i = 0; i < n; ++i)
        ASSERT_TRUE(send(q, mb, frame(0x181u + static_cast<std::uint32_t>(i % 5), static_cast<std::uint16_t>(i))));
    EXPECT_EQ(mb.busy(), 3);
    EXPECT_EQ(q.size(), kDepth);
    EXPECT_EQ(q.counters().high_water, kDepth);
    // The transmit-complete interrupt: one mailbox empties, the queue refills it.
    while (mb.complete_one()) q.drain(mb);
    ASSERT_EQ(mb.bus.size(), n);
    for (std::size_t i = 0; i < n; ++i) {
        EXPECT_EQ(seq_of(mb.bus[i]), i) << "bus position " << i;
        EXPECT_EQ(mb.bus[i].id, 0x181u + i % 5);
        EXPECT_EQ(mb.bus[i].dlc, 8);
        EXPECT_EQ(mb.bus[i].data[7], static_cast<std::uint8_t>(mb.bus[i].id + 7));
    }
    EXPECT_EQ(q.size(), 0u);
    EXPECT_EQ(q.counters().queued, n);
    EXPECT_EQ(q.counters().loaded, n);
    EXPECT_EQ(q.counters().dropped, 0u);
}

TEST(CanTxQueue, FullQueueRefusesAndCountsTheNewestFrames) {
    Queue q;
    FakeMailboxes mb;  // nothing completes: a bus without an acknowledging node
    const std::size_t extra = 5;
    std::vector<bool> accepted;
    for (std::size_t i = 0; i < 3 + kDepth + extra; ++i) accepted.push_back(send(q, mb, frame(0x181, static_cast<std::uint16_t>(i))));
    for (std::size_t i = 0; i < accepted.size(); ++i) EXPECT_EQ(accepted[i], i < 3 + kDepth) << "frame " << i;
    EXPECT_EQ(q.counters().dropped, extra);
    EXPECT_EQ(q.counters().queued, 3 + kDepth);
    // The bus comes back: exactly the accepted frames leave, in order, each once.
    while (mb.complete_one()) q.drain(mb);
    ASSERT_EQ(mb.bus.size(), 3 + kDepth);
    for (std::size_t i = 0; i < mb.bus.size(); ++i) EXPECT_EQ(seq_of(mb.bus[i]), i);
    // And the queue takes frames again.
    EXPECT_TRUE(send(q, mb, frame(0x181, 999)));
    EXPECT_EQ(q.counters().dropped, extra);
}

TEST(CanTxQueue, InterleavedSendsAndCompletionsKeepOrderPerIdAndSendEachFrameOnce) {
    Queue q;
    FakeMailboxes mb;
    std::mt19937 rng(7);
    std::vector<std::uint16_t> accepted;
    std::uint16_t seq = 0;
    for (int step = 0; step < 20000; ++step) {
        if (rng() % 2 == 0) {
            const std::uint32_t id = 0x181u + rng() % 7;
            if (send(q, mb, frame(id, seq))) accepted.push_back(seq);
            ++seq;
        } else if (mb.complete_one()) {
            q.drain(mb);
        }
    }
    while (mb.complete_one()) q.drain(mb);
    ASSERT_EQ(mb.bus.size(), accepted.size());
    std::set<std::uint16_t> seen;
    std::map<std::uint32_t, int> last_per_id;
    for (std::size_t i = 0; i < mb.bus.size(); ++i) {
        const std::uint16_t s = seq_of(mb.bus[i]);
        EXPECT_TRUE(seen.insert(s).second) << "frame " << s << " sent twice";
        EXPECT_EQ(s, accepted[i]) << "bus position " << i;
        auto it = last_per_id.find(mb.bus[i].id);
        if (it != last_per_id.end()) {
            EXPECT_GT(s, it->second) << "id 0x" << std::hex << mb.bus[i].id;
        }
        last_per_id[mb.bus[i].id] = s;
    }
    EXPECT_EQ(q.counters().queued, accepted.size());
    EXPECT_EQ(q.counters().loaded, accepted.size());
    EXPECT_EQ(q.counters().queued + q.counters().dropped, seq);
}

// The board's CanEmitter over a queue-backed bus: the largest burst one navigator output sends
// (a pose epoch with its floor frame, a step and the 1 Hz group) fits 3 mailboxes + the queue,
// and with the bus draining between frames nothing is dropped.
class QueuedBus final : public hal::CanBus {
public:
    hal::Status send(const hal::CanFrame& f) override {
        ++burst;
        const bool ok = q.push(f);
        q.drain(mb);
        return ok ? hal::Status::Ok : hal::Status::WouldBlock;
    }
    hal::Status receive(hal::CanFrame&) override { return hal::Status::WouldBlock; }
    hal::Status set_filters(const hal::CanFilter*, std::size_t) override { return hal::Status::Ok; }
    Queue q;
    FakeMailboxes mb;
    std::size_t burst = 0;
};

TEST(CanTxQueue, BoardWorstBurstPerEpochFitsTheQueue) {
    QueuedBus bus;
    insole::app::CanEmitter emit(bus);
    insole::nav::NavOutput<float> o;
    o.mode = insole::nav::NavMode::Navigating;
    insole::nav::HealthCounters hc;
    insole::app::LoopHealth loop;
    std::size_t worst = 0, bursts_of_worst = 0;
    // 400 Hz for 3 s; every output a step and a new floor (worse than walking: it makes every
    // pose epoch carry its floor frame and a step). A 1 Mbit/s bus sends about 18 frames
    // of 8 bytes (at most 135 bits with stuffing) in one 2.5 ms frame period.
    for (int k = 0; k < 1200; ++k) {
        o.t_us = 2500LL * k;
        o.step_event = true;
        o.floor = static_cast<std::int16_t>(k % 2);
        bus.burst = 0;
        emit.emit(o, hc, 0xFF, 0, loop);
        if (bus.burst > worst) {
            worst = bus.burst;
            bursts_of_worst = 0;
        }
        if (bus.burst == worst) ++bursts_of_worst;
        for (int f = 0; f < 18 && bus.mb.complete_one(); ++f) bus.q.drain(bus.mb);
    }
    std::printf("worst burst per output: %zu frames (%zu times in 3 s); queue high water %u of %zu; dropped %u\n",
                worst, bursts_of_worst, bus.q.counters().high_water, kDepth, emit.dropped());
    EXPECT_EQ(worst, 9u);  // 3 pose + floor + step + health + board health + heartbeat + identity
    EXPECT_EQ(bursts_of_worst, 3u);  // once a second
    EXPECT_LE(worst, 3 + kDepth);
    EXPECT_EQ(bus.q.counters().high_water, worst - 3);
    EXPECT_EQ(emit.dropped(), 0u);
    EXPECT_EQ(bus.q.counters().dropped, 0u);
}

}  // namespace
