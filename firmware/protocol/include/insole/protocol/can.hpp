// The insole CAN protocol: classic 8-byte frames, 11-bit ids, little-endian signals.
// firmware/protocol/insole.dbc is the source of truth; the tables below restate it and
// tests/py/test_can_dbc.py fails when they differ in any message or signal attribute.
// Pure and freestanding: no heap, no exceptions, no I/O (runs on the board as on the host).
#pragma once

#include <cstddef>
#include <cstdint>

namespace insole::protocol::can {

inline constexpr std::uint8_t kProtocolVersion = 2;  // 2: node ids, INSOLE_FLOOR, INSOLE_IDENTITY

// One classic CAN frame as the protocol sees it (hal::CanFrame is converted at the edge so the
// protocol does not depend on the HAL).
struct Frame {
    std::uint32_t id = 0;
    bool extended = false;
    bool rtr = false;
    std::uint8_t dlc = 0;
    std::uint8_t data[8] = {};
};

struct SignalDef {
    const char* name;
    std::uint8_t start_bit;  // little-endian (Intel) start bit = bit position of the LSB
    std::uint8_t length;     // bits, 1..32
    bool is_signed;          // two's complement
    double scale;            // physical = raw * scale + offset
    double offset;
    double minimum;          // physical range = the raw range (values saturate there)
    double maximum;
    const char* unit;
};

struct MessageDef {
    std::uint32_t id;
    const char* name;
    std::uint8_t dlc;
    const SignalDef* signals;
    std::uint8_t signal_count;
};

// Message ids.
inline constexpr std::uint32_t kIdCommand = 0x100;
inline constexpr std::uint32_t kIdPosePos = 0x180;
inline constexpr std::uint32_t kIdPoseAtt = 0x181;
inline constexpr std::uint32_t kIdPoseVel = 0x182;
inline constexpr std::uint32_t kIdStep = 0x190;
inline constexpr std::uint32_t kIdHealth = 0x1A0;
inline constexpr std::uint32_t kIdBoardHealth = 0x1A1;
inline constexpr std::uint32_t kIdHeartbeat = 0x1F0;
inline constexpr std::uint32_t kIdFloor = 0x183;
inline constexpr std::uint32_t kIdIdentity = 0x1F1;

// CAN node id (docs/protocol.md#can-node): bits 8..10 of the frame id hold node + 1, so the ids
// above (node 0) are the original ones and node n (1..6) sends message 0x1XY as 0x(n+1)XY. The
// DBC lists node 0's ids; a receiver maps an id to (message, node) with split_id.
inline constexpr std::uint8_t kMaxNode = 6;
constexpr std::uint32_t node_id(std::uint32_t base_id, std::uint8_t node) {
    return (base_id & 0xFFu) | (static_cast<std::uint32_t>(node + 1u) << 8);
}
// true with (base, node) for an 11-bit id of the node scheme (bits 8..10 = 1..7).
constexpr bool split_id(std::uint32_t id, std::uint32_t& base, std::uint8_t& node) {
    const std::uint32_t field = (id >> 8) & 0x7u;
    if (id > 0x7FFu || field == 0) return false;
    base = (id & 0xFFu) | 0x100u;
    node = static_cast<std::uint8_t>(field - 1u);
    return true;
}

// Signal indices into each message's table (and into Decoded::values).
namespace cmd { enum : std::uint8_t { command, stream_mask, sequence, count }; }
namespace pose_pos { enum : std::uint8_t { pos_n, pos_e, pos_d, count }; }
namespace pose_att {
enum : std::uint8_t { roll, pitch, yaw, pose_seq, valid, stance, qsf, pos_saturated, vel_saturated, count };
}
namespace pose_vel { enum : std::uint8_t { vel_n, vel_e, vel_d, pose_seq, pos_sigma_h, count }; }
namespace step { enum : std::uint8_t { step_index, step_dx, step_dy, step_dz, step_dpsi, count }; }
namespace health {
enum : std::uint8_t {
    imu_alive, imu_fault, rejected_updates, variance_clamps, nonfinite_dropped, time_gaps,
    time_reversals, reorthonormalizations, count
};
}
namespace board_health {
enum : std::uint8_t { overruns, max_frame_us, fusion_empty, nav_dropped, can_tx_dropped, spi_errors, count };
}
namespace heartbeat {
enum : std::uint8_t { hb_seq, mode, protocol_version, stream_mask, cmd_ack, step_count, distance, count };
}
namespace floor_msg { enum : std::uint8_t { floor, floor_confidence, pose_seq, vertical_motion, count }; }
namespace identity { enum : std::uint8_t { wearer_id, foot, config_source, node, count }; }

inline constexpr SignalDef kCommandSignals[] = {
    {"command", 0, 8, false, 1.0, 0.0, 0.0, 3.0, ""},
    {"stream_mask", 8, 8, false, 1.0, 0.0, 0.0, 255.0, ""},
    {"sequence", 16, 8, false, 1.0, 0.0, 0.0, 255.0, ""},
};
inline constexpr SignalDef kPosePosSignals[] = {
    {"pos_n", 0, 24, true, 0.01, 0.0, -83886.08, 83886.07, "m"},
    {"pos_e", 24, 24, true, 0.01, 0.0, -83886.08, 83886.07, "m"},
    {"pos_d", 48, 16, true, 0.01, 0.0, -327.68, 327.67, "m"},
};
inline constexpr SignalDef kPoseAttSignals[] = {
    {"roll", 0, 16, true, 0.01, 0.0, -327.68, 327.67, "deg"},
    {"pitch", 16, 16, true, 0.01, 0.0, -327.68, 327.67, "deg"},
    {"yaw", 32, 16, true, 0.01, 0.0, -327.68, 327.67, "deg"},
    {"pose_seq", 48, 8, false, 1.0, 0.0, 0.0, 255.0, ""},
    {"valid", 56, 1, false, 1.0, 0.0, 0.0, 1.0, ""},
    {"stance", 57, 1, false, 1.0, 0.0, 0.0, 1.0, ""},
    {"qsf", 58, 1, false, 1.0, 0.0, 0.0, 1.0, ""},
    {"pos_saturated", 59, 1, false, 1.0, 0.0, 0.0, 1.0, ""},
    {"vel_saturated", 60, 1, false, 1.0, 0.0, 0.0, 1.0, ""},
};
inline constexpr SignalDef kPoseVelSignals[] = {
    {"vel_n", 0, 16, true, 0.001, 0.0, -32.768, 32.767, "m/s"},
    {"vel_e", 16, 16, true, 0.001, 0.0, -32.768, 32.767, "m/s"},
    {"vel_d", 32, 16, true, 0.001, 0.0, -32.768, 32.767, "m/s"},
    {"pose_seq", 48, 8, false, 1.0, 0.0, 0.0, 255.0, ""},
    {"pos_sigma_h", 56, 8, false, 0.05, 0.0, 0.0, 12.75, "m"},
};
inline constexpr SignalDef kStepSignals[] = {
    {"step_index", 0, 8, false, 1.0, 0.0, 0.0, 255.0, ""},
    {"step_dx", 8, 16, true, 0.001, 0.0, -32.768, 32.767, "m"},
    {"step_dy", 24, 16, true, 0.001, 0.0, -32.768, 32.767, "m"},
    {"step_dz", 40, 8, true, 0.01, 0.0, -1.28, 1.27, "m"},
    {"step_dpsi", 48, 16, true, 0.01, 0.0, -327.68, 327.67, "deg"},
};
inline constexpr SignalDef kHealthSignals[] = {
    {"imu_alive", 0, 8, false, 1.0, 0.0, 0.0, 255.0, ""},
    {"imu_fault", 8, 8, false, 1.0, 0.0, 0.0, 255.0, ""},
    {"rejected_updates", 16, 8, false, 1.0, 0.0, 0.0, 255.0, ""},
    {"variance_clamps", 24, 8, false, 1.0, 0.0, 0.0, 255.0, ""},
    {"nonfinite_dropped", 32, 8, false, 1.0, 0.0, 0.0, 255.0, ""},
    {"time_gaps", 40, 8, false, 1.0, 0.0, 0.0, 255.0, ""},
    {"time_reversals", 48, 8, false, 1.0, 0.0, 0.0, 255.0, ""},
    {"reorthonormalizations", 56, 8, false, 1.0, 0.0, 0.0, 255.0, ""},
};
inline constexpr SignalDef kBoardHealthSignals[] = {
    {"overruns", 0, 16, false, 1.0, 0.0, 0.0, 65535.0, ""},
    {"max_frame_us", 16, 16, false, 1.0, 0.0, 0.0, 65535.0, "us"},
    {"fusion_empty", 32, 8, false, 1.0, 0.0, 0.0, 255.0, ""},
    {"nav_dropped", 40, 8, false, 1.0, 0.0, 0.0, 255.0, ""},
    {"can_tx_dropped", 48, 8, false, 1.0, 0.0, 0.0, 255.0, ""},
    {"spi_errors", 56, 8, false, 1.0, 0.0, 0.0, 255.0, ""},
};
inline constexpr SignalDef kHeartbeatSignals[] = {
    {"hb_seq", 0, 8, false, 1.0, 0.0, 0.0, 255.0, ""},
    {"mode", 8, 4, false, 1.0, 0.0, 0.0, 15.0, ""},
    {"protocol_version", 12, 4, false, 1.0, 0.0, 0.0, 15.0, ""},
    {"stream_mask", 16, 8, false, 1.0, 0.0, 0.0, 255.0, ""},
    {"cmd_ack", 24, 8, false, 1.0, 0.0, 0.0, 255.0, ""},
    {"step_count", 32, 16, false, 1.0, 0.0, 0.0, 65535.0, ""},
    {"distance", 48, 16, false, 0.1, 0.0, 0.0, 6553.5, "m"},
};

inline constexpr SignalDef kFloorSignals[] = {
    {"floor", 0, 8, true, 1.0, 0.0, -128.0, 127.0, ""},
    {"floor_confidence", 8, 8, false, 0.005, 0.0, 0.0, 1.275, ""},
    {"pose_seq", 16, 8, false, 1.0, 0.0, 0.0, 255.0, ""},
    {"vertical_motion", 24, 1, false, 1.0, 0.0, 0.0, 1.0, ""},
};
inline constexpr SignalDef kIdentitySignals[] = {
    {"wearer_id", 0, 16, false, 1.0, 0.0, 0.0, 65535.0, ""},
    {"foot", 16, 2, false, 1.0, 0.0, 0.0, 3.0, ""},
    {"config_source", 18, 3, false, 1.0, 0.0, 0.0, 7.0, ""},
    {"node", 21, 3, false, 1.0, 0.0, 0.0, 7.0, ""},
};

template <std::size_t N> constexpr std::uint8_t count_of(const SignalDef (&)[N]) {
    return static_cast<std::uint8_t>(N);
}

inline constexpr MessageDef kMessages[] = {
    {kIdCommand, "INSOLE_CMD", 3, kCommandSignals, count_of(kCommandSignals)},
    {kIdPosePos, "INSOLE_POSE_POS", 8, kPosePosSignals, count_of(kPosePosSignals)},
    {kIdPoseAtt, "INSOLE_POSE_ATT", 8, kPoseAttSignals, count_of(kPoseAttSignals)},
    {kIdPoseVel, "INSOLE_POSE_VEL", 8, kPoseVelSignals, count_of(kPoseVelSignals)},
    {kIdStep, "INSOLE_STEP", 8, kStepSignals, count_of(kStepSignals)},
    {kIdHealth, "INSOLE_HEALTH", 8, kHealthSignals, count_of(kHealthSignals)},
    {kIdBoardHealth, "INSOLE_BOARD_HEALTH", 8, kBoardHealthSignals, count_of(kBoardHealthSignals)},
    {kIdHeartbeat, "INSOLE_HEARTBEAT", 8, kHeartbeatSignals, count_of(kHeartbeatSignals)},
    {kIdFloor, "INSOLE_FLOOR", 4, kFloorSignals, count_of(kFloorSignals)},
    {kIdIdentity, "INSOLE_IDENTITY", 4, kIdentitySignals, count_of(kIdentitySignals)},
};
inline constexpr std::size_t kMessageCount = sizeof(kMessages) / sizeof(kMessages[0]);
inline constexpr std::size_t kMaxSignals = 9;

static_assert(count_of(kCommandSignals) == cmd::count);
static_assert(count_of(kPosePosSignals) == pose_pos::count);
static_assert(count_of(kPoseAttSignals) == pose_att::count);
static_assert(count_of(kPoseVelSignals) == pose_vel::count);
static_assert(count_of(kStepSignals) == step::count);
static_assert(count_of(kHealthSignals) == health::count);
static_assert(count_of(kBoardHealthSignals) == board_health::count);
static_assert(count_of(kHeartbeatSignals) == heartbeat::count);
static_assert(count_of(kFloorSignals) == floor_msg::count);
static_assert(count_of(kIdentitySignals) == identity::count);

// nullptr for an id that is not ours (extended frames never are); any node's id finds its message.
const MessageDef* find_message(std::uint32_t id, bool extended = false);

// ---- signal level -------------------------------------------------------------------------

enum class EncodeStatus : std::uint8_t {
    Ok = 0,
    Saturated = 1,  // clipped to the signal's range
    NotFinite = 2,  // NaN/inf: raw 0 written
};

// Physical value -> raw, rounded to nearest, saturated to the raw range. Writes the bits.
EncodeStatus encode_signal(std::uint8_t* data, const SignalDef& sig, double value);
// Raw bits -> physical value.
double decode_signal(const std::uint8_t* data, const SignalDef& sig);
// Raw bit access (sign-extended when the signal is signed).
void put_raw(std::uint8_t* data, const SignalDef& sig, std::uint32_t raw);
std::int64_t get_raw(const std::uint8_t* data, const SignalDef& sig);

// ---- message level ------------------------------------------------------------------------

enum class DecodeStatus : std::uint8_t {
    Ok = 0,
    UnknownId = 1,  // not an insole message (counted, not an error)
    BadDlc = 2,     // our id with a length other than the DBC's: rejected
    Rtr = 3,        // remote request frames carry no data: rejected
};

struct Decoded {
    const MessageDef* message = nullptr;
    std::uint8_t node = 0;  // the sender's node id (bits 8..10 of the frame id, minus 1)
    double values[kMaxSignals] = {};  // physical values, indexed by the message's signal enum
};

struct DecodeCounters {
    std::uint32_t ok = 0;
    std::uint32_t unknown_id = 0;
    std::uint32_t bad_dlc = 0;
    std::uint32_t rtr = 0;
};

// Stateless decode of one frame.
DecodeStatus decode(const Frame& frame, Decoded& out);

// Decode with counters (a receiver's view of the bus).
class Decoder {
public:
    DecodeStatus decode(const Frame& frame, Decoded& out);
    const DecodeCounters& counters() const { return counters_; }

private:
    DecodeCounters counters_{};
};

// ---- typed values, board side -------------------------------------------------------------

enum class Command : std::uint8_t { Nop = 0, SetStreamMode = 1, ResetNavigation = 2, ZeroPosition = 3 };

namespace stream {
inline constexpr std::uint8_t kPose = 1u << 0;
inline constexpr std::uint8_t kStep = 1u << 1;
inline constexpr std::uint8_t kHealth = 1u << 2;
inline constexpr std::uint8_t kDefault = kPose | kStep | kHealth;
}  // namespace stream

struct PoseValues {
    double pos_ned_m[3] = {0, 0, 0};
    double vel_ned_mps[3] = {0, 0, 0};
    double roll_rad = 0, pitch_rad = 0, yaw_rad = 0;
    double pos_sigma_h_m = 0;  // sqrt(P_nn + P_ee)
    bool valid = false;
    bool stance = false;
    bool qsf = false;
};

struct FloorValues {
    int floor = 0;                  // saturates to -128..127
    double floor_confidence = 0.0;  // 0..1 (NaN -> 0)
    bool vertical_motion = false;
};

struct IdentityValues {
    std::uint16_t wearer_id = 0;
    std::uint8_t foot = 0;           // protocol::Foot code
    std::uint8_t config_source = 0;  // link::ConfigSource code
    std::uint8_t node = 0;           // the node id the board was given (also in the frame id)
};

struct StepValues {
    std::uint32_t index = 0;
    double dp_ned_m[3] = {0, 0, 0};
    double dyaw_rad = 0;
};

struct HealthValues {
    std::uint8_t imu_alive = 0, imu_fault = 0;
    std::uint32_t rejected_updates = 0, variance_clamps = 0, nonfinite_dropped = 0, time_gaps = 0,
                  time_reversals = 0, reorthonormalizations = 0;
};

// The board's frame loop (not the navigator's): firmware/app.
struct BoardHealthValues {
    std::uint32_t overruns = 0, max_frame_us = 0, fusion_empty = 0, nav_dropped = 0,
                  can_tx_dropped = 0, spi_errors = 0;
};

struct HeartbeatValues {
    std::uint8_t mode = 0;  // 0 aligning, 1 navigating
    std::uint8_t stream_mask = stream::kDefault;
    std::uint8_t cmd_ack = 0;
    std::uint32_t step_count = 0;
    double distance_m = 0;
};

struct CommandValues {
    Command command = Command::Nop;
    std::uint8_t stream_mask = 0;
    std::uint8_t sequence = 0;
};

// Angle in rad -> degrees wrapped to [-180, 180).
double wrap_deg(double rad);

// Pose epoch: POSE_POS, POSE_ATT, POSE_VEL (in this order) into out[0..2]; pose_seq tags them.
void encode_pose(const PoseValues& v, std::uint8_t pose_seq, Frame out[3]);
Frame encode_step(const StepValues& v);
Frame encode_floor(const FloorValues& v, std::uint8_t pose_seq);
Frame encode_identity(const IdentityValues& v);
// The floor confidence as the frame carries it (raw counts of 0.005), for change detection.
std::uint8_t floor_confidence_raw(double c);
Frame encode_health(const HealthValues& v);
Frame encode_board_health(const BoardHealthValues& v);
Frame encode_heartbeat(const HeartbeatValues& v, std::uint8_t hb_seq);
Frame encode_command(const CommandValues& v);
// Board side: a received frame -> command. false when it is not a well-formed command frame or
// not addressed to `node` (INSOLE_CMD at node_id(kIdCommand, node)).
bool decode_command(const Frame& frame, CommandValues& out, std::uint8_t node = 0);

}  // namespace insole::protocol::can
