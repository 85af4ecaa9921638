// Test helper: writes a candump log of the CAN stream of a synthetic walk (pose, step, health,
// heartbeat frames from can::Streamer, plus one command and one foreign frame) and, line by line,
// the source values each frame was encoded from (JSON lines) so a client decoding the log against
// insole.dbc can be checked. `--table` prints the C++ signal tables as JSON for the DBC check.
#include "insole/protocol/can.hpp"
#include "insole/protocol/candump.hpp"
#include "insole/nav/angles.hpp"
#include "insole/protocol/streamer.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

namespace can = insole::protocol::can;
namespace nav = insole::nav;

namespace {

using nav::kPi;
constexpr double kDeg = 180.0 / kPi;

std::string num(double v) {
    if (!std::isfinite(v)) return "null";
    char b[40];
    std::snprintf(b, sizeof b, "%.17g", v);
    return b;
}

std::string esc(const char* s) { return std::string("\"") + s + "\""; }

void print_table() {
    std::cout << "{\"protocol_version\": " << int(can::kProtocolVersion) << ", \"messages\": [\n";
    for (std::size_t m = 0; m < can::kMessageCount; ++m) {
        const auto& md = can::kMessages[m];
        std::cout << " {\"id\": " << md.id << ", \"name\": " << esc(md.name) << ", \"dlc\": " << int(md.dlc)
                  << ", \"signals\": [";
        for (std::uint8_t i = 0; i < md.signal_count; ++i) {
            const auto& s = md.signals[i];
            std::cout << (i ? ", " : "") << "{\"name\": " << esc(s.name) << ", \"start\": " << int(s.start_bit)
                      << ", \"length\": " << int(s.length) << ", \"signed\": " << (s.is_signed ? "true" : "false")
                      << ", \"scale\": " << num(s.scale) << ", \"offset\": " << num(s.offset)
                      << ", \"min\": " << num(s.minimum) << ", \"max\": " << num(s.maximum)
                      << ", \"unit\": " << esc(s.unit) << "}";
        }
        std::cout << "]}" << (m + 1 < can::kMessageCount ? "," : "") << "\n";
    }
    std::cout << "]}\n";
}

struct Walk {
    double radius = 5.0, stride = 1.3;  // m, m per 1 s gait cycle (stance 0.4 s, swing 0.6 s)

    void at(double t, nav::NavOutput<double>& o) const {
        const double cycle = std::floor(t), phase = t - cycle;
        const double u = phase < 0.4 ? 0.0 : (phase - 0.4) / 0.6;
        const double sm = u * u * (3.0 - 2.0 * u);
        const double s = stride * (cycle + sm), psi = s / radius;
        o.pos = {radius * std::sin(psi), radius * (1.0 - std::cos(psi)), -0.08 * std::sin(kPi * u)};
        const double ds = stride * 6.0 * u * (1.0 - u) / 0.6;  // d(sm)/dt * stride
        o.vel = {ds * std::cos(psi), ds * std::sin(psi), -0.08 * kPi * std::cos(kPi * u) / 0.6 * (u > 0.0 ? 1.0 : 0.0)};
        o.euler = {0.03 * std::sin(t), 0.6 * std::sin(2.0 * kPi * u), psi};  // yaw keeps growing: wraps
        o.stance = phase < 0.4;
        o.qsf = o.stance && (static_cast<long>(cycle) % 3 == 0);
        o.mode = t < 1.0 ? nav::NavMode::Aligning : nav::NavMode::Navigating;
        for (int i = 0; i < 15; ++i) o.p_diag[i] = 1e-4 + 2e-4 * t;
        o.distance = s;
    }
};

struct Out {
    can::Streamer streamer;
    insole::protocol::CandumpWriter log;
    std::ofstream expect;
    int pose_seq = 0, hb_seq = 0;
    std::size_t line = 0;

    Out(const std::string& log_path, const std::string& exp_path) : log(log_path, "can0", 1700000000000000), expect(exp_path) {
        if (!expect) throw std::runtime_error("cannot create " + exp_path);
    }

