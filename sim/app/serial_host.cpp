#include "serial_host.hpp"

#include "cli.hpp"
#include "lcm_publisher.hpp"

#include "insole/nav/config.hpp"
#include "insole/recording/recording.hpp"
#include "insole/world/board.hpp"

#include <nlohmann/json.hpp>

#include <Eigen/Geometry>

#include <chrono>
#include <cmath>
#include <cstring>
#include <cstdio>
#include <thread>

namespace insole::cli {
namespace {

double now_s() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

constexpr double kCommandRetryS = 0.5;

}  // namespace

sl::StreamMode parse_stream_mode(const std::string& s) {
    if (s == "raw") return sl::StreamMode::Raw;
    if (s == "pose") return sl::StreamMode::Pose;
    if (s == "both") return sl::StreamMode::Both;
    throw cli::UsageError("--stream must be raw, pose or both, not '" + s + "'");
}

const char* stream_mode_name(sl::StreamMode m) {
    switch (m) {
        case sl::StreamMode::Off: return "off";
        case sl::StreamMode::Raw: return "raw";
        case sl::StreamMode::Pose: return "pose";
        case sl::StreamMode::Both: return "both";
    }
    return "?";
}

SerialHost::SerialHost(SerialOptions opt) : opt_(std::move(opt)), pending_mode_(opt_.mode) {
    nak_probe_pending_ = opt_.check_nak;
}

bool SerialHost::connect(const volatile std::sig_atomic_t* stop) {
    const double t0 = now_s();
    bool said = false;
    for (;;) {
        if (port_.open(opt_.device, opt_.baud)) break;
        error_ = port_.error();
        if (!said) {
            char wait[64] = " (Ctrl-C to stop)";
            if (opt_.max_wait_s > 0) std::snprintf(wait, sizeof(wait), " (up to %g s)", opt_.max_wait_s);
            std::fprintf(stderr, "%s: %s; waiting for the device%s\n", opt_.tool.c_str(), error_.c_str(), wait);
            said = true;
        }
        if ((stop && *stop) || (opt_.max_wait_s > 0 && now_s() - t0 > opt_.max_wait_s)) return false;
        std::this_thread::sleep_for(std::chrono::milliseconds(200));
    }
    if (counts_.link_losses > 0) {
        ++counts_.reconnects;
        std::fprintf(stderr, "%s: %s is back after %.1f s, resuming\n", opt_.tool.c_str(), opt_.device.c_str(),
                     now_s() - t0);
    }
    dec_.reset(false);  // whatever was half-received belongs to the old connection
    acked_ = false;
    last_cmd_s_ = -1e9;
    return true;
}

void SerialHost::send_command(sl::StreamMode m, bool broken_crc) {
    std::uint8_t buf[sl::kMaxEncoded + 1];
    buf[0] = 0;  // leading delimiter: the board resyncs before the command
    sl::CommandRecord c;
    c.mode = m;
    pending_seq_ = cmd_seq_++;
    std::size_t n = 1 + sl::frame(sl::RecordType::Command, pending_seq_, c, buf + 1, sizeof(buf) - 1);
    if (broken_crc) buf[n - 2] ^= 0x5A;  // the last CRC byte (never 0 after COBS: 0x5A^x may be 0)
    if (broken_crc && buf[n - 2] == 0) buf[n - 2] = 0x01;
    ++counts_.commands_sent;
    last_cmd_s_ = now_s();
    if (!port_.write(buf, n, 200))
        std::fprintf(stderr, "%s: %s: could not send the stream command\n", opt_.tool.c_str(), opt_.device.c_str());
}

void SerialHost::send_set_identity(const sl::SetIdentityRecord& r) {
    std::uint8_t buf[sl::kMaxEncoded + 1];
    buf[0] = 0;
    identity_seq_ = cmd_seq_++;
    const std::size_t n = 1 + sl::frame(sl::RecordType::SetIdentity, identity_seq_, r, buf + 1, sizeof(buf) - 1);
    ++counts_.commands_sent;
    if (!port_.write(buf, n, 200))
        std::fprintf(stderr, "%s: %s: could not send the identity command\n", opt_.tool.c_str(), opt_.device.c_str());
}

bool SerialHost::set_identity(const sl::SetIdentityRecord& r, int timeout_ms, sl::IdentityRecord& reply,
                              const volatile std::sig_atomic_t* stop) {
    const Handler none = [](const sl::DecodedRecord&) {};
    identity_answered_ = false;
    const double t0 = now_s();
    double last = -1e9;
    while (!identity_answered_ && now_s() - t0 < timeout_ms * 1e-3 && !(stop && *stop)) {
        if (now_s() - last > kCommandRetryS) {
            identity_pending_ = true;
            send_set_identity(r);
            last = now_s();
        }
        if (!poll(50, none)) return false;
    }
    identity_pending_ = false;
    if (identity_answered_) reply = counts_.last_identity;
    return identity_answered_;
}

protocol::WearerIdentity wearer_from_record(const sl::IdentityRecord& r) {
    protocol::WearerIdentity w;
    w.id = r.fields.wearer_id;
    if (!protocol::foot_from_code(r.fields.foot, w.foot)) w.foot = protocol::Foot::Unknown;
    const std::size_t n = r.fields.name_length <= protocol::WearerIdentity::kMaxNameBytes ? r.fields.name_length : 0;
    protocol::set_name(w, r.fields.name, n);
    return w;
}

bool SerialHost::poll(int timeout_ms, const Handler& h) {
    if (!acked_ && now_s() - last_cmd_s_ > kCommandRetryS) {
        if (nak_probe_pending_) send_command(pending_mode_, true);
        else send_command(pending_mode_, false);
    }
    std::uint8_t buf[4096];
    const hal::linux_serial::ReadResult r = port_.read(buf, sizeof(buf), timeout_ms);
    if (r.status == hal::linux_serial::ReadStatus::Closed || r.status == hal::linux_serial::ReadStatus::Error) {
        ++counts_.link_losses;
        error_ = opt_.device + (r.status == hal::linux_serial::ReadStatus::Closed
                                    ? ": device closed (EOF/EIO: unplugged or the other end exited)"
                                    : ": read failed: " + std::string(std::strerror(port_.errno_value())));
        if (dec_.partial_bytes() > 0) {
            ++counts_.partial_at_loss;
            error_ += "; a record cut after " + std::to_string(dec_.partial_bytes()) + " bytes was discarded";
        }
        port_.close();
        return false;
    }
    for (std::size_t i = 0; i < r.n; ++i) {
        const sl::Decoder::Event e = dec_.feed(buf[i]);
        if (e == sl::Decoder::Event::Record) on_record(dec_.record(), h);
    }
    return true;
}

void SerialHost::on_record(const sl::DecodedRecord& r, const Handler& h) {
    switch (static_cast<sl::RecordType>(r.type)) {
        case sl::RecordType::Raw: ++counts_.raw; break;
        case sl::RecordType::Pose:
        case sl::RecordType::PoseFloor: ++counts_.pose; break;
        case sl::RecordType::Identity: {
            sl::IdentityRecord id;
            if (!sl::decode(r.payload, r.size, id)) break;
            ++counts_.identity;
            counts_.last_identity = id;
            counts_.have_identity = true;
            if (identity_pending_ && id.command_seq == identity_seq_) {
                identity_pending_ = false;
                identity_answered_ = true;
            }
            break;
        }
        case sl::RecordType::Step: ++counts_.step; break;
        case sl::RecordType::Health: {
            ++counts_.health;
            if (sl::decode(r.payload, r.size, counts_.last_health)) {
                counts_.have_health = true;
                if (counts_.last_health.flags & sl::kHealthEndOfStream) counts_.end_of_stream = true;
            }
            break;
        }
        case sl::RecordType::Ack: {
            sl::AckRecord a;
            if (!sl::decode(r.payload, r.size, a)) break;
            if (a.status == sl::AckStatus::Ok) {
                ++counts_.acks;
                if (a.command_seq == pending_seq_ && a.mode == pending_mode_) acked_ = true;
            } else {
                ++counts_.naks;
                if (nak_probe_pending_ && a.status == sl::AckStatus::BadCrc) {
                    counts_.nak_seen = true;
                    nak_probe_pending_ = false;
                    std::fprintf(stderr, "%s: the board NAKed the command with the broken CRC (status %u), as it must\n",
                                 opt_.tool.c_str(), static_cast<unsigned>(a.status));
                }
                last_cmd_s_ = -1e9;  // resend now
            }
            break;
        }
        case sl::RecordType::Loop: {
            ++counts_.loop;
            if (sl::decode(r.payload, r.size, counts_.last_loop)) counts_.have_loop = true;
            break;
        }
        case sl::RecordType::Command:
        case sl::RecordType::SetIdentity: break;  // our own echo on a loopback: ignore
    }
    h(r);
}

void SerialHost::stop_stream(int timeout_ms, const Handler& on_record) {
    if (!port_.is_open()) return;
    pending_mode_ = sl::StreamMode::Off;
    acked_ = false;
    last_cmd_s_ = -1e9;
    const Handler h = on_record ? on_record : Handler([](const sl::DecodedRecord&) {});
    const double t0 = now_s();
    while (!acked_ && now_s() - t0 < timeout_ms * 1e-3) {
        if (!poll(50, h)) return;
    }
}

std::int64_t SerialHost::board_time_us(std::uint32_t t) {
    if (!have_t_) {
        have_t_ = true;
        t0_ = t;
    } else if (t < last_t32_ && last_t32_ - t > 0x80000000u) {
        t_hi_ += std::int64_t{1} << 32;
    }
    last_t32_ = t;
    return t_hi_ + t - t0_;
}

insole::raw_frame_t SerialHost::to_raw_frame(const sl::RawRecord& r) {
    if (!have_first_) {
        have_first_ = true;
        f0_ = r.frame;
    } else if (r.frame < last_f32_ && last_f32_ - r.frame > 0x80000000u) {
        f_hi_ += std::int64_t{1} << 32;
    }
    last_f32_ = r.frame;
    insole::raw_frame_t m{};
    m.t_us = board_time_us(r.t_us);
    m.frame = f_hi_ + r.frame - f0_;
    for (int i = 0; i < sl::kImus; ++i) {
        const sl::RawImu& s = r.imu[i];
        for (int a = 0; a < 3; ++a) {
            m.accel[i][a] = s.accel[a];
            m.gyro[i][a] = s.gyro[a];
            m.mag[i][a] = s.mag[a];
        }
        m.mag_status[i] = static_cast<std::int8_t>(((s.st1 & sl::kSt1Drdy) ? 1 : 0) | ((s.st2 & sl::kSt2Hofl) ? 2 : 0));
        m.imu_status[i] = static_cast<std::int8_t>((r.alive >> i) & 1);
    }
    return m;
}

std::string SerialHost::counters_text() const {
    const sl::DecoderCounters& c = dec_.counters();
    char b[512];
    std::snprintf(b, sizeof(b),
                  "link errors %llu (CRC %llu, COBS %llu, short %llu, bad length %llu, unknown type %llu, oversize %llu), "
                  "sequence gaps %llu, board dropped %u",
                  static_cast<unsigned long long>(c.errors()), static_cast<unsigned long long>(c.crc_errors),
                  static_cast<unsigned long long>(c.cobs_errors), static_cast<unsigned long long>(c.short_records),
                  static_cast<unsigned long long>(c.bad_length), static_cast<unsigned long long>(c.unknown_type),
                  static_cast<unsigned long long>(c.oversize), static_cast<unsigned long long>(c.seq_gaps),
                  counts_.last_health.link_dropped);
    return b;
}

BoardMessage BoardMessages::convert(const sl::DecodedRecord& r, SerialHost& host) {
    BoardMessage out;
    if (r.type == static_cast<std::uint8_t>(sl::RecordType::Pose) ||
        r.type == static_cast<std::uint8_t>(sl::RecordType::PoseFloor)) {
        sl::PoseFloorRecord pf;  // reads both: an older board's Pose record has floor 0, confidence 0
        if (!sl::decode(r.payload, r.size, pf)) return out;
        const sl::PoseRecord& p = pf.pose;
        nav::NavOutput<double> o;
        o.t_us = host.board_time_us(p.t_us);
        for (int i = 0; i < 3; ++i) {
            o.pos[i] = p.pos[i];
            o.vel[i] = p.vel[i];
            o.euler[i] = p.euler[i];
        }
        o.q = Eigen::AngleAxisd(o.euler[2], Eigen::Vector3d::UnitZ()) *
              Eigen::AngleAxisd(o.euler[1], Eigen::Vector3d::UnitY()) *
              Eigen::AngleAxisd(o.euler[0], Eigen::Vector3d::UnitX());
        if (have_pos_) distance_ += std::hypot(o.pos[0] - last_pos_[0], o.pos[1] - last_pos_[1]);
        last_pos_ = o.pos;
        have_pos_ = true;
        o.distance = distance_;
        o.stance = p.flags & sl::kPoseStance;
        o.qsf = p.flags & sl::kPoseQsf;
        o.mode = (p.flags & sl::kPoseNavigating) ? nav::NavMode::Navigating : nav::NavMode::Aligning;
        o.step_count = p.steps;
        o.floor = pf.floor;
        o.floor_confidence = static_cast<double>(sl::floor_confidence_value(pf.floor_confidence));
        last_ = o;
        ++poses_;
        out.kind = BoardMessage::Kind::Pose;
        out.pose = to_pose_msg(o);
    } else if (r.type == static_cast<std::uint8_t>(sl::RecordType::Step)) {
        sl::StepRecord st;
        if (!sl::decode(r.payload, r.size, st)) return out;
        nav::StepEvent<double> e;
        e.t_us = host.board_time_us(st.t_us);
        e.index = st.index;
        for (int i = 0; i < 3; ++i) e.dp[i] = st.dp[i];
        e.dyaw = st.dyaw;
        out.kind = BoardMessage::Kind::Step;
        out.step = to_step_msg(e);
    } else if (r.type == static_cast<std::uint8_t>(sl::RecordType::Health)) {
        sl::HealthRecord h;
        if (!sl::decode(r.payload, r.size, h)) return out;
        nav::HealthCounters c;
        c.zupt_updates = h.nav_zupts;
        c.nonfinite_inputs_dropped = h.nav_dropped;
        out.kind = BoardMessage::Kind::Health;
        out.health = to_health_msg(host.board_time_us(h.t_us), c, last_.mode, h.imu_alive, 0);
        mark_heading_aid_not_carried(out.health);
    } else if (r.type == static_cast<std::uint8_t>(sl::RecordType::Identity)) {
        sl::IdentityRecord id;
        if (!sl::decode(r.payload, r.size, id)) return out;
        out.kind = BoardMessage::Kind::Identity;
        out.identity = wearer_from_record(id);
    }
    return out;
}

std::string board_loop_text(const SerialCounts& c) {
    char b[512];
    const sl::LoopRecord& l = c.last_loop;
    if (!c.have_loop) return "no board loop records";
    std::snprintf(b, sizeof(b),
                  "board loop (%llu records): frames %u, overruns %u, max frame %u us, fusion empty %u, WHO_AM_I "
                  "failures %u, mag id failures %u, IMU re-inits %u, IMU bursts %u, SPI errors %u, tx bytes %u, "
                  "tx budget exhausted %u, rx errors %u",
                  static_cast<unsigned long long>(c.loop), l.frames, l.overruns, l.max_frame_us, l.fusion_empty,
                  l.who_am_i_failures, l.mag_id_failures, l.imu_reinits, l.imu_frames, l.spi_errors, l.tx_bytes,
                  l.tx_budget_frames, l.rx_errors);
    return b;
}

insole::recording_info_t serial_recording_info(const std::string& board_name, const SerialOptions& opt) {
    const world::Board board = world::load_board(board_name);
    const nav::SensorNoise filter = world::filter_noise(board);
    const nlohmann::json j = {
        {"generator", "insole record"},
        {"device", opt.device},
        {"baud", opt.baud},
        {"stream", stream_mode_name(opt.mode)},
        {"board_file", board.source},
        {"board", world::board_info_json(board)},
        // As `insole sim`: the navigator's white-noise defaults, the board's bias random walks.
        {"noise",
         {{"gyro_noise_rad_s", filter.gyro_noise_rad_s},
          {"accel_noise_m_s2", filter.accel_noise_m_s2},
          {"gyro_bias_rw_rad_s2", filter.gyro_bias_rw_rad_s2},
          {"accel_bias_rw_m_s3", filter.accel_bias_rw_m_s3}}},
        {"time_source", "board clock (serial link raw records), t_us and frame from the first frame captured"}};
    insole::recording_info_t info;
    info.format = recording::kRecordingFormat;
    info.dataset = "serial/" + board.name;
    info.source = "insole record --serial " + opt.device + " --baud " + std::to_string(opt.baud) + " --board " +
                  board.name;
    info.nominal_rate_hz = 400.0;
    info.json = j.dump();
    return info;
}

}  // namespace insole::cli
