#include "insole/protocol/serial_link.hpp"

#include <cstring>

namespace insole::protocol::link {
namespace {

class Writer {
public:
    explicit Writer(std::uint8_t* p) : p_(p) {}
    void u8(std::uint8_t v) { *p_++ = v; }
    void u16(std::uint16_t v) {
        u8(static_cast<std::uint8_t>(v));
        u8(static_cast<std::uint8_t>(v >> 8));
    }
    void i16(std::int16_t v) { u16(static_cast<std::uint16_t>(v)); }
    void u32(std::uint32_t v) {
        u16(static_cast<std::uint16_t>(v));
        u16(static_cast<std::uint16_t>(v >> 16));
    }
    void f32(float f) {
        std::uint32_t u;
        std::memcpy(&u, &f, 4);
        u32(u);
    }

private:
    std::uint8_t* p_;
};

class Reader {
public:
    explicit Reader(const std::uint8_t* p) : p_(p) {}
    std::uint8_t u8() { return *p_++; }
    std::uint16_t u16() {
        const std::uint16_t lo = u8();
        return static_cast<std::uint16_t>(lo | (static_cast<std::uint16_t>(u8()) << 8));
    }
    std::int16_t i16() { return static_cast<std::int16_t>(u16()); }
    std::uint32_t u32() {
        const std::uint32_t lo = u16();
        return lo | (static_cast<std::uint32_t>(u16()) << 16);
    }
    float f32() {
        const std::uint32_t u = u32();
        float f;
        std::memcpy(&f, &u, 4);
        return f;
    }

private:
    const std::uint8_t* p_;
};

}  // namespace

std::size_t payload_size(std::uint8_t type) {
    switch (static_cast<RecordType>(type)) {
        case RecordType::Raw: return kRawPayload;
        case RecordType::Pose: return kPosePayload;
        case RecordType::Step: return kStepPayload;
        case RecordType::Health: return kHealthPayload;
        case RecordType::Ack: return kAckPayload;
        case RecordType::Loop: return kLoopPayload;
        case RecordType::Identity: return kIdentityPayload;
        case RecordType::PoseFloor: return kPoseFloorPayload;
        case RecordType::Command: return kCommandPayload;
        case RecordType::SetIdentity: return kSetIdentityPayload;
    }
    return 0;
}

std::uint16_t crc16(const std::uint8_t* data, std::size_t n, std::uint16_t crc) {
    for (std::size_t i = 0; i < n; ++i) {
        unsigned c = crc ^ (static_cast<unsigned>(data[i]) << 8u);
        for (int b = 0; b < 8; ++b) c = (c & 0x8000u) ? ((c << 1u) ^ 0x1021u) : (c << 1u);
        crc = static_cast<std::uint16_t>(c);
    }
    return crc;
}

std::size_t cobs_encode(const std::uint8_t* in, std::size_t n, std::uint8_t* out, std::size_t cap) {
    if (cap < n + n / 254 + 1) return 0;
    std::size_t code_at = 0, o = 1;
    std::uint8_t code = 1;
    for (std::size_t i = 0; i < n; ++i) {
        if (in[i] == 0) {
            out[code_at] = code;
            code_at = o++;
            code = 1;
        } else {
            out[o++] = in[i];
            if (++code == 0xFF) {
                out[code_at] = code;
                code_at = o++;
                code = 1;
            }
        }
    }
    out[code_at] = code;
    return o;
}

long cobs_decode(const std::uint8_t* in, std::size_t n, std::uint8_t* out, std::size_t cap) {
    std::size_t i = 0, o = 0;
    while (i < n) {
        const std::uint8_t code = in[i++];
        if (code == 0) return -1;
        if (i + code - 1u > n) return -1;  // the block claims more bytes than there are
        for (std::uint8_t k = 1; k < code; ++k) {
            if (in[i] == 0 || o >= cap) return -1;
            out[o++] = in[i++];
        }
        if (code != 0xFF && i < n) {
            if (o >= cap) return -1;
            out[o++] = 0;
        }
    }
    return static_cast<long>(o);
}

std::size_t frame_record(std::uint8_t type, std::uint16_t seq, const std::uint8_t* payload, std::size_t n,
                         std::uint8_t* out, std::size_t cap) {
    if (n > kMaxPayload) return 0;
    std::uint8_t rec[kMaxRecord];
    rec[0] = type;
    rec[1] = static_cast<std::uint8_t>(seq);
    rec[2] = static_cast<std::uint8_t>(seq >> 8);
    if (n > 0) std::memcpy(rec + kHeaderBytes, payload, n);
    const std::uint16_t crc = crc16(rec, kHeaderBytes + n);
    rec[kHeaderBytes + n] = static_cast<std::uint8_t>(crc);
    rec[kHeaderBytes + n + 1] = static_cast<std::uint8_t>(crc >> 8);
    if (cap == 0) return 0;
    const std::size_t m = cobs_encode(rec, kHeaderBytes + n + kCrcBytes, out, cap - 1);
    if (m == 0) return 0;
    out[m] = 0;
    return m + 1;
}

// ---- payload codecs ----------------------------------------------------------------------
void encode(const RawRecord& r, std::uint8_t* out) {
    Writer w(out);
    w.u32(r.t_us);
    w.u32(r.frame);
    w.u8(r.alive);
    for (const RawImu& m : r.imu) {
        for (std::int16_t v : m.accel) w.i16(v);
        for (std::int16_t v : m.gyro) w.i16(v);
        w.i16(m.temp);
        for (std::int16_t v : m.mag) w.i16(v);
        w.u8(m.st1);
        w.u8(m.st2);
    }
}
bool decode(const std::uint8_t* in, std::size_t n, RawRecord& r) {
    if (n != kRawPayload) return false;
    Reader d(in);
    r.t_us = d.u32();
    r.frame = d.u32();
    r.alive = d.u8();
    for (RawImu& m : r.imu) {
        for (std::int16_t& v : m.accel) v = d.i16();
        for (std::int16_t& v : m.gyro) v = d.i16();
        m.temp = d.i16();
        for (std::int16_t& v : m.mag) v = d.i16();
        m.st1 = d.u8();
        m.st2 = d.u8();
    }
    return true;
}

void encode(const PoseRecord& r, std::uint8_t* out) {
    Writer w(out);
    w.u32(r.t_us);
    for (float v : r.pos) w.f32(v);
    for (float v : r.vel) w.f32(v);
    for (float v : r.euler) w.f32(v);
    w.u32(r.steps);
    w.u8(r.flags);
}
bool decode(const std::uint8_t* in, std::size_t n, PoseRecord& r) {
    if (n != kPosePayload) return false;
    Reader d(in);
    r.t_us = d.u32();
    for (float& v : r.pos) v = d.f32();
    for (float& v : r.vel) v = d.f32();
    for (float& v : r.euler) v = d.f32();
    r.steps = d.u32();
    r.flags = d.u8();
    return true;
}

void encode(const PoseFloorRecord& r, std::uint8_t* out) {
    encode(r.pose, out);
    Writer w(out + kPosePayload);
    w.i16(r.floor);
    w.u8(r.floor_confidence);
}
bool decode(const std::uint8_t* in, std::size_t n, PoseFloorRecord& r) {
    if (n != kPoseFloorPayload && n != kPosePayload) return false;
    decode(in, kPosePayload, r.pose);
    r.floor = 0;
    r.floor_confidence = 0;
    if (n == kPoseFloorPayload) {
        Reader d(in + kPosePayload);
        r.floor = d.i16();
        r.floor_confidence = d.u8();
    }
    return true;
}

void encode(const SetIdentityRecord& r, std::uint8_t* out) {
    Writer w(out);
    w.u16(r.wearer_id);
    w.u8(r.foot);
    w.u8(r.can_node);
    w.u8(r.name_length);
    for (char c : r.name) w.u8(static_cast<std::uint8_t>(c));
}
bool decode(const std::uint8_t* in, std::size_t n, SetIdentityRecord& r) {
    if (n != kSetIdentityPayload) return false;
    Reader d(in);
    r.wearer_id = d.u16();
    r.foot = d.u8();
    r.can_node = d.u8();
    r.name_length = d.u8();
    for (char& c : r.name) c = static_cast<char>(d.u8());
    return true;
}

void encode(const IdentityRecord& r, std::uint8_t* out) {
    Writer w(out);
    w.u16(r.command_seq);
    w.u8(static_cast<std::uint8_t>(r.status));
    w.u8(static_cast<std::uint8_t>(r.source));
    encode(r.fields, out + 4);
}
bool decode(const std::uint8_t* in, std::size_t n, IdentityRecord& r) {
    if (n != kIdentityPayload) return false;
    Reader d(in);
    r.command_seq = d.u16();
    r.status = static_cast<IdentityStatus>(d.u8());
    r.source = static_cast<ConfigSource>(d.u8());
    return decode(in + 4, kSetIdentityPayload, r.fields);
}

const char* identity_status_text(IdentityStatus s) {
    switch (s) {
        case IdentityStatus::Ok: return "ok";
        case IdentityStatus::BadWearerId: return "wearer_id 0 (clear) must come with an empty name and foot unknown";
        case IdentityStatus::BadFoot: return "foot must be 0 (unknown), 1 (left) or 2 (right)";
        case IdentityStatus::BadName: return "name must be at most 31 bytes of UTF-8 without control characters";
        case IdentityStatus::BadCanNode: return "can_node must be 0..6";
        case IdentityStatus::FlashFailed: return "the config sector write failed (identity in force until reset, not kept)";
    }
    return "unknown status";
}
const char* identity_status_field(IdentityStatus s) {
    switch (s) {
        case IdentityStatus::Ok: return "";
        case IdentityStatus::BadWearerId: return "wearer_id";
        case IdentityStatus::BadFoot: return "foot";
        case IdentityStatus::BadName: return "name";
        case IdentityStatus::BadCanNode: return "can_node";
        case IdentityStatus::FlashFailed: return "flash";
    }
    return "?";
}
const char* config_source_text(ConfigSource s) {
    switch (s) {
        case ConfigSource::Defaults: return "defaults";
        case ConfigSource::Flash: return "flash";
        case ConfigSource::Blank: return "blank config sector, defaults";
        case ConfigSource::Corrupt: return "corrupt config sector, defaults";
        case ConfigSource::Unsaved: return "set over the link, not saved (flash write failed)";
    }
    return "?";
}

void encode(const StepRecord& r, std::uint8_t* out) {
    Writer w(out);
    w.u32(r.t_us);
    w.u32(r.index);
    for (float v : r.dp) w.f32(v);
    w.f32(r.dyaw);
}
bool decode(const std::uint8_t* in, std::size_t n, StepRecord& r) {
    if (n != kStepPayload) return false;
    Reader d(in);
    r.t_us = d.u32();
    r.index = d.u32();
    for (float& v : r.dp) v = d.f32();
    r.dyaw = d.f32();
    return true;
}

void encode(const HealthRecord& r, std::uint8_t* out) {
    Writer w(out);
    w.u32(r.t_us);
    w.u32(r.raw_sent);
    w.u32(r.link_dropped);
    w.u32(r.commands_ok);
    w.u32(r.commands_bad);
    w.u32(r.nav_zupts);
    w.u32(r.nav_dropped);
    w.u8(r.mode);
    w.u8(r.imu_alive);
    w.u8(r.flags);
}
bool decode(const std::uint8_t* in, std::size_t n, HealthRecord& r) {
    if (n != kHealthPayload) return false;
    Reader d(in);
    r.t_us = d.u32();
    r.raw_sent = d.u32();
    r.link_dropped = d.u32();
    r.commands_ok = d.u32();
    r.commands_bad = d.u32();
    r.nav_zupts = d.u32();
    r.nav_dropped = d.u32();
    r.mode = d.u8();
    r.imu_alive = d.u8();
    r.flags = d.u8();
    return true;
}

void encode(const CommandRecord& r, std::uint8_t* out) { out[0] = static_cast<std::uint8_t>(r.mode); }
bool decode(const std::uint8_t* in, std::size_t n, CommandRecord& r) {
    if (n != kCommandPayload) return false;
    r.mode = static_cast<StreamMode>(in[0]);
    return true;
}

void encode(const AckRecord& r, std::uint8_t* out) {
    Writer w(out);
    w.u16(r.command_seq);
    w.u8(static_cast<std::uint8_t>(r.status));
    w.u8(static_cast<std::uint8_t>(r.mode));
}
bool decode(const std::uint8_t* in, std::size_t n, AckRecord& r) {
    if (n != kAckPayload) return false;
    Reader d(in);
    r.command_seq = d.u16();
    r.status = static_cast<AckStatus>(d.u8());
    r.mode = static_cast<StreamMode>(d.u8());
    return true;
}

namespace {
// The fields of LoopRecord in wire order (one list for both directions).
template <typename R, typename F> void loop_fields(R& r, F&& f) {
    f(r.t_us); f(r.frames); f(r.overruns); f(r.max_frame_us); f(r.fusion_empty); f(r.nav_dropped);
    f(r.spi_errors); f(r.who_am_i_failures); f(r.mag_id_failures); f(r.imu_reinits); f(r.imu_frames);
    f(r.tx_bytes); f(r.tx_budget_frames); f(r.rx_errors);
}
}  // namespace

void encode(const LoopRecord& r, std::uint8_t* out) {
    Writer w(out);
    loop_fields(r, [&](std::uint32_t v) { w.u32(v); });
}
bool decode(const std::uint8_t* in, std::size_t n, LoopRecord& r) {
    if (n != kLoopPayload) return false;
    Reader d(in);
    loop_fields(r, [&](std::uint32_t& v) { v = d.u32(); });
    return true;
}

// ---- decoder -----------------------------------------------------------------------------
void Decoder::reset(bool synced) {
    len_ = 0;
    overflow_ = false;
    synced_ = synced;
    have_seq_ = false;
}

Decoder::Event Decoder::feed(std::uint8_t byte) {
    ++c_.bytes;
    if (byte != 0) {
        if (!synced_ || overflow_) {
            ++c_.skipped_bytes;
            return Event::None;
        }
        if (len_ == sizeof(buf_)) {
            overflow_ = true;
            c_.skipped_bytes += len_ + 1;
            len_ = 0;
            ++c_.oversize;
            return Event::Oversize;
        }
        buf_[len_++] = byte;
        return Event::None;
    }
    // Delimiter.
    if (!synced_ || overflow_) {
        synced_ = true;
        overflow_ = false;
        len_ = 0;
        return Event::None;
    }
    if (len_ == 0) return Event::None;  // empty frame (idle fill or a leading delimiter)
    const Event e = finish();
    len_ = 0;
    return e;
}

Decoder::Event Decoder::finish() {
    const long n = cobs_decode(buf_, len_, dec_, sizeof(dec_));
    if (n < 0) {
        ++c_.cobs_errors;
        return Event::CobsError;
    }
    const auto size = static_cast<std::size_t>(n);
    if (size < kHeaderBytes + kCrcBytes) {
        ++c_.short_records;
        return Event::ShortRecord;
    }
    const std::size_t body = size - kCrcBytes;
    const auto got = static_cast<std::uint16_t>(dec_[body] | (static_cast<std::uint16_t>(dec_[body + 1]) << 8));
    if (crc16(dec_, body) != got) {
        ++c_.crc_errors;
        return Event::CrcError;
    }
    rec_.type = dec_[0];
    rec_.seq = static_cast<std::uint16_t>(dec_[1] | (static_cast<std::uint16_t>(dec_[2]) << 8));
    rec_.payload = dec_ + kHeaderBytes;
    rec_.size = body - kHeaderBytes;
    // The CRC held, so the sequence number is the sender's: count what went missing before it.
    if (have_seq_) c_.seq_gaps += static_cast<std::uint16_t>(rec_.seq - last_seq_ - 1u);
    have_seq_ = true;
    last_seq_ = rec_.seq;
    const std::size_t want = payload_size(rec_.type);
    if (want == 0) {
        ++c_.unknown_type;
        return Event::UnknownType;
    }
    if (want != rec_.size) {
        ++c_.bad_length;
        return Event::BadLength;
    }
    ++c_.records;
    return Event::Record;
}

const char* event_name(Decoder::Event e) {
    switch (e) {
        case Decoder::Event::None: return "none";
        case Decoder::Event::Record: return "record";
        case Decoder::Event::CrcError: return "CRC mismatch";
        case Decoder::Event::CobsError: return "malformed COBS";
        case Decoder::Event::ShortRecord: return "record shorter than header + CRC";
        case Decoder::Event::BadLength: return "payload size wrong for its type";
        case Decoder::Event::UnknownType: return "unknown record type";
        case Decoder::Event::Oversize: return "no delimiter within the longest record";
    }
    return "?";
}

}  // namespace insole::protocol::link
