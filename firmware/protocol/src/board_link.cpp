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

bool BoardLink::on_rx(std::uint8_t byte) {
    const Decoder::Event e = rx_.feed(byte);
    switch (e) {
        case Decoder::Event::None: return false;
        case Decoder::Event::Record: {
            const DecodedRecord& r = rx_.record();
            CommandRecord c;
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
