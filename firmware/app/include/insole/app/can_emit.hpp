// The board's CAN output, shared by the heel image (bxCAN), the QEMU replay (a semihosted
// candump sink) and the host reference (a candump file): navigator output -> protocol frames
// (firmware/protocol, insole.dbc) -> a hal::CanBus. Pose at 50 Hz, a step frame per step,
// health, the board's loop health and the heartbeat at 1 Hz. No heap, no exceptions.
#pragma once

#include "hal/can.hpp"
#include "insole/nav/types.hpp"
#include "insole/protocol/board_link.hpp"
#include "insole/protocol/streamer.hpp"

#include <cstdint>

namespace insole::app {

// Counters of the board's frame loop, reported in INSOLE_BOARD_HEALTH.
struct LoopHealth {
    std::uint32_t frames = 0;
    std::uint32_t overruns = 0;       // frame ticks missed because a frame took too long
    std::uint32_t fusion_empty = 0;   // no IMU delivered a usable sample
    std::uint32_t nav_dropped = 0;    // the navigator refused the fused sample
    std::uint32_t max_frame_us = 0;   // longest frame since boot
    std::uint32_t spi_errors = 0;
};

inline hal::CanFrame to_hal(const protocol::can::Frame& f, std::int64_t t_us) {
    hal::CanFrame h;
    h.id = f.id;
    h.extended = f.extended;
    h.rtr = f.rtr;
    h.dlc = f.dlc;
    for (int i = 0; i < 8; ++i) h.data[i] = f.data[i];
    h.timestamp_us = static_cast<std::uint64_t>(t_us < 0 ? 0 : t_us);
    return h;
}

inline protocol::can::Frame from_hal(const hal::CanFrame& h) {
    protocol::can::Frame f;
    f.id = h.id;
    f.extended = h.extended;
    f.rtr = h.rtr;
    f.dlc = h.dlc;
    for (int i = 0; i < 8; ++i) f.data[i] = h.data[i];
    return f;
}

class CanEmitter {
public:
    explicit CanEmitter(hal::CanBus& bus) : bus_(bus) {}

    // One navigator output: the frames due now, sent in protocol order (pose, step, health,
    // board health, heartbeat). A frame the bus refuses is counted, never retried or blocked on.
    template <typename S>
    std::size_t emit(const nav::NavOutput<S>& o, const nav::HealthCounters& hc, std::uint8_t imu_alive,
                     std::uint8_t imu_fault, const LoopHealth& loop) {
        namespace can = protocol::can;
        can::Frame frames[can::Streamer::kMaxFramesPerOutput];
        const std::size_t n = streamer_.on_output(o, can::health_values(hc, imu_alive, imu_fault), frames,
                                                  can::Streamer::kMaxFramesPerOutput);
        std::size_t sent = 0;
        for (std::size_t i = 0; i < n; ++i) {
            sent += send(frames[i], o.t_us);
            if (frames[i].id == can::node_id(can::kIdHealth, streamer_.node())) {
                can::Frame bh = can::encode_board_health(board_values(loop));
                bh.id = can::node_id(bh.id, streamer_.node());
                sent += send(bh, o.t_us);
            }
        }
        return sent;
    }

    // Host commands waiting on the bus: stream mask applied and acknowledged in the heartbeat.
    // Returns the last accepted command (Nop when none) for the caller to carry out.
    protocol::can::CommandValues poll_commands() {
        protocol::can::CommandValues last;
        hal::CanFrame h;
        for (int i = 0; i < 4 && bus_.receive(h) == hal::Status::Ok; ++i) {
            protocol::can::CommandValues c;
            if (streamer_.on_frame(from_hal(h), c)) last = c;
        }
        return last;
    }

    // The board's identity and CAN node id (from its config sector, or set over the serial link).
    void set_identity(const protocol::link::BoardIdentity& b, protocol::link::ConfigSource source) {
        streamer_.set_identity(b.wearer.id, static_cast<std::uint8_t>(b.wearer.foot), static_cast<std::uint8_t>(source),
                               b.can_node);
    }

    std::uint32_t sent() const { return sent_; }
    std::uint32_t dropped() const { return failed_ + streamer_.dropped(); }

private:
    protocol::can::BoardHealthValues board_values(const LoopHealth& l) const {
        protocol::can::BoardHealthValues v;
        v.overruns = l.overruns;
        v.max_frame_us = l.max_frame_us;
        v.fusion_empty = l.fusion_empty;
        v.nav_dropped = l.nav_dropped;
        v.can_tx_dropped = dropped();
        v.spi_errors = l.spi_errors;
        return v;
    }
    std::size_t send(const protocol::can::Frame& f, std::int64_t t_us) {
        if (bus_.send(to_hal(f, t_us)) == hal::Status::Ok) {
            ++sent_;
            return 1;
        }
        ++failed_;
        return 0;
    }

    hal::CanBus& bus_;
    protocol::can::Streamer streamer_{};
    std::uint32_t sent_ = 0;
    std::uint32_t failed_ = 0;
};

}  // namespace insole::app
