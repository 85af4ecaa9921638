// Board-side CAN output schedule: turns navigator outputs into frames (pose at 50 Hz, a step
// frame per step event, health and heartbeat at 1 Hz) and applies host commands.
// Pure: no heap, no exceptions; the caller owns the frame buffer and the bus.
#pragma once

#include "insole/nav/state_layout.hpp"
#include "insole/nav/types.hpp"
#include "insole/protocol/can.hpp"

#include <cmath>
#include <cstddef>
#include <cstdint>

namespace insole::protocol::can {

template <typename S> PoseValues pose_values(const nav::NavOutput<S>& o) {
    PoseValues v;
    for (int i = 0; i < 3; ++i) {
        v.pos_ned_m[i] = static_cast<double>(o.pos[i]);
        v.vel_ned_mps[i] = static_cast<double>(o.vel[i]);
    }
    v.roll_rad = static_cast<double>(o.euler[0]);
    v.pitch_rad = static_cast<double>(o.euler[1]);
    v.yaw_rad = static_cast<double>(o.euler[2]);
    const double var_h = static_cast<double>(o.p_diag[nav::State::pos.idx]) +
                         static_cast<double>(o.p_diag[nav::State::pos.idx + 1]);
    v.pos_sigma_h_m = var_h > 0.0 ? std::sqrt(var_h) : (var_h == 0.0 ? 0.0 : var_h);  // NaN/negative -> "unknown"
    v.valid = o.mode == nav::NavMode::Navigating;
    v.stance = o.stance;
    v.qsf = o.qsf;
    return v;
}

template <typename S> StepValues step_values(const nav::StepEvent<S>& e) {
    StepValues v;
    v.index = e.index;
    for (int i = 0; i < 3; ++i) v.dp_ned_m[i] = static_cast<double>(e.dp[i]);
    v.dyaw_rad = static_cast<double>(e.dyaw);
    return v;
}

inline HealthValues health_values(const nav::HealthCounters& c, std::uint8_t imu_alive, std::uint8_t imu_fault) {
    HealthValues v;
    v.imu_alive = imu_alive;
    v.imu_fault = imu_fault;
    v.rejected_updates = c.updates_rejected_negative_variance;
    v.variance_clamps = c.variance_clamped_floor + c.variance_clamped_ceiling;
    v.nonfinite_dropped = c.nonfinite_inputs_dropped;
    v.time_gaps = c.time_gaps;
    v.time_reversals = c.time_reversals;
    v.reorthonormalizations = c.reorthonormalizations;
    return v;
}

class Streamer {
public:
    // 3 pose + floor + step + health + heartbeat + identity
    static constexpr std::size_t kMaxFramesPerOutput = 8;
    static constexpr std::int64_t kPosePeriodUs = 20000;     // 50 Hz
    static constexpr std::int64_t kSlowPeriodUs = 1000000;   // heartbeat and health, 1 Hz

    explicit Streamer(std::uint8_t stream_mask = stream::kDefault) : mask_(stream_mask) {}

    // Frames due for this output, written to out[0..n); cap below kMaxFramesPerOutput may drop
    // frames (the count of dropped ones is kept). Order: pose, floor (when it changed, and at
    // 1 Hz), step, health, heartbeat, identity (1 Hz). Every id carries the node id.
    template <typename S>
    std::size_t on_output(const nav::NavOutput<S>& o, const HealthValues& health, Frame* out, std::size_t cap) {
        std::size_t n = 0;
        auto push = [&](Frame f) {
            f.id = node_id(f.id, node_);
            if (n < cap) out[n++] = f;
            else ++dropped_;
        };
        const bool slow = due(o.t_us, next_slow_us_, kSlowPeriodUs);
        floor_refresh_ = floor_refresh_ || slow;
        if (due(o.t_us, next_pose_us_, kPosePeriodUs) && (mask_ & stream::kPose)) {
            Frame p[3];
            const std::uint8_t seq = pose_seq_++;
            encode_pose(pose_values(o), seq, p);
            for (const auto& f : p) push(f);
            // The floor only changes at a stance: a frame when it (or its confidence) changed,
            // and one a second so that a receiver that joined late learns it.
            const std::uint8_t conf = floor_confidence_raw(static_cast<double>(o.floor_confidence));
            if (floor_refresh_ || o.floor != last_floor_ || conf != last_conf_ || o.vertical_motion != last_vmotion_) {
                FloorValues fv;
                fv.floor = o.floor;
                fv.floor_confidence = static_cast<double>(o.floor_confidence);
                fv.vertical_motion = o.vertical_motion;
                push(encode_floor(fv, seq));
                last_floor_ = o.floor;
                last_conf_ = conf;
                last_vmotion_ = o.vertical_motion;
                floor_refresh_ = false;
            }
        }
        if (o.step_event && (mask_ & stream::kStep)) push(encode_step(step_values(o.step)));
        if (slow) {
            if (mask_ & stream::kHealth) push(encode_health(health));
            HeartbeatValues hb;
            hb.mode = static_cast<std::uint8_t>(o.mode);
            hb.stream_mask = mask_;
            hb.cmd_ack = cmd_ack_;
            hb.step_count = o.step_count;
            hb.distance_m = static_cast<double>(o.distance);
            push(encode_heartbeat(hb, hb_seq_++));
            push(encode_identity(identity_));
        }
        return n;
    }

    // The board's identity (INSOLE_IDENTITY at 1 Hz) and node id (bits 8..10 of every id).
    void set_identity(std::uint16_t wearer_id, std::uint8_t foot, std::uint8_t config_source, std::uint8_t node) {
        node_ = node > kMaxNode ? 0 : node;
        identity_.wearer_id = wearer_id;
        identity_.foot = foot;
        identity_.config_source = config_source;
        identity_.node = node_;
    }
    std::uint8_t node() const { return node_; }

    // A frame from the bus: true (and `cmd` filled) when it was an accepted command. The stream
    // mask is applied here; reset/zero are the caller's to carry out.
    bool on_frame(const Frame& f, CommandValues& cmd) {
        if (!decode_command(f, cmd, node_)) return false;
        if (cmd.command == Command::SetStreamMode) mask_ = cmd.stream_mask;
        cmd_ack_ = cmd.sequence;
        return true;
    }

    std::uint8_t stream_mask() const { return mask_; }
    std::uint32_t dropped() const { return dropped_; }

private:
    // Fixed-rate schedule on the output clock; after a gap it restarts from the current time.
    static bool due(std::int64_t t_us, std::int64_t& next_us, std::int64_t period_us) {
        if (started_flag(next_us) && t_us < next_us) return false;
        next_us = (started_flag(next_us) && t_us - next_us < period_us) ? next_us + period_us : t_us + period_us;
        return true;
    }
    static bool started_flag(std::int64_t next_us) { return next_us != kNotStarted; }
    static constexpr std::int64_t kNotStarted = INT64_MIN;

    std::uint8_t mask_;
    std::uint8_t pose_seq_ = 0;
    std::uint8_t hb_seq_ = 0;
    std::uint8_t cmd_ack_ = 0;
    std::int64_t next_pose_us_ = kNotStarted;
    std::int64_t next_slow_us_ = kNotStarted;
    std::uint32_t dropped_ = 0;
    std::uint8_t node_ = 0;
    IdentityValues identity_{};
    std::int16_t last_floor_ = 0;
    std::uint8_t last_conf_ = 0;
    bool last_vmotion_ = false;
    bool floor_refresh_ = true;
};

}  // namespace insole::protocol::can