    void emit(const can::Frame& f, std::int64_t t_us, const std::string& src) {
        log.write(f, t_us);
        expect << "{\"line\": " << ++line << ", \"id\": " << f.id << ", \"extended\": " << (f.extended ? "true" : "false")
               << ", \"t_us\": " << t_us << ", \"src\": {" << src << "}}\n";
    }

    void output(const nav::NavOutput<double>& o, const can::HealthValues& h) {
        can::Frame frames[can::Streamer::kMaxFramesPerOutput];
        const std::size_t n = streamer.on_output(o, h, frames, can::Streamer::kMaxFramesPerOutput);
        for (std::size_t i = 0; i < n; ++i) {
            const auto& f = frames[i];
            std::ostringstream s;
            if (f.id == can::kIdPosePos) {
                s << "\"pos_n\": " << num(o.pos[0]) << ", \"pos_e\": " << num(o.pos[1]) << ", \"pos_d\": " << num(o.pos[2]);
            } else if (f.id == can::kIdPoseAtt) {
                s << "\"roll\": " << num(o.euler[0] * kDeg) << ", \"pitch\": " << num(o.euler[1] * kDeg)
                  << ", \"yaw\": " << num(o.euler[2] * kDeg) << ", \"pose_seq\": " << (pose_seq % 256)
                  << ", \"valid\": " << (o.mode == nav::NavMode::Navigating) << ", \"stance\": " << o.stance
                  << ", \"qsf\": " << o.qsf;
            } else if (f.id == can::kIdPoseVel) {
                s << "\"vel_n\": " << num(o.vel[0]) << ", \"vel_e\": " << num(o.vel[1]) << ", \"vel_d\": " << num(o.vel[2])
                  << ", \"pose_seq\": " << (pose_seq % 256)
                  << ", \"pos_var_h\": " << num(o.p_diag[nav::State::pos.idx] + o.p_diag[nav::State::pos.idx + 1]);
                ++pose_seq;
            } else if (f.id == can::kIdStep) {
                s << "\"step_index\": " << o.step.index << ", \"step_dx\": " << num(o.step.dp[0])
                  << ", \"step_dy\": " << num(o.step.dp[1]) << ", \"step_dz\": " << num(o.step.dp[2])
                  << ", \"step_dpsi\": " << num(o.step.dyaw * kDeg);
            } else if (f.id == can::kIdHealth) {
                s << "\"imu_alive\": " << int(h.imu_alive) << ", \"imu_fault\": " << int(h.imu_fault)
                  << ", \"rejected_updates\": " << h.rejected_updates << ", \"variance_clamps\": " << h.variance_clamps
                  << ", \"nonfinite_dropped\": " << h.nonfinite_dropped << ", \"time_gaps\": " << h.time_gaps
                  << ", \"time_reversals\": " << h.time_reversals
                  << ", \"reorthonormalizations\": " << h.reorthonormalizations;
            } else if (f.id == can::kIdHeartbeat) {
                s << "\"hb_seq\": " << (hb_seq++ % 256) << ", \"mode\": " << int(o.mode) << ", \"protocol_version\": " << int(can::kProtocolVersion)
                  << ", \"stream_mask\": " << int(streamer.stream_mask()) << ", \"step_count\": " << o.step_count
                  << ", \"distance\": " << num(o.distance);
            } else if (f.id == can::kIdFloor) {
                s << "\"floor\": " << o.floor << ", \"floor_confidence\": " << num(o.floor_confidence)
                  << ", \"pose_seq\": " << ((pose_seq - 1) % 256) << ", \"vertical_motion\": " << o.vertical_motion;
            } else if (f.id == can::kIdIdentity) {
                s << "\"wearer_id\": 0, \"foot\": 0, \"config_source\": 0, \"node\": 0";
            }
            emit(f, o.t_us, s.str());
        }
    }
};

int usage(std::ostream& out = std::cerr, int code = 2) {
    out << "usage: insole_can_testlog --table\n"
           "       insole_can_testlog OUT.log EXPECTED.jsonl [--seconds S]\n";
    return code;
}

}  // namespace

