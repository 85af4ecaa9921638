#include "insole/protocol/can.hpp"
#include "insole/nav/angles.hpp"

namespace insole::protocol::can {
namespace {

constexpr double kRadToDeg = 180.0 / nav::kPi;

bool is_finite(double x) { return x == x && x - x == 0.0; }  // no <cmath> needed

std::int64_t raw_min(const SignalDef& s) {
    return s.is_signed ? -(std::int64_t{1} << (s.length - 1)) : 0;
}
std::int64_t raw_max(const SignalDef& s) {
    return s.is_signed ? (std::int64_t{1} << (s.length - 1)) - 1 : (std::int64_t{1} << s.length) - 1;
}

std::uint32_t saturate_u32(std::uint32_t v, std::uint32_t hi) { return v > hi ? hi : v; }

Frame make_frame(const MessageDef& m) {
    Frame f;
    f.id = m.id;
    f.dlc = m.dlc;
    return f;
}

const MessageDef& message(std::uint32_t id) { return *find_message(id); }

}  // namespace

const MessageDef* find_message(std::uint32_t id, bool extended) {
    std::uint32_t base = 0;
    std::uint8_t node = 0;
    if (extended || !split_id(id, base, node)) return nullptr;
    for (const auto& m : kMessages)
        if (m.id == base) return &m;
    return nullptr;
}

void put_raw(std::uint8_t* data, const SignalDef& sig, std::uint32_t raw) {
    for (std::uint8_t i = 0; i < sig.length; ++i) {
        const unsigned bit = static_cast<unsigned>(sig.start_bit) + i;
        const auto mask = static_cast<std::uint8_t>(1u << (bit % 8u));
        if ((raw >> i) & 1u)
            data[bit / 8u] = static_cast<std::uint8_t>(data[bit / 8u] | mask);
        else
            data[bit / 8u] = static_cast<std::uint8_t>(data[bit / 8u] & ~mask);
    }
}

std::int64_t get_raw(const std::uint8_t* data, const SignalDef& sig) {
    std::uint64_t raw = 0;
    for (std::uint8_t i = 0; i < sig.length; ++i) {
        const unsigned bit = static_cast<unsigned>(sig.start_bit) + i;
        if ((data[bit / 8u] >> (bit % 8u)) & 1u) raw |= std::uint64_t{1} << i;
    }
    if (sig.is_signed && ((raw >> (sig.length - 1)) & 1u))
        return static_cast<std::int64_t>(raw) - (std::int64_t{1} << sig.length);
    return static_cast<std::int64_t>(raw);
}

EncodeStatus encode_signal(std::uint8_t* data, const SignalDef& sig, double value) {
    if (!is_finite(value)) {
        put_raw(data, sig, 0);
        return EncodeStatus::NotFinite;
    }
    const double counts = (value - sig.offset) / sig.scale;
    const auto lo = raw_min(sig), hi = raw_max(sig);
    EncodeStatus st = EncodeStatus::Ok;
    std::int64_t raw;
    // Clamp in floating point first: the cast of an out-of-range double is undefined.
    if (counts <= static_cast<double>(lo) - 0.5) {
        raw = lo;
        st = EncodeStatus::Saturated;
    } else if (counts >= static_cast<double>(hi) + 0.5) {
        raw = hi;
        st = EncodeStatus::Saturated;
    } else {
        raw = counts >= 0.0 ? static_cast<std::int64_t>(counts + 0.5)
                            : -static_cast<std::int64_t>(-counts + 0.5);
        if (raw < lo) raw = lo;
        if (raw > hi) raw = hi;
    }
    put_raw(data, sig, static_cast<std::uint32_t>(static_cast<std::uint64_t>(raw) & 0xFFFFFFFFu));
    return st;
}

double decode_signal(const std::uint8_t* data, const SignalDef& sig) {
    return static_cast<double>(get_raw(data, sig)) * sig.scale + sig.offset;
}

DecodeStatus decode(const Frame& frame, Decoded& out) {
    out = Decoded{};
    const MessageDef* m = find_message(frame.id, frame.extended);
    if (m == nullptr) return DecodeStatus::UnknownId;
    if (frame.rtr) return DecodeStatus::Rtr;
    if (frame.dlc != m->dlc) return DecodeStatus::BadDlc;
    out.message = m;
    out.node = static_cast<std::uint8_t>(((frame.id >> 8) & 0x7u) - 1u);
    for (std::uint8_t i = 0; i < m->signal_count; ++i) out.values[i] = decode_signal(frame.data, m->signals[i]);
    return DecodeStatus::Ok;
}

DecodeStatus Decoder::decode(const Frame& frame, Decoded& out) {
    const DecodeStatus st = can::decode(frame, out);
    switch (st) {
    case DecodeStatus::Ok: ++counters_.ok; break;
    case DecodeStatus::UnknownId: ++counters_.unknown_id; break;
    case DecodeStatus::BadDlc: ++counters_.bad_dlc; break;
    case DecodeStatus::Rtr: ++counters_.rtr; break;
    }
    return st;
}

double wrap_deg(double rad) {
    double d = rad * kRadToDeg;
    if (!is_finite(d)) return d;
    // Bounded loop instead of fmod: inputs are angles from the navigator, a few turns at most.
    if (d >= 180.0 || d < -180.0) {
        const double turns = (d + 180.0) / 360.0;
        const auto whole = static_cast<std::int64_t>(turns >= 0.0 ? turns : turns - 1.0);
        d -= static_cast<double>(whole) * 360.0;
        while (d >= 180.0) d -= 360.0;
        while (d < -180.0) d += 360.0;
    }
    return d;
}

void encode_pose(const PoseValues& v, std::uint8_t pose_seq, Frame out[3]) {
    const MessageDef& mp = message(kIdPosePos);
    const MessageDef& ma = message(kIdPoseAtt);
    const MessageDef& mv = message(kIdPoseVel);
    out[0] = make_frame(mp);
    out[1] = make_frame(ma);
    out[2] = make_frame(mv);

    bool finite = true, pos_sat = false, vel_sat = false;
    for (std::uint8_t i = 0; i < 3; ++i) {
        const auto sp = encode_signal(out[0].data, mp.signals[pose_pos::pos_n + i], v.pos_ned_m[i]);
        const auto sv = encode_signal(out[2].data, mv.signals[pose_vel::vel_n + i], v.vel_ned_mps[i]);
        pos_sat = pos_sat || sp == EncodeStatus::Saturated;
        vel_sat = vel_sat || sv == EncodeStatus::Saturated;
        finite = finite && sp != EncodeStatus::NotFinite && sv != EncodeStatus::NotFinite;
    }
    const double att[3] = {wrap_deg(v.roll_rad), wrap_deg(v.pitch_rad), wrap_deg(v.yaw_rad)};
    for (std::uint8_t i = 0; i < 3; ++i)
        finite = encode_signal(out[1].data, ma.signals[pose_att::roll + i], att[i]) != EncodeStatus::NotFinite &&
                 finite;
    const auto* a = ma.signals;
    put_raw(out[1].data, a[pose_att::pose_seq], pose_seq);
    put_raw(out[1].data, a[pose_att::valid], (v.valid && finite) ? 1u : 0u);
    put_raw(out[1].data, a[pose_att::stance], v.stance ? 1u : 0u);
    put_raw(out[1].data, a[pose_att::qsf], v.qsf ? 1u : 0u);
    put_raw(out[1].data, a[pose_att::pos_saturated], pos_sat ? 1u : 0u);
    put_raw(out[1].data, a[pose_att::vel_saturated], vel_sat ? 1u : 0u);
    put_raw(out[2].data, mv.signals[pose_vel::pose_seq], pose_seq);
    // A non-finite or negative sigma means "unknown": report the top of the range (at least 12.75 m).
    const double sigma = (is_finite(v.pos_sigma_h_m) && v.pos_sigma_h_m >= 0.0) ? v.pos_sigma_h_m : 1e9;
    encode_signal(out[2].data, mv.signals[pose_vel::pos_sigma_h], sigma);
}

Frame encode_step(const StepValues& v) {
    const MessageDef& m = message(kIdStep);
    Frame f = make_frame(m);
    put_raw(f.data, m.signals[step::step_index], v.index & 0xFFu);
    encode_signal(f.data, m.signals[step::step_dx], v.dp_ned_m[0]);
    encode_signal(f.data, m.signals[step::step_dy], v.dp_ned_m[1]);
    encode_signal(f.data, m.signals[step::step_dz], v.dp_ned_m[2]);
    encode_signal(f.data, m.signals[step::step_dpsi], wrap_deg(v.dyaw_rad));
    return f;
}

std::uint8_t floor_confidence_raw(double c) {
    if (!(c > 0.0)) return 0;
    if (c >= 1.0) return 200;
    return static_cast<std::uint8_t>(c * 200.0 + 0.5);
}

Frame encode_floor(const FloorValues& v, std::uint8_t pose_seq) {
    const MessageDef& m = message(kIdFloor);
    Frame f = make_frame(m);
    const int fl = v.floor < -128 ? -128 : v.floor > 127 ? 127 : v.floor;
    put_raw(f.data, m.signals[floor_msg::floor], static_cast<std::uint32_t>(fl) & 0xFFu);
    put_raw(f.data, m.signals[floor_msg::floor_confidence], floor_confidence_raw(v.floor_confidence));
    put_raw(f.data, m.signals[floor_msg::pose_seq], pose_seq);
    put_raw(f.data, m.signals[floor_msg::vertical_motion], v.vertical_motion ? 1u : 0u);
    return f;
}

Frame encode_identity(const IdentityValues& v) {
    const MessageDef& m = message(kIdIdentity);
    Frame f = make_frame(m);
    put_raw(f.data, m.signals[identity::wearer_id], v.wearer_id);
    put_raw(f.data, m.signals[identity::foot], saturate_u32(v.foot, 3u));
    put_raw(f.data, m.signals[identity::config_source], saturate_u32(v.config_source, 7u));
    put_raw(f.data, m.signals[identity::node], saturate_u32(v.node, 7u));
    return f;
}

Frame encode_health(const HealthValues& v) {
    const MessageDef& m = message(kIdHealth);
    Frame f = make_frame(m);
    const std::uint32_t vals[health::count] = {v.imu_alive,         v.imu_fault,        v.rejected_updates,
                                               v.variance_clamps,   v.nonfinite_dropped, v.time_gaps,
                                               v.time_reversals,    v.reorthonormalizations};
    for (std::uint8_t i = 0; i < health::count; ++i) put_raw(f.data, m.signals[i], saturate_u32(vals[i], 255u));
    return f;
}

Frame encode_board_health(const BoardHealthValues& v) {
    const MessageDef& m = message(kIdBoardHealth);
    Frame f = make_frame(m);
    const std::uint32_t vals[board_health::count] = {v.overruns, v.max_frame_us, v.fusion_empty,
                                                     v.nav_dropped, v.can_tx_dropped, v.spi_errors};
    for (std::uint8_t i = 0; i < board_health::count; ++i) {
        const auto hi = static_cast<std::uint32_t>(m.signals[i].maximum);
        put_raw(f.data, m.signals[i], saturate_u32(vals[i], hi));
    }
    return f;
}

Frame encode_heartbeat(const HeartbeatValues& v, std::uint8_t hb_seq) {
    const MessageDef& m = message(kIdHeartbeat);
    Frame f = make_frame(m);
    const auto* s = m.signals;
    put_raw(f.data, s[heartbeat::hb_seq], hb_seq);
    put_raw(f.data, s[heartbeat::mode], saturate_u32(v.mode, 15u));
    put_raw(f.data, s[heartbeat::protocol_version], kProtocolVersion);
    put_raw(f.data, s[heartbeat::stream_mask], v.stream_mask);
    put_raw(f.data, s[heartbeat::cmd_ack], v.cmd_ack);
    put_raw(f.data, s[heartbeat::step_count], v.step_count & 0xFFFFu);
    encode_signal(f.data, s[heartbeat::distance], v.distance_m);
    return f;
}

Frame encode_command(const CommandValues& v) {
    const MessageDef& m = message(kIdCommand);
    Frame f = make_frame(m);
    put_raw(f.data, m.signals[cmd::command], static_cast<std::uint8_t>(v.command));
    put_raw(f.data, m.signals[cmd::stream_mask], v.stream_mask);
    put_raw(f.data, m.signals[cmd::sequence], v.sequence);
    return f;
}

bool decode_command(const Frame& frame, CommandValues& out, std::uint8_t node) {
    Decoded d;
    if (decode(frame, d) != DecodeStatus::Ok || d.message->id != kIdCommand || d.node != node) return false;
    const auto c = static_cast<std::uint8_t>(get_raw(frame.data, d.message->signals[cmd::command]));
    if (c > static_cast<std::uint8_t>(Command::ZeroPosition)) return false;
    out.command = static_cast<Command>(c);
    out.stream_mask = static_cast<std::uint8_t>(get_raw(frame.data, d.message->signals[cmd::stream_mask]));
    out.sequence = static_cast<std::uint8_t>(get_raw(frame.data, d.message->signals[cmd::sequence]));
    return true;
}

}  // namespace insole::protocol::can
