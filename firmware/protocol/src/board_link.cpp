#include "insole/protocol/board_link.hpp"

namespace insole::protocol::link {

bool BoardLink::push(const std::uint8_t* p, std::size_t n, bool delimiter) {
    if (delimiter) {
        static const std::uint8_t zero = 0;
        p = &zero;
        n = 1;
    }
    if (n == 0 || kQueueBytes - count_ < n) {
        ++counters_.dropped;
        return false;
    }
    for (std::size_t i = 0; i < n; ++i) q_[(head_ + count_ + i) % kQueueBytes] = p[i];
    count_ += n;
    return true;
}

void BoardLink::ack(std::uint16_t seq, AckStatus status) {
    if (status == AckStatus::Ok) ++counters_.commands_ok;
    else ++counters_.commands_bad;
    AckRecord a;
    a.command_seq = seq;
    a.status = status;
    a.mode = mode_;
    push(nullptr, 0, true);  // a delimiter first: a host that just connected is in step for the ack
    send(RecordType::Ack, a);
}

IdentityStatus check_identity(const SetIdentityRecord& r, BoardIdentity& out) {
    BoardIdentity b;
    if (!foot_from_code(r.foot, b.wearer.foot)) return IdentityStatus::BadFoot;
    if (r.name_length > WearerIdentity::kMaxNameBytes) return IdentityStatus::BadName;
    for (std::size_t i = r.name_length; i < sizeof(r.name); ++i)
        if (r.name[i] != '\0') return IdentityStatus::BadName;  // bytes past the length: not a name we sent
    if (set_name(b.wearer, r.name, r.name_length) != NameError::Ok) return IdentityStatus::BadName;
    if (r.can_node > kMaxCanNode) return IdentityStatus::BadCanNode;
    if (r.wearer_id == 0 && (r.name_length != 0 || r.foot != 0)) return IdentityStatus::BadWearerId;
    b.wearer.id = r.wearer_id;
    b.can_node = r.can_node;
    out = b;
    return IdentityStatus::Ok;
}

SetIdentityRecord set_identity_record(const BoardIdentity& b) {
    SetIdentityRecord r;
    r.wearer_id = b.wearer.id;
    r.foot = static_cast<std::uint8_t>(b.wearer.foot);
    r.can_node = b.can_node;
    r.name_length = static_cast<std::uint8_t>(b.wearer.name_length());
    for (std::size_t i = 0; i < sizeof(r.name); ++i) r.name[i] = b.wearer.name[i];
    return r;
}

IdentityRecord identity_record(const BoardIdentity& b, ConfigSource source, std::uint16_t command_seq,
                               IdentityStatus status) {
    IdentityRecord r;
    r.command_seq = command_seq;
    r.status = status;
    r.source = source;
    r.fields = set_identity_record(b);
    return r;
}

void BoardLink::on_set_identity(std::uint16_t seq, const SetIdentityRecord& r) {
    BoardIdentity b;
    IdentityStatus st = check_identity(r, b);
    if (st == IdentityStatus::Ok) {
        const bool kept = store_ != nullptr && store_->save(b);
        set_identity(b, kept ? ConfigSource::Flash : ConfigSource::Unsaved);
        if (!kept) st = IdentityStatus::FlashFailed;
    }
    if (st == IdentityStatus::Ok) ++counters_.commands_ok;
    else ++counters_.commands_bad;
    push(nullptr, 0, true);
    send(RecordType::Identity, identity_record(identity_, source_, seq, st));
}

bool BoardLink::on_rx(std::uint8_t byte) {
    const Decoder::Event e = rx_.feed(byte);
    switch (e) {
        case Decoder::Event::None: return false;
        case Decoder::Event::Record: {
            const DecodedRecord& r = rx_.record();
            CommandRecord c;
            SetIdentityRecord si;
            if (r.type == static_cast<std::uint8_t>(RecordType::SetIdentity) && decode(r.payload, r.size, si)) {
                on_set_identity(r.seq, si);
                return true;
            }
            if (r.type != static_cast<std::uint8_t>(RecordType::Command) || !decode(r.payload, r.size, c)) {
                ack(r.seq, AckStatus::Malformed);  // a good record, but not a command
                return true;
            }
            if (static_cast<std::uint8_t>(c.mode) > static_cast<std::uint8_t>(StreamMode::Both)) {
                ack(r.seq, AckStatus::UnknownCommand);
                return true;
            }
            mode_ = c.mode;
            ack(r.seq, AckStatus::Ok);
            send_identity();  // a host that just started the stream learns whose it is first
            return true;
        }
        case Decoder::Event::CrcError: ack(0xFFFF, AckStatus::BadCrc); return true;
        case Decoder::Event::UnknownType: ack(rx_.record().seq, AckStatus::Malformed); return true;
        case Decoder::Event::CobsError:
        case Decoder::Event::ShortRecord:
        case Decoder::Event::BadLength:
        case Decoder::Event::Oversize: ack(0xFFFF, AckStatus::Malformed); return true;
    }
    return false;
}

bool BoardLink::send_raw(const RawRecord& r) {
    if (!wants_raw()) return false;
    const bool ok = send(RecordType::Raw, r);
    if (ok) ++counters_.raw_queued;
    return ok;
}
bool BoardLink::send_pose(const PoseRecord& r) { return wants_pose() && send(RecordType::Pose, r); }
bool BoardLink::send_step(const StepRecord& r) { return wants_pose() && send(RecordType::Step, r); }
bool BoardLink::send_loop(const LoopRecord& r) { return mode_ != StreamMode::Off && send(RecordType::Loop, r); }
bool BoardLink::send_pose_floor(const PoseFloorRecord& r) { return wants_pose() && send(RecordType::PoseFloor, r); }
bool BoardLink::send_identity() {
    return mode_ != StreamMode::Off &&
           send(RecordType::Identity, identity_record(identity_, source_, 0xFFFF, IdentityStatus::Ok));
}
bool BoardLink::send_health(HealthRecord h) {
    if (mode_ == StreamMode::Off) return false;
    h.raw_sent = counters_.raw_queued;
    h.link_dropped = counters_.dropped;
    h.commands_ok = counters_.commands_ok;
    h.commands_bad = counters_.commands_bad;
    h.mode = static_cast<std::uint8_t>(mode_);
    return send(RecordType::Health, h);
}

}  // namespace insole::protocol::link