int main(int argc, char** argv) {
    if (argc == 2 && (std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h")) return usage(std::cout, 0);
    if (argc == 2 && std::string(argv[1]) == "--table") {
        print_table();
        return 0;
    }
    if (argc != 3 && argc != 5) return usage();
    double seconds = 30.0;
    if (argc == 5) {
        if (std::string(argv[3]) != "--seconds") return usage();
        seconds = std::atof(argv[4]);
        if (!(seconds > 0.0 && seconds < 3600.0)) return usage();
    }
    try {
        Out out(argv[1], argv[2]);
        const Walk walk;
        nav::NavOutput<double> o, prev_stance;
        bool was_stance = false, have_prev = false;
        std::uint32_t steps = 0;
        can::HealthValues health;
        health.imu_alive = 0xFF;
        health.imu_fault = 0x04;
        const std::int64_t dt_us = 2500;  // 400 Hz navigator outputs
        for (std::int64_t t_us = 0; t_us <= static_cast<std::int64_t>(seconds * 1e6); t_us += dt_us) {
            o.t_us = t_us;
            walk.at(static_cast<double>(t_us) * 1e-6, o);
            o.floor = static_cast<std::int16_t>(t_us / 7000000 - 1);  // -1, 0, 1, ...: a frame per change
            o.floor_confidence = 0.6 + 0.1 * static_cast<double>(t_us / 7000000 % 3);
            o.step_event = false;
            if (o.stance && !was_stance) {
                if (have_prev) {
                    o.step_event = true;
                    o.step.index = ++steps;
                    o.step.t_us = t_us;
                    o.step.dp = o.pos - prev_stance.pos;
                    o.step.dyaw = o.euler[2] - prev_stance.euler[2];
                }
                prev_stance = o;
                have_prev = true;
            }
            was_stance = o.stance;
            o.step_count = steps;
            health.rejected_updates = static_cast<std::uint32_t>(t_us / 1000000);
            out.output(o, health);
            if (t_us == 5000000) {  // the host changes nothing but asks: a command, and a foreign node
                can::CommandValues c;
                c.command = can::Command::SetStreamMode;
                c.stream_mask = can::stream::kDefault;
                c.sequence = 7;
                const can::Frame cf = can::encode_command(c);
                can::CommandValues accepted;
                out.streamer.on_frame(cf, accepted);
                out.emit(cf, t_us, "\"command\": 1, \"stream_mask\": 7, \"sequence\": 7");
                can::Frame foreign;
                foreign.id = 0x7FF;
                foreign.dlc = 2;
                foreign.data[0] = 0xAB;
                out.emit(foreign, t_us, "\"foreign\": true");
            }
        }
        // Out-of-range and non-finite epochs: saturation, wrap and validity as documented.
        const double nan = std::numeric_limits<double>::quiet_NaN();
        const double extreme[][7] = {
            // pos n, e, d, vel n, yaw rad, var, distance
            {1e6, -2e5, -500.0, 40.0, 7.0, 400.0, 7000.0},
            {-83886.071, 83886.07, 327.674, -32.7675, -7.0, -1.0, 10.0},
            {nan, 1.0, 2.0, nan, 0.5, nan, 10.0},
        };
        std::int64_t t_us = static_cast<std::int64_t>(seconds * 1e6) + 1000000;
        for (const auto& e : extreme) {
            o.t_us = t_us;
            o.pos = {e[0], e[1], e[2]};
            o.vel = {e[3], 0.0, 0.0};
            o.euler[2] = e[4];
            for (int i = 0; i < 15; ++i) o.p_diag[i] = e[5];
            o.distance = e[6];
            o.step_event = true;
            o.step.index = 300;  // wraps to 44
            o.step.dp = {40.0, -40.0, 2.0};
            o.step.dyaw = -4.0;
            o.step_count = 70000;
            health.rejected_updates = 1000;
            health.variance_clamps = 256;
            out.output(o, health);
            t_us += 1000000;
        }
        out.log.close();
        std::cerr << "insole_can_testlog: " << out.log.frames() << " frames\n";
    } catch (const std::exception& e) {
        std::cerr << "insole_can_testlog: error: " << e.what() << "\n";
        return 3;
    }
    return 0;
}
