// Board side of the serial link: a transmit queue of framed records drained by the UART driver,
// the stream selection applied from host commands, and the counters the health record reports.
// A record that does not fit in the queue (the link is slower than the data) is dropped whole and
// counted (HealthRecord::link_dropped); the sequence number still advances, so the host sees the
// gap too. Every command gets an Ack: Ok, or a NAK saying why it was rejected.
// Freestanding: no heap, no exceptions.
#pragma once

#include "insole/nav/types.hpp"
#include "insole/protocol/identity.hpp"
#include "insole/protocol/serial_link.hpp"

#include <cstddef>
#include <cstdint>

namespace insole::protocol::link {

struct BoardLinkCounters {
    std::uint32_t records_queued = 0;
    std::uint32_t raw_queued = 0;
    std::uint32_t dropped = 0;       // records that did not fit in the queue
    std::uint32_t commands_ok = 0;
    std::uint32_t commands_bad = 0;  // NAKed
};

// What the board keeps in its config sector and stamps on its outputs.
struct BoardIdentity {
    WearerIdentity wearer{};
    std::uint8_t can_node = 0;  // 0..kMaxCanNode
};

// Checks a SetIdentity command field by field (wearer_id, foot, name, can_node); on Ok `out`
// holds the identity it sets.
IdentityStatus check_identity(const SetIdentityRecord& r, BoardIdentity& out);
// The identity as the records carry it.
IdentityRecord identity_record(const BoardIdentity& b, ConfigSource source, std::uint16_t command_seq,
                               IdentityStatus status);
SetIdentityRecord set_identity_record(const BoardIdentity& b);

// Where the board keeps a new identity (firmware/app config_store.hpp over a hal::FlashSector).
class IdentityStore {
public:
    virtual bool save(const BoardIdentity& b) = 0;  // false: not kept (the board says so)

protected:
    ~IdentityStore() = default;
};

class BoardLink {
public:
    static constexpr std::size_t kQueueBytes = 4096;

    explicit BoardLink(StreamMode initial = StreamMode::Off) : mode_(initial) {}

    // One byte from the host. Returns true when it completed a command (good or bad).
    bool on_rx(std::uint8_t byte);

    // Queue records; each is sent only when the mode selects it (false: not selected or dropped).
    bool send_raw(const RawRecord& r);
    bool send_pose(const PoseRecord& r);
    bool send_step(const StepRecord& r);
    bool send_health(HealthRecord h);  // the link counters and mode are filled in here
    bool send_loop(const LoopRecord& r);  // sent whenever the stream is on, like health
    bool send_pose_floor(const PoseFloorRecord& r);
    // The identity in force, unsolicited (command_seq 0xFFFF); sent whenever the stream is on.
    bool send_identity();

    // Identity: what the board loaded at boot (and from where), and where a new one is kept.
    void set_identity(const BoardIdentity& b, ConfigSource source) {
        identity_ = b;
        source_ = source;
        ++identity_generation_;
    }
    void set_store(IdentityStore* store) { store_ = store; }
    const BoardIdentity& identity() const { return identity_; }
    ConfigSource config_source() const { return source_; }
    // +1 each time the identity changes (the CAN side picks the new node id and identity up).
    std::uint32_t identity_generation() const { return identity_generation_; }
    // A lone delimiter: lets a receiver that joined mid-record resync before the next record.
    bool send_delimiter() { return push(nullptr, 0, true); }

    bool wants_raw() const { return mode_ == StreamMode::Raw || mode_ == StreamMode::Both; }
    bool wants_pose() const { return mode_ == StreamMode::Pose || mode_ == StreamMode::Both; }
    StreamMode mode() const { return mode_; }
    std::uint32_t commands_seen() const { return counters_.commands_ok + counters_.commands_bad; }
    const BoardLinkCounters& counters() const { return counters_; }

    // Transmit side: bytes waiting, and take one.
    std::size_t pending() const { return count_; }
    std::uint8_t pop() {
        const std::uint8_t b = q_[head_];
        head_ = (head_ + 1) % kQueueBytes;
        --count_;
        return b;
    }

private:
    template <typename R> bool send(RecordType t, const R& r) {
        std::uint8_t buf[kMaxEncoded];
        const std::size_t n = frame(t, seq_++, r, buf, sizeof(buf));
        const bool ok = push(buf, n, false);
        if (ok) ++counters_.records_queued;
        return ok;
    }
    bool push(const std::uint8_t* p, std::size_t n, bool delimiter);
    void ack(std::uint16_t seq, AckStatus status);
    void on_set_identity(std::uint16_t seq, const SetIdentityRecord& r);

    std::uint8_t q_[kQueueBytes] = {};
    std::size_t head_ = 0, count_ = 0;
    std::uint16_t seq_ = 0;
    StreamMode mode_;
    Decoder rx_{false};
    BoardLinkCounters counters_{};
    BoardIdentity identity_{};
    ConfigSource source_ = ConfigSource::Defaults;
    IdentityStore* store_ = nullptr;
    std::uint32_t identity_generation_ = 0;
};

// Navigator output -> link records (t_us: the low 32 bits of the sample clock).
template <typename S> PoseRecord pose_record(const nav::NavOutput<S>& o) {
    PoseRecord p;
    p.t_us = static_cast<std::uint32_t>(o.t_us);
    for (int i = 0; i < 3; ++i) {
        p.pos[i] = static_cast<float>(o.pos[i]);
        p.vel[i] = static_cast<float>(o.vel[i]);
        p.euler[i] = static_cast<float>(o.euler[i]);
    }
    p.steps = o.step_count;
    p.flags = static_cast<std::uint8_t>((o.stance ? kPoseStance : 0) |
                                        (o.mode == nav::NavMode::Navigating ? kPoseNavigating : 0) |
                                        (o.qsf ? kPoseQsf : 0));
    return p;
}
// With the height aid's floor estimate (PoseFloor record).
template <typename S> PoseFloorRecord pose_floor_record(const nav::NavOutput<S>& o) {
    PoseFloorRecord p;
    p.pose = pose_record(o);
    p.floor = o.floor;
    p.floor_confidence = floor_confidence_code(static_cast<float>(o.floor_confidence));
    return p;
}
template <typename S> StepRecord step_record(const nav::NavOutput<S>& o) {
    StepRecord r;
    r.t_us = static_cast<std::uint32_t>(o.t_us);
    r.index = o.step.index;
    for (int i = 0; i < 3; ++i) r.dp[i] = static_cast<float>(o.step.dp[i]);
    r.dyaw = static_cast<float>(o.step.dyaw);
    return r;
}

}  // namespace insole::protocol::link
