// Board <-> host serial link (USART / USB CDC): framed records, shared by the board and the host.
//
// On the wire every record is   COBS( type u8 | seq u16 | payload | crc16 u16 ) 0x00
//   - COBS (consistent overhead byte stuffing): the encoded record has no 0x00 byte, so 0x00 is
//     the delimiter and a receiver resynchronises at the next 0x00 after any damage.
//   - crc16: CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF, no reflection, no final xor; check
//     value 0x29B1 for "123456789") over type, seq and payload. All integers little-endian.
//   - seq: per sender, +1 per record sent (wraps at 2^16); a receiver counts gaps.
// Host -> board commands use the same framing (their own CRC and sequence number); the board
// answers every command, good or bad, with an Ack record.
// Freestanding: no heap, no exceptions, no I/O; the caller owns every buffer.
#pragma once

#include <cstddef>
#include <cstdint>

namespace insole::protocol::link {

// ---- record types ------------------------------------------------------------------------
enum class RecordType : std::uint8_t {
    Raw = 0x01,      // board -> host: one 8-IMU frame (RawRecord)
    Pose = 0x02,     // board -> host: navigator output (PoseRecord)
    Step = 0x03,     // board -> host: one step event (StepRecord)
    Health = 0x04,   // board -> host: counters (HealthRecord)
    Ack = 0x05,      // board -> host: answer to a command (AckRecord)
    Loop = 0x06,     // board -> host: the heel board's frame loop and IMU counters (LoopRecord)
    Identity = 0x07, // board -> host: the identity in force (IdentityRecord), reply or 1 Hz
    PoseFloor = 0x08,  // board -> host: navigator output with the floor (PoseFloorRecord)
    Command = 0x81,  // host -> board: stream selection (CommandRecord)
    SetIdentity = 0x82,  // host -> board: wearer id, name, foot, CAN node (SetIdentityRecord)
};

inline constexpr std::size_t kHeaderBytes = 3;  // type + seq
inline constexpr std::size_t kCrcBytes = 2;
inline constexpr std::size_t kMaxPayload = 200;
inline constexpr std::size_t kMaxRecord = kHeaderBytes + kMaxPayload + kCrcBytes;
// COBS adds one byte per 254 and the delimiter one more.
inline constexpr std::size_t kMaxEncoded = kMaxRecord + kMaxRecord / 254 + 2;

inline constexpr int kImus = 8;

// Raw frame: the registers exactly as the board reads them (chip axes, LSB).
struct RawImu {
    std::int16_t accel[3] = {};
    std::int16_t gyro[3] = {};
    std::int16_t temp = 0;
    std::int16_t mag[3] = {};  // AK8963 frame; the last sample when ST1.DRDY is clear
    std::uint8_t st1 = 0;      // AK8963 ST1 (bit0 DRDY, bit1 DOR)
    std::uint8_t st2 = 0;      // AK8963 ST2 (bit3 HOFL, bit4 BITM)
};
struct RawRecord {
    std::uint32_t t_us = 0;     // board clock, microseconds (wraps after 71.6 min; host unwraps)
    std::uint32_t frame = 0;    // frame counter (wraps)
    std::uint8_t alive = 0;     // bit i: IMU i answered
    RawImu imu[kImus];
};
inline constexpr std::size_t kRawPayload = 4 + 4 + 1 + kImus * 22;  // 185

inline constexpr std::uint8_t kSt1Drdy = 0x01;
inline constexpr std::uint8_t kSt2Hofl = 0x08;

struct PoseRecord {
    std::uint32_t t_us = 0;
    float pos[3] = {};    // m, NED
    float vel[3] = {};    // m/s
    float euler[3] = {};  // rad, ZYX roll pitch yaw
    std::uint32_t steps = 0;
    std::uint8_t flags = 0;  // kPose*
};
inline constexpr std::size_t kPosePayload = 4 + 36 + 4 + 1;  // 45
inline constexpr std::uint8_t kPoseStance = 1u << 0;
inline constexpr std::uint8_t kPoseNavigating = 1u << 1;
inline constexpr std::uint8_t kPoseQsf = 1u << 2;

// The pose record since the floor estimate (docs/protocol.md#serial-identity): PoseRecord's 45
// bytes, then the floor index (i16) and its confidence (u8, 0..200 = 0..1 in steps of 0.005).
// Boards send this type; hosts read both (a Pose record: floor 0, confidence 0 = "no estimate").
struct PoseFloorRecord {
    PoseRecord pose{};
    std::int16_t floor = 0;
    std::uint8_t floor_confidence = 0;  // 200 * confidence, rounded, 0..200
};
inline constexpr std::size_t kPoseFloorPayload = kPosePayload + 3;  // 48
inline constexpr std::uint8_t kFloorConfidenceFull = 200;
// Confidence 0..1 (NaN and out-of-range values clamp; NaN -> 0) <-> the record's byte.
inline std::uint8_t floor_confidence_code(float c) {
    if (!(c > 0.0f)) return 0;
    if (c >= 1.0f) return kFloorConfidenceFull;
    return static_cast<std::uint8_t>(c * static_cast<float>(kFloorConfidenceFull) + 0.5f);
}
inline float floor_confidence_value(std::uint8_t code) {
    return static_cast<float>(code > kFloorConfidenceFull ? kFloorConfidenceFull : code) /
           static_cast<float>(kFloorConfidenceFull);
}

struct StepRecord {
    std::uint32_t t_us = 0;
    std::uint32_t index = 0;
    float dp[3] = {};  // m, NED displacement since the previous step
    float dyaw = 0;    // rad
};
inline constexpr std::size_t kStepPayload = 4 + 4 + 12 + 4;  // 24

struct HealthRecord {
    std::uint32_t t_us = 0;
    std::uint32_t raw_sent = 0;        // raw records queued on the link
    std::uint32_t link_dropped = 0;    // records the board dropped because the link was full
    std::uint32_t commands_ok = 0;
    std::uint32_t commands_bad = 0;    // rejected: CRC, COBS, length or unknown command
    std::uint32_t nav_zupts = 0;
    std::uint32_t nav_dropped = 0;     // non-finite inputs + time reversals
    std::uint8_t mode = 0;             // current StreamMode
    std::uint8_t imu_alive = 0;
    std::uint8_t flags = 0;            // kHealth*
};
inline constexpr std::size_t kHealthPayload = 7 * 4 + 3;  // 31
// The board's source has ended (the QEMU replay image at the end of its file; never set by the
// heel board). The host answers with an Off command and finishes.
inline constexpr std::uint8_t kHealthEndOfStream = 1u << 0;

// The heel board's frame loop (sent with every Health record by the heel image; the QEMU replay
// image, which has no frame clock, does not send it). Totals since boot.
struct LoopRecord {
    std::uint32_t t_us = 0;
    std::uint32_t frames = 0;             // frames processed
    std::uint32_t overruns = 0;           // frame ticks missed because a frame took too long
    std::uint32_t max_frame_us = 0;       // longest frame (DWT; 0 where there is no cycle counter)
    std::uint32_t fusion_empty = 0;       // frames without a usable fused sample
    std::uint32_t nav_dropped = 0;        // fused samples the navigator refused
    std::uint32_t spi_errors = 0;         // SPI transfers that timed out
    std::uint32_t who_am_i_failures = 0;  // sum over the IMUs: WHO_AM_I != 0x71
    std::uint32_t mag_id_failures = 0;    // sum: AK8963 WIA != 0x48
    std::uint32_t imu_reinits = 0;        // sum: driver re-initialisations
    std::uint32_t imu_frames = 0;         // sum: good IMU bursts
    std::uint32_t tx_bytes = 0;           // bytes handed to the UART
    std::uint32_t tx_budget_frames = 0;   // frames whose byte budget ran out with bytes still queued
    std::uint32_t rx_errors = 0;          // UART overrun / framing / noise errors
};
inline constexpr std::size_t kLoopPayload = 14 * 4;  // 56

enum class StreamMode : std::uint8_t { Off = 0, Raw = 1, Pose = 2, Both = 3 };

struct CommandRecord {
    StreamMode mode = StreamMode::Both;
};
inline constexpr std::size_t kCommandPayload = 1;

// Host -> board: set the wearer identity kept in the board's config sector. Fixed size: the name
// is NUL-padded to 32 bytes and its length given (<= 31). The board checks every field and
// answers with an IdentityRecord carrying this command's sequence number and a status that names
// the refused field; a good one is written to flash before the answer.
struct SetIdentityRecord {
    std::uint16_t wearer_id = 0;  // 1..65535; 0 clears (then name empty and foot unknown)
    std::uint8_t foot = 0;        // Foot code: 0 unknown, 1 left, 2 right
    std::uint8_t can_node = 0;    // CAN node id 0..6 (0: the original ids, docs/protocol.md#can-node)
    std::uint8_t name_length = 0; // bytes of name used, <= 31
    char name[32] = {};
};
inline constexpr std::size_t kSetIdentityPayload = 2 + 1 + 1 + 1 + 32;  // 37
inline constexpr std::uint8_t kMaxCanNode = 6;

enum class IdentityStatus : std::uint8_t {
    Ok = 0,           // accepted and stored (or, in a 1 Hz record, nothing to report)
    BadWearerId = 1,  // 0 with a name or a foot
    BadFoot = 2,      // not 0, 1 or 2
    BadName = 3,      // longer than 31 bytes, a control byte or not UTF-8
    BadCanNode = 4,   // above kMaxCanNode
    FlashFailed = 5,  // the fields were good but the config sector did not take them (not kept)
};
const char* identity_status_text(IdentityStatus s);
// The field a refusal names ("wearer_id", "foot", "name", "can_node"; "flash" for FlashFailed).
const char* identity_status_field(IdentityStatus s);

// Where the identity in force came from.
enum class ConfigSource : std::uint8_t {
    Defaults = 0,   // nothing read yet (no config store)
    Flash = 1,      // the config sector, CRC good
    Blank = 2,      // the sector was erased: defaults (unknown wearer)
    Corrupt = 3,    // bad magic, version, length, CRC or field: defaults (unknown wearer)
    Unsaved = 4,    // set over the link, but the sector write failed: in force until reset
};
const char* config_source_text(ConfigSource s);

// Board -> host: the identity in force. command_seq is the SetIdentity it answers, 0xFFFF in
// the unsolicited ones (after each stream-command ack and with every health record).
struct IdentityRecord {
    std::uint16_t command_seq = 0xFFFF;
    IdentityStatus status = IdentityStatus::Ok;
    ConfigSource source = ConfigSource::Defaults;
    SetIdentityRecord fields{};  // the identity in force, laid out as in SetIdentity
};
inline constexpr std::size_t kIdentityPayload = 2 + 1 + 1 + kSetIdentityPayload;  // 41

enum class AckStatus : std::uint8_t { Ok = 0, BadCrc = 1, Malformed = 2, UnknownCommand = 3 };
struct AckRecord {
    std::uint16_t command_seq = 0;  // 0xFFFF when the command was too damaged to read it
    AckStatus status = AckStatus::Ok;
    StreamMode mode = StreamMode::Off;  // the mode now in force
};
inline constexpr std::size_t kAckPayload = 4;

// Payload size of a known type, 0 for an unknown one.
std::size_t payload_size(std::uint8_t type);

// ---- primitives --------------------------------------------------------------------------
std::uint16_t crc16(const std::uint8_t* data, std::size_t n, std::uint16_t crc = 0xFFFF);
// COBS-encodes n bytes into out (no delimiter); returns the encoded size or 0 when cap is short.
std::size_t cobs_encode(const std::uint8_t* in, std::size_t n, std::uint8_t* out, std::size_t cap);
// Decodes an encoded block (without its delimiter); returns the decoded size, or -1 when the
// block is malformed (a zero byte, a code past the end) or does not fit cap.
long cobs_decode(const std::uint8_t* in, std::size_t n, std::uint8_t* out, std::size_t cap);

// Frames a record: header + payload + CRC, COBS, delimiter. Returns the bytes written to out, or
// 0 when the payload is larger than kMaxPayload or out is too small (kMaxEncoded always fits).
std::size_t frame_record(std::uint8_t type, std::uint16_t seq, const std::uint8_t* payload, std::size_t n,
                         std::uint8_t* out, std::size_t cap);

// Typed payload codecs (little-endian, byte by byte). decode_* return false on a size mismatch.
void encode(const RawRecord& r, std::uint8_t* out);
void encode(const PoseRecord& r, std::uint8_t* out);
void encode(const StepRecord& r, std::uint8_t* out);
void encode(const HealthRecord& r, std::uint8_t* out);
void encode(const CommandRecord& r, std::uint8_t* out);
void encode(const AckRecord& r, std::uint8_t* out);
void encode(const LoopRecord& r, std::uint8_t* out);
void encode(const PoseFloorRecord& r, std::uint8_t* out);
void encode(const SetIdentityRecord& r, std::uint8_t* out);
void encode(const IdentityRecord& r, std::uint8_t* out);
bool decode(const std::uint8_t* in, std::size_t n, RawRecord& r);
bool decode(const std::uint8_t* in, std::size_t n, PoseRecord& r);
bool decode(const std::uint8_t* in, std::size_t n, StepRecord& r);
bool decode(const std::uint8_t* in, std::size_t n, HealthRecord& r);
bool decode(const std::uint8_t* in, std::size_t n, CommandRecord& r);
bool decode(const std::uint8_t* in, std::size_t n, AckRecord& r);
bool decode(const std::uint8_t* in, std::size_t n, LoopRecord& r);
bool decode(const std::uint8_t* in, std::size_t n, PoseFloorRecord& r);  // also reads a Pose payload
bool decode(const std::uint8_t* in, std::size_t n, SetIdentityRecord& r);
bool decode(const std::uint8_t* in, std::size_t n, IdentityRecord& r);

// Frames a typed record in one call (out needs kMaxEncoded bytes).
template <typename R> std::size_t frame(RecordType type, std::uint16_t seq, const R& r, std::uint8_t* out,
                                        std::size_t cap) {
    std::uint8_t payload[kMaxPayload];
    encode(r, payload);
    return frame_record(static_cast<std::uint8_t>(type), seq, payload, payload_size(static_cast<std::uint8_t>(type)),
                        out, cap);
}

// ---- streaming decoder -------------------------------------------------------------------
struct DecoderCounters {
    std::uint64_t bytes = 0;
    std::uint64_t records = 0;        // good records delivered
    std::uint64_t crc_errors = 0;
    std::uint64_t cobs_errors = 0;    // malformed COBS
    std::uint64_t short_records = 0;  // decoded to fewer bytes than header + CRC
    std::uint64_t bad_length = 0;     // known type, wrong payload size
    std::uint64_t unknown_type = 0;
    std::uint64_t oversize = 0;       // no delimiter within kMaxEncoded bytes
    std::uint64_t seq_gaps = 0;       // records missing according to the sequence numbers
    std::uint64_t skipped_bytes = 0;  // bytes thrown away: before the first delimiter, oversize
    std::uint64_t errors() const {
        return crc_errors + cobs_errors + short_records + bad_length + unknown_type + oversize;
    }
};

struct DecodedRecord {
    std::uint8_t type = 0;
    std::uint16_t seq = 0;
    const std::uint8_t* payload = nullptr;
    std::size_t size = 0;
};

class Decoder {
public:
    enum class Event : std::uint8_t {
        None,         // byte consumed, nothing complete yet
        Record,       // record() holds a good record (valid until the next feed)
        CrcError,
        CobsError,
        ShortRecord,
        BadLength,
        UnknownType,  // CRC good, type unknown; record() still holds it
        Oversize,
    };
    // synced = false: the first bytes up to the first delimiter are skipped (joined mid-stream).
    explicit Decoder(bool synced = true) : synced_(synced) {}

    Event feed(std::uint8_t byte);
    const DecodedRecord& record() const { return rec_; }
    const DecoderCounters& counters() const { return c_; }
    // Bytes of the record being received (0 between records).
    std::size_t partial_bytes() const { return overflow_ ? 0 : len_; }
    // Forget the partial record and the sequence history (after a reconnect); counters are kept.
    void reset(bool synced = false);

private:
    Event finish();

    std::uint8_t buf_[kMaxEncoded];
    std::uint8_t dec_[kMaxEncoded];
    std::size_t len_ = 0;
    bool synced_;
    bool overflow_ = false;
    bool have_seq_ = false;
    std::uint16_t last_seq_ = 0;
    DecodedRecord rec_{};
    DecoderCounters c_{};
};

const char* event_name(Decoder::Event e);

}  // namespace insole::protocol::link
