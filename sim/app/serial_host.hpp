// Host side of the board-to-host serial link (`insole record --serial`, `insole live --serial`):
// the device (hal/linux SerialPort), the streaming decoder, the stream command and its ack, the
// reconnect after an unplug, and the raw record -> insole.raw_frame_t conversion (32-bit board
// clock and frame counter unwrapped; times and frames counted from the first frame captured).
#pragma once

#include "hal/linux/serial_port.hpp"
#include "insole/protocol/board_link.hpp"
#include "insole/protocol/serial_link.hpp"

#include "insole/nav/types.hpp"

#include <insole/health_t.hpp>
#include <insole/pose_t.hpp>
#include <insole/raw_frame_t.hpp>
#include <insole/recording_info_t.hpp>
#include <insole/step_t.hpp>

#include <csignal>
#include <cstdint>
#include <functional>
#include <string>

namespace insole::cli {

namespace sl = protocol::link;

struct SerialOptions {
    std::string device;
    unsigned baud = 921600;
    sl::StreamMode mode = sl::StreamMode::Raw;
    double max_wait_s = 0.0;  // how long to wait for the device to (re)appear; 0: until stopped
    bool check_nak = false;   // first send a command with a broken CRC and require a NAK
    std::string tool;         // "insole record", for messages
};

// Counts of the host side (the decoder's are in decoder().counters()).
struct SerialCounts {
    std::uint64_t raw = 0, pose = 0, step = 0, health = 0, loop = 0, acks = 0, naks = 0, commands_sent = 0;
    std::uint64_t reconnects = 0, link_losses = 0, partial_at_loss = 0;  // records cut by a link loss
    bool nak_seen = false;          // --check-nak: the board NAKed the broken command
    bool end_of_stream = false;     // the board said its source ended
    sl::HealthRecord last_health{};  // the board's own counters
    bool have_health = false;
    sl::LoopRecord last_loop{};       // the heel board's frame loop counters
    bool have_loop = false;
    std::uint64_t identity = 0;       // Identity records (replies and the board's 1 Hz ones)
    sl::IdentityRecord last_identity{};  // the board's identity in force
    bool have_identity = false;
};

class SerialHost {
public:
    // A good record (type, payload) to the caller.
    using Handler = std::function<void(const sl::DecodedRecord&)>;

    explicit SerialHost(SerialOptions opt);

    // Opens the device, retrying every 200 ms until it appears, max_wait_s runs out or *stop.
    // False when it did not open (error() says why).
    bool connect(const volatile std::sig_atomic_t* stop);

    // Reads for up to timeout_ms and hands every good record to on_record. Also (re)sends the
    // stream command until the board acknowledges it. False when the device went away: the
    // caller flushes what it has and calls connect() again.
    bool poll(int timeout_ms, const Handler& on_record);

    // Sends SetIdentity (resent every 0.5 s) until the board answers it or timeout_ms passes;
    // true with `reply` set when it answered (accepted or refused: reply.status says).
    bool set_identity(const sl::SetIdentityRecord& r, int timeout_ms, sl::IdentityRecord& reply,
                      const volatile std::sig_atomic_t* stop);

    // Asks the board to stop streaming (Off), waiting up to timeout_ms for the ack; records that
    // still arrive meanwhile go to on_record when given.
    void stop_stream(int timeout_ms, const Handler& on_record = nullptr);

    // Raw record -> LCM raw frame.
    insole::raw_frame_t to_raw_frame(const sl::RawRecord& r);
    // A board time (low 32 bits of its µs clock) unwrapped, on the raw frames' time base (µs from
    // the first timed record captured, normally the first raw frame).
    std::int64_t board_time_us(std::uint32_t t);

    const SerialCounts& counts() const { return counts_; }
    const sl::DecoderCounters& decoder() const { return dec_.counters(); }
    const std::string& error() const { return error_; }
    bool acked() const { return acked_; }
    // "CRC 0, COBS 0, ..." for the progress and summary lines.
    std::string counters_text() const;

private:
    void send_command(sl::StreamMode m, bool broken_crc);
    void send_set_identity(const sl::SetIdentityRecord& r);
    void on_record(const sl::DecodedRecord& r, const Handler& h);

    SerialOptions opt_;
    hal::linux_serial::SerialPort port_;
    sl::Decoder dec_{false};
    SerialCounts counts_{};
    std::string error_;
    std::uint16_t cmd_seq_ = 0, pending_seq_ = 0;
    sl::StreamMode pending_mode_ = sl::StreamMode::Raw;
    std::uint16_t identity_seq_ = 0;
    bool identity_pending_ = false, identity_answered_ = false;
    bool acked_ = false, nak_probe_pending_ = false;
    double last_cmd_s_ = -1e9;
    // Unwrapping of the 32-bit board clock and frame counter.
    bool have_t_ = false;
    bool have_first_ = false;
    std::uint32_t last_t32_ = 0, last_f32_ = 0;
    std::int64_t t_hi_ = 0, f_hi_ = 0, t0_ = 0, f0_ = 0;
};

// The board's own pose / step / health records -> the LCM messages `insole replay --lcm` sends
// (no covariance: the link does not carry it). Used by `insole live --forward-pose` to publish
// them and by `insole record` to store them on INSOLE_POSE / INSOLE_STEP / INSOLE_HEALTH.
struct BoardMessage {
    enum class Kind { None, Pose, Step, Health, Identity };
    Kind kind = Kind::None;
    insole::pose_t pose{};
    insole::step_t step{};
    insole::health_t health{};
    protocol::WearerIdentity identity{};  // Kind::Identity: the board's (id 0: not configured)
};
class BoardMessages {
public:
    // Kind::None for other record types and records that do not decode.
    BoardMessage convert(const sl::DecodedRecord& r, SerialHost& host);
    const nav::NavOutput<double>& last_pose() const { return last_; }
    std::uint64_t poses() const { return poses_; }

private:
    nav::NavOutput<double> last_{};
    nav::Vec3<double> last_pos_ = nav::Vec3<double>::Zero();
    bool have_pos_ = false;
    double distance_ = 0.0;
    std::uint64_t poses_ = 0;
};

// The heel board's last loop counters, for the progress and summary lines.
std::string board_loop_text(const SerialCounts& c);

// INSOLE_INFO of a recording captured from a board: the board description (decode constants,
// as `insole sim` writes it), the navigator's default noise block, and where it came from.
insole::recording_info_t serial_recording_info(const std::string& board_name, const SerialOptions& opt);

// "raw" | "pose" | "both" -> StreamMode; throws cli::UsageError otherwise.
sl::StreamMode parse_stream_mode(const std::string& s);
const char* stream_mode_name(sl::StreamMode m);

// An Identity record -> the wearer identity it carries (a name that does not check is dropped).
protocol::WearerIdentity wearer_from_record(const sl::IdentityRecord& r);

}  // namespace insole::cli
