// `insole can2lcm`: the board's CAN stream (SocketCAN interface or candump log) decoded with the
// protocol codec and republished on LCM as pose_t / step_t / health_t.
#include "cli.hpp"
#include "commands.hpp"
#include "lcm_publisher.hpp"
#include "replay_driver.hpp"

#include "hal/linux/socketcan.hpp"
#include "insole/protocol/can.hpp"
#include "insole/protocol/channels.hpp"
#include "insole/protocol/candump.hpp"
#include "insole/nav/angles.hpp"

#include <lcm/lcm-cpp.hpp>

#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <variant>
#include <vector>
#include <thread>

namespace insole::cli {
namespace {

const char kHelp[] = R"(usage: insole can2lcm (--iface IFACE | --candump FILE) [--lcm URL] [--speed X] [--duration S]

Bridge the insole CAN protocol (firmware/protocol/insole.dbc) to LCM:
  POSE_POS + POSE_ATT + POSE_VEL of one pose_seq -> INSOLE_POSE (pose_t)
  STEP                                         -> INSOLE_STEP   (step_t; cov, psi0, step frame 0: not on CAN)
  HEALTH (+ HEARTBEAT for mode)                -> INSOLE_HEALTH (health_t)
  FLOOR                                        -> pose_t.floor / floor_confidence of the
                                                  following poses (0 / 0 before the first)
  IDENTITY                                     -> the node's wearer and foot: its channels
Node ids (docs/protocol.md#can-node): each node's frames (bits 8..10 of the frame id) are bridged
on their own, on that node's wearer's channels (INSOLE_POSE/<id>/<L|R|U>) from its
INSOLE_IDENTITY frames; a node's messages wait (up to 2 s of its frames) for its first identity
frame, then go out anonymous (bare channels). An older board (node 0, no identity frames: a log
made before node ids) reads as before. --wearer/--foot override the identity of every node.
pose_t resolution is the CAN one: position 0.01 m, velocity 0.001 m/s, roll/pitch/yaw 0.01 deg
(yaw wrapped to [-180, 180) deg); the quaternion is rebuilt from roll/pitch/yaw; cov_diag holds
sigma_h^2 / 2 in north and east (0.05 m steps of sigma_h) and NaN elsewhere; step_count and
distance_m come from the latest HEARTBEAT (0 before the first). t_us is the frame timestamp as
in the log (SocketCAN: kernel receive time).

  --iface IFACE    SocketCAN interface (can0, vcan0); until --duration or SIGINT
  --candump FILE   candump -l log; malformed lines are skipped and named by line number
  --lcm URL        bus (default udpm://239.255.76.67:7667?ttl=0)
  --speed X        candump pacing on its timestamps: 1 real time (default), 0 as fast as possible
  --duration S     --iface: stop after S seconds (default: until SIGINT)

Frames with ids that are not insole messages are counted. Exit 3 when the log had malformed lines.
)";

constexpr double kDeg = nav::kPi / 180.0;

volatile std::sig_atomic_t g_stop = 0;
extern "C" void on_stop(int) { g_stop = 1; }

// One node's frames -> its LCM messages, held until its identity is known.
class Bridge {
public:
    static constexpr std::int64_t kWaitIdentityUs = 2'000'000;

    // fixed: the host's --wearer (never replaced by the node's frames).
    Bridge(LcmPublisher& pub, const std::optional<protocol::WearerIdentity>& fixed) : pub_(pub) {
        if (fixed) {
            pub_.set_identity(*fixed);
            fixed_ = true;
            known_ = true;
        }
    }

    void on_frame(const protocol::can::Decoded& d, std::int64_t t_us) {
        namespace can = protocol::can;
        const double* v = d.values;
        if (!known_) {
            if (first_us_ < 0) first_us_ = t_us;
            if (t_us - first_us_ > kWaitIdentityUs) release();
        }
        if (d.message->id != can::kIdFloor && d.message->id != can::kIdIdentity) flush_pose();
        switch (d.message->id) {
        case can::kIdPosePos:
            have_pos_ = true;
            have_att_ = false;
            pose_ = insole::pose_t{};
            pose_.t_us = t_us;
            for (int i = 0; i < 3; ++i) pose_.position[i] = v[i];
            break;
        case can::kIdPoseAtt:
            if (!have_pos_) {
                ++incomplete_;
                break;
            }
            have_att_ = true;
            att_seq_ = static_cast<int>(v[can::pose_att::pose_seq]);
            pose_.euler[0] = v[can::pose_att::roll] * kDeg;
            pose_.euler[1] = v[can::pose_att::pitch] * kDeg;
            pose_.euler[2] = v[can::pose_att::yaw] * kDeg;
            pose_.stance = v[can::pose_att::stance] != 0.0;
            pose_.qsf = v[can::pose_att::qsf] != 0.0;
            break;
        case can::kIdPoseVel: {
            if (!have_pos_ || !have_att_ || static_cast<int>(v[can::pose_vel::pose_seq]) != att_seq_) {
                ++incomplete_;
                have_pos_ = have_att_ = false;
                break;
            }
            for (int i = 0; i < 3; ++i) pose_.velocity[i] = v[can::pose_vel::vel_n + i];
            finish_pose(v[can::pose_vel::pos_sigma_h]);
            pending_pose_ = true;  // published with this epoch's FLOOR frame or at the next frame
            have_pos_ = have_att_ = false;
            return;
        }
        case can::kIdFloor:
            floor_ = static_cast<std::int16_t>(v[can::floor_msg::floor]);
            floor_confidence_ = static_cast<float>(v[can::floor_msg::floor_confidence]);
            if (pending_pose_ && static_cast<int>(v[can::floor_msg::pose_seq]) == att_seq_) {
                pose_.floor = floor_;
                pose_.floor_confidence = floor_confidence_;
            }
            flush_pose();
            return;
        case can::kIdIdentity: {
            flush_pose();
            if (fixed_) break;
            protocol::WearerIdentity w;
            w.id = static_cast<std::uint16_t>(v[can::identity::wearer_id]);
            if (!protocol::foot_from_code(static_cast<std::uint8_t>(v[can::identity::foot]), w.foot))
                w.foot = protocol::Foot::Unknown;
            const protocol::WearerIdentity& cur = pub_.identity();
            if (!known_ || cur.id != w.id || cur.foot != w.foot) {
                // The name is not on CAN: keep the one we had for the same id.
                if (cur.id == w.id) protocol::set_name(w, cur.name, cur.name_length());
                pub_.set_identity(w);
                std::fprintf(stderr, "insole can2lcm: node %u is wearer %u foot %c: %s\n", static_cast<unsigned>(d.node),
                             static_cast<unsigned>(w.id), protocol::foot_letter(w.foot),
                             channel_for(protocol::channel::kPose, w).c_str());
            }
            release();
            return;
        }
        case can::kIdStep: {
            insole::step_t s{};
            s.t_us = t_us;
            s.index = static_cast<std::int32_t>(v[can::step::step_index]);
            s.dx = v[can::step::step_dx];
            s.dy = v[can::step::step_dy];
            s.dz = v[can::step::step_dz];
            s.dpsi = v[can::step::step_dpsi] * kDeg;
            s.floor = floor_;
            s.floor_confidence = floor_confidence_;
            emit(s);
            break;
        }
        case can::kIdHealth: {
            insole::health_t h{};
            h.t_us = t_us;
            h.battery_pct = -1;  // not on the bus
            h.zupt_updates = -1;  // not on the bus
            h.updates_rejected_negative_variance = static_cast<std::int64_t>(v[can::health::rejected_updates]);
            h.variance_clamped_floor = static_cast<std::int64_t>(v[can::health::variance_clamps]);  // floor + ceiling
            h.variance_clamped_ceiling = 0;
            h.nonfinite_inputs_dropped = static_cast<std::int64_t>(v[can::health::nonfinite_dropped]);
            h.time_gaps = static_cast<std::int64_t>(v[can::health::time_gaps]);
            h.time_reversals = static_cast<std::int64_t>(v[can::health::time_reversals]);
            h.reorthonormalizations = static_cast<std::int64_t>(v[can::health::reorthonormalizations]);
            h.imu_alive = static_cast<std::int8_t>(static_cast<int>(v[can::health::imu_alive]));
            h.imu_fault = static_cast<std::int8_t>(static_cast<int>(v[can::health::imu_fault]));
            h.mode = mode_;
            mark_heading_aid_not_carried(h);
            emit(h);
            break;
        }
        case can::kIdHeartbeat:
            mode_ = static_cast<std::int8_t>(v[can::heartbeat::mode]);
            step_count_ = static_cast<std::int32_t>(v[can::heartbeat::step_count]);
            distance_m_ = v[can::heartbeat::distance];
            break;
        default:
            break;  // commands: not republished
        }
    }

    std::uint64_t incomplete() const { return incomplete_; }
    // End of input: the last pose and whatever still waits for an identity go out.
    void finish() {
        flush_pose();
        release();
    }

private:
    void flush_pose() {
        if (!pending_pose_) return;
        pending_pose_ = false;
        if (pose_.floor_confidence == 0.0f && floor_confidence_ != 0.0f) {  // no FLOOR in this epoch
            pose_.floor = floor_;
            pose_.floor_confidence = floor_confidence_;
        }
        emit(pose_);
    }
    template <typename M> void emit(const M& m) {
        if (known_) publish(m);
        else held_.emplace_back(m);
    }
    void publish(const insole::pose_t& m) { pub_.publish_pose(m); }
    void publish(const insole::step_t& m) { pub_.publish_step(m); }
    void publish(const insole::health_t& m) { pub_.publish_health(m); }
    void release() {
        known_ = true;
        for (const auto& h : held_) std::visit([this](const auto& m) { publish(m); }, h);
        held_.clear();
    }

    void finish_pose(double sigma_h) {
        const double r = pose_.euler[0], p = pose_.euler[1], y = pose_.euler[2];
        const double cr = std::cos(r / 2), sr = std::sin(r / 2), cp = std::cos(p / 2), sp = std::sin(p / 2),
                     cy = std::cos(y / 2), sy = std::sin(y / 2);
        pose_.quaternion[0] = cr * cp * cy + sr * sp * sy;
        pose_.quaternion[1] = sr * cp * cy - cr * sp * sy;
        pose_.quaternion[2] = cr * sp * cy + sr * cp * sy;
        pose_.quaternion[3] = cr * cp * sy - sr * sp * cy;
        for (double& c : pose_.cov_diag) c = std::numeric_limits<double>::quiet_NaN();
        pose_.cov_diag[3] = pose_.cov_diag[4] = 0.5 * sigma_h * sigma_h;  // state_layout: pos at 3..5
        pose_.step_count = step_count_;
        pose_.distance_m = distance_m_;
    }

    LcmPublisher& pub_;
    bool fixed_ = false, known_ = false, pending_pose_ = false;
    std::int64_t first_us_ = -1;
    std::vector<std::variant<insole::pose_t, insole::step_t, insole::health_t>> held_;
    std::int16_t floor_ = 0;
    float floor_confidence_ = 0.0f;
    insole::pose_t pose_{};
    bool have_pos_ = false, have_att_ = false;
    int att_seq_ = -1;
    std::int8_t mode_ = 0;
    std::int32_t step_count_ = 0;
    double distance_m_ = 0.0;
    std::uint64_t incomplete_ = 0;
};

// Every node on the bus: a Bridge and a publisher each, on one LCM instance.
class Bus {
public:
    Bus(const std::string& url, std::optional<protocol::WearerIdentity> fixed) : lcm_(open_lcm(url)), fixed_(fixed) {}

    void on_frame(const protocol::can::Frame& f, std::int64_t t_us) {
        protocol::can::Decoded d;
        if (decoder_.decode(f, d) != protocol::can::DecodeStatus::Ok) return;
        if (d.message->id == protocol::can::kIdCommand) return;  // host commands: not republished
        Node& n = nodes_[d.node];
        if (!n.bridge) {
            n.pub = std::make_unique<LcmPublisher>(*lcm_);
            n.bridge = std::make_unique<Bridge>(*n.pub, fixed_);
        }
        n.bridge->on_frame(d, t_us);
    }
    void finish() {
        for (auto& [id, n] : nodes_) n.bridge->finish();
    }
    std::string counts_text() const {
        const auto& c = decoder_.counters();
        std::uint64_t incomplete = 0;
        for (const auto& [id, n] : nodes_) incomplete += n.bridge->incomplete();
        return std::to_string(c.ok) + " insole frames from " + std::to_string(nodes_.size()) + " node(s), " +
               std::to_string(c.unknown_id) + " unknown ids, " + std::to_string(c.bad_dlc) + " bad length, " +
               std::to_string(c.rtr) + " remote, " + std::to_string(incomplete) + " incomplete pose epochs";
    }
    std::string summary() const {
        std::string s;
        for (const auto& [id, n] : nodes_) {
            if (!s.empty()) s += "; ";
            s += "node " + std::to_string(id) + " (" + channel_for(protocol::channel::kPose, n.pub->identity()) +
                 "): " + n.pub->summary();
        }
        return s.empty() ? "nothing" : s;
    }

private:
    struct Node {
        std::unique_ptr<LcmPublisher> pub;
        std::unique_ptr<Bridge> bridge;
    };
    std::unique_ptr<lcm::LCM> lcm_;
    std::optional<protocol::WearerIdentity> fixed_;
    protocol::can::Decoder decoder_;
    std::map<std::uint8_t, Node> nodes_;
};

int from_candump(const std::string& path, double speed, Bus& bridge) {
    protocol::CandumpReader reader(path);
    Pacer pacer(speed);
    protocol::CandumpRecord rec;
    while (reader.next(rec)) {
        pacer.wait(rec.t_us);
        bridge.on_frame(rec.frame, rec.t_us);
    }
    bridge.finish();
    for (const auto& issue : reader.issues())
        std::fprintf(stderr, "insole can2lcm: warning: %s:%zu: %s (line skipped)\n", path.c_str(), issue.line,
                     issue.message.c_str());
    if (reader.malformed() > reader.issues().size())
        std::fprintf(stderr, "insole can2lcm: warning: ... and %zu more malformed lines\n",
                     reader.malformed() - reader.issues().size());
    std::fprintf(stderr, "insole can2lcm: %s: %zu lines, %zu frames, %zu malformed lines; %s; published %s\n",
                 path.c_str(), reader.lines(), reader.records(), reader.malformed(), bridge.counts_text().c_str(),
                 bridge.summary().c_str());
    return reader.malformed() ? cli::kExitDamaged : cli::kExitOk;
}

int from_iface(const std::string& iface, double duration, Bus& bridge) {
    hal::linux_can::SocketCan bus;
    const hal::Status st = bus.open(iface.c_str());
    if (st != hal::Status::Ok) {
        const int e = bus.errno_value();
        std::string why = std::string(hal::to_string(st)) + (e ? std::string(": ") + std::strerror(e) : "");
        if (st == hal::Status::NotSupported)
            why += " (this kernel has no SocketCAN protocol family: load the can/can_raw modules, or bridge a "
                   "candump log with --candump FILE)";
        throw std::runtime_error("cannot open CAN interface '" + iface + "': " + why);
    }
    g_stop = 0;
    std::signal(SIGINT, on_stop);
    std::signal(SIGTERM, on_stop);
    const auto t0 = std::chrono::steady_clock::now();
    std::uint64_t frames = 0;
    while (!g_stop &&
           (duration <= 0.0 || std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() < duration)) {
        hal::CanFrame hf;
        const hal::Status r = bus.receive(hf);
        if (r == hal::Status::WouldBlock) {
            std::this_thread::sleep_for(std::chrono::milliseconds(1));
            continue;
        }
        if (r != hal::Status::Ok) throw std::runtime_error("CAN receive on '" + iface + "' failed: " + hal::to_string(r));
        protocol::can::Frame f;
        f.id = hf.id;
        f.extended = hf.extended;
        f.rtr = hf.rtr;
        f.dlc = hf.dlc;
        std::memcpy(f.data, hf.data, sizeof(f.data));
        ++frames;
        bridge.on_frame(f, static_cast<std::int64_t>(hf.timestamp_us));
    }
    bridge.finish();
    std::signal(SIGINT, SIG_DFL);
    std::signal(SIGTERM, SIG_DFL);
    std::fprintf(stderr, "insole can2lcm: %s: %llu frames; %s; published %s\n", iface.c_str(),
                 static_cast<unsigned long long>(frames), bridge.counts_text().c_str(), bridge.summary().c_str());
    return cli::kExitOk;
}

}  // namespace

int run_can2lcm(const Args& argv_in) {
    const Args argv = normalize_lcm_option(argv_in);
    const cli::ParsedArgs args = cli::parse_args(
        argv, {{"--iface", true}, {"--candump", true}, {"--lcm", true}, {"--speed", true}, {"--duration", true},
               kWearerOption, kFootOption});
    if (args.help) {
        std::fputs(kHelp, stdout);
        std::fputs(kIdentityHelp, stdout);
        return cli::kExitOk;
    }
    cli::expect_positionals(args, 0, "");
    const auto iface = args.value("--iface");
    const auto file = args.value("--candump");
    if (!iface == !file) throw cli::UsageError("give exactly one of --iface IFACE and --candump FILE");
    const double speed = parse_speed(args.value("--speed"), 1.0);
    const double duration = args.number("--duration", 0.0);
    if (duration < 0.0) throw cli::UsageError("--duration must be >= 0");
    std::optional<protocol::WearerIdentity> fixed;
    if (args.value("--wearer")) fixed = identity_from_args(args);
    else identity_from_args(args);  // --foot without --wearer: refused there
    Bus bus(args.value("--lcm").value_or(kDefaultLcmUrl), fixed);
    return file ? from_candump(*file, speed, bus) : from_iface(*iface, duration, bus);
}

}  // namespace insole::cli
