// Host side of the QEMU replay: makes the firmware's IMU record file, runs the host
// Navigator<float> on it (the reference), and compares two pose files.
//
//   insole_replay_ref make  -o imu.bin [--seconds 60] [--seed 1] | --recording rec.lcm
//   insole_replay_ref run   imu.bin -o ref_pose.bin [--candump ref.candump] [--floors F.csv] [--serial S.bin]
//       --floors: the navigator's floor estimate of every output (t_us,floor,floor_confidence);
//       --serial: the board's serial pose stream of the same run (framed PoseFloor records, one
//       every 8th output as the heel and QEMU stream images send them), for the end-to-end floor check
//   insole_replay_ref compare ref_pose.bin qemu_pose.bin [--tolerance-m 0.001] [--bit-identical]
// Exit codes: 0 ok, 1 comparison above tolerance, 2 bad arguments, 3 bad input.
#include "insole/app/replay_emit.hpp"
#include "insole/protocol/board_link.hpp"
#include "insole/app/replay_step.hpp"
#include "insole/protocol/candump.hpp"
#include "insole/protocol/raw_stream_file.hpp"
#include "insole/recording/recording.hpp"
#include "insole/synth/walk.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace {
using namespace insole::app;
using namespace insole::protocol::replay;

int usage(std::ostream& out = std::cerr, int code = 2) {
    out << "usage: insole_replay_ref make -o IMU.bin [--seconds N] [--seed N] [--recording REC.lcm]\n"
                 "       insole_replay_ref run IMU.bin -o POSE.bin [--candump OUT.candump] [--floors F.csv] [--serial S.bin]\n"
                 "       insole_replay_ref run-raw RAW.bin -o POSE.bin [--candump C] [--floors F.csv] [--serial S.bin]\n"
                 "                 (the benchmark image's 8-IMU pipeline)\n"
                 "       insole_replay_ref compare A.bin B.bin [--tolerance-m M] [--bit-identical]\n";
    return code;
}

bool write_file(const std::string& path, const FileHeader& h, const std::vector<std::uint8_t>& body) {
    std::ofstream f(path, std::ios::binary);
    std::uint8_t hb[kHeaderSize];
    encode(h, hb);
    f.write(reinterpret_cast<const char*>(hb), sizeof(hb));
    f.write(reinterpret_cast<const char*>(body.data()), static_cast<std::streamsize>(body.size()));
    return static_cast<bool>(f);
}

bool read_file(const std::string& path, const char (&magic)[8], FileHeader& h,
               std::vector<std::uint8_t>& body) {
    std::ifstream f(path, std::ios::binary);
    std::vector<std::uint8_t> all((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    if (all.size() < kHeaderSize || !decode(all.data(), magic, h)) {
        std::cerr << path << ": not a " << std::string(magic, 8) << " file\n";
        return false;
    }
    if (all.size() != kHeaderSize + std::size_t(h.record_count) * kRecordSize) {
        std::cerr << path << ": " << all.size() << " bytes, header says " << h.record_count << " records\n";
        return false;
    }
    body.assign(all.begin() + kHeaderSize, all.end());
    return true;
}

void push(std::vector<std::uint8_t>& body, const ImuRecord& r) {
    const std::size_t at = body.size();
    body.resize(at + kRecordSize);
    encode(r, body.data() + at);
}

ImuRecord from_lcm(const insole::imu_sample_t& s) {
    ImuRecord r;
    r.t_us = s.t_us;
    for (int i = 0; i < 3; ++i) {
        r.accel[i] = s.accel[i];
        r.gyro[i] = s.gyro[i];
        r.mag[i] = s.mag[i];
    }
    r.flags = s.mag_valid ? kImuMagValid : 0u;
    return r;
}

int cmd_make(int argc, char** argv) {
    std::string out, recording;
    insole::synth::WalkParams p;
    p.seconds = 60.0;
    for (int i = 0; i < argc; ++i) {
        const std::string a = argv[i];
        if (i + 1 >= argc) return usage();
        if (a == "-o") out = argv[++i];
        else if (a == "--seconds") p.seconds = std::atof(argv[++i]);
        else if (a == "--seed") p.seed = std::strtoull(argv[++i], nullptr, 10);
        else if (a == "--recording") recording = argv[++i];
        else return usage();
    }
    if (out.empty()) return usage();
    std::vector<std::uint8_t> body;
    FileHeader h;
    std::memcpy(h.magic, kImuMagic, 8);
    if (!recording.empty()) {
        insole::recording::RecordingReader reader(recording);
        insole::recording::Sample s;
        while (reader.next(s)) push(body, from_lcm(s.imu));
        h.rate_mhz = 400'000;  // nominal; dt comes from the timestamps
    } else {
        for (const auto& s : insole::synth::generate_walk(p)) push(body, from_lcm(s.imu));
        h.rate_mhz = static_cast<std::uint32_t>(std::lround(p.rate_hz * 1000.0));
    }
    h.record_count = static_cast<std::uint32_t>(body.size() / kRecordSize);
    if (!write_file(out, h, body)) return 3;
    std::cerr << "make: " << h.record_count << " records -> " << out << "\n";
    return 0;
}

// The board's CAN output on the host: the protocol's own candump writer behind a hal::CanBus.
class CandumpBus final : public hal::CanBus {
public:
    explicit CandumpBus(const std::string& path) : w_(path) {}
    hal::Status send(const hal::CanFrame& f) override {
        w_.write(from_hal(f), static_cast<std::int64_t>(f.timestamp_us));
        return hal::Status::Ok;
    }
    hal::Status receive(hal::CanFrame&) override { return hal::Status::WouldBlock; }
    hal::Status set_filters(const hal::CanFilter*, std::size_t) override { return hal::Status::Ok; }
    void close() { w_.close(); }

private:
    insole::protocol::CandumpWriter w_;
};

// --candump, --floors and --serial of run / run-raw: the board's CAN output, the navigator's floor
// of every accepted output, and the serial pose stream the boards send (a PoseFloor record every
// 8th accepted output).
class BoardOutputs {
public:
    BoardOutputs(const std::string& candump, const std::string& floors_path, const std::string& serial_path) {
        if (!candump.empty()) {
            bus_ = std::make_unique<CandumpBus>(candump);
            emitter_ = std::make_unique<CanEmitter>(*bus_);
        }
        if (!floors_path.empty()) {
            floors_.open(floors_path);
            floors_ << "t_us,floor,floor_confidence\n";
        }
        if (!serial_path.empty()) serial_.open(serial_path, std::ios::binary);
    }
    ~BoardOutputs() {
        if (bus_) bus_->close();
    }
    void on_record(const insole::nav::Navigator<float>& nav, const insole::nav::NavOutput<float>& o,
                   const PoseRecord& p) {
        namespace sl = insole::protocol::link;
        if (emitter_) replay_emit(*emitter_, nav, o, p, loop_);
        if ((p.flags & kPoseAccepted) == 0) return;
        if (floors_.is_open()) floors_ << o.t_us << ',' << o.floor << ',' << o.floor_confidence << '\n';
        if (serial_.is_open() && ++accepted_ % 8 == 0) {
            std::uint8_t buf[sl::kMaxEncoded];
            const std::size_t n = sl::frame(sl::RecordType::PoseFloor, seq_++, sl::pose_floor_record(o), buf, sizeof buf);
            serial_.write(reinterpret_cast<const char*>(buf), static_cast<std::streamsize>(n));
        }
    }

private:
    std::unique_ptr<CandumpBus> bus_;
    std::unique_ptr<CanEmitter> emitter_;
    LoopHealth loop_;
    std::ofstream floors_, serial_;
    std::uint16_t seq_ = 0;
    std::uint64_t accepted_ = 0;
};

int cmd_run(int argc, char** argv) {
    std::string in, out, candump, floors_path, serial_path;
    for (int i = 0; i < argc; ++i) {
        const std::string a = argv[i];
        if (a == "-o" && i + 1 < argc) out = argv[++i];
        else if (a == "--candump" && i + 1 < argc) candump = argv[++i];
        else if (a == "--floors" && i + 1 < argc) floors_path = argv[++i];
        else if (a == "--serial" && i + 1 < argc) serial_path = argv[++i];
        else if (in.empty()) in = a;
        else return usage();
    }
    if (in.empty() || out.empty()) return usage();
    FileHeader h;
    std::vector<std::uint8_t> body;
    if (!read_file(in, kImuMagic, h, body)) return 3;
    const insole::nav::NavConfig cfg{};
    insole::nav::Navigator<float> nav(cfg, static_cast<double>(h.rate_mhz) * 1e-3);
    insole::nav::NavOutput<float> state;
    std::vector<std::uint8_t> poses(body.size());
    auto outs = std::make_unique<BoardOutputs>(candump, floors_path, serial_path);
    for (std::uint32_t k = 0; k < h.record_count; ++k) {
        ImuRecord r;
        decode(body.data() + std::size_t(k) * kRecordSize, r);
        const PoseRecord p = replay_step(nav, r, state);
        encode(p, poses.data() + std::size_t(k) * kRecordSize);
        outs->on_record(nav, state, p);
    }
    outs.reset();  // the candump log closed
    FileHeader oh = h;
    std::memcpy(oh.magic, kPoseMagic, 8);
    if (!write_file(out, oh, poses)) return 3;
    std::cerr << "run: " << h.record_count << " poses -> " << out << ", zupt "
              << nav.health().zupt_updates << "\n";
    return 0;
}

// The benchmark image's pipeline on the host: INSRAW02 raw frames -> ArrayFusion<float> ->
// Navigator<float> -> pose records (raw_replay_step, the same code).
int cmd_run_raw(int argc, char** argv) {
    std::string in, out, candump, floors_path, serial_path;
    for (int i = 0; i < argc; ++i) {
        const std::string a = argv[i];
        if (a == "-o" && i + 1 < argc) out = argv[++i];
        else if (a == "--candump" && i + 1 < argc) candump = argv[++i];
        else if (a == "--floors" && i + 1 < argc) floors_path = argv[++i];
        else if (a == "--serial" && i + 1 < argc) serial_path = argv[++i];
        else if (in.empty()) in = a;
        else return usage();
    }
    if (in.empty() || out.empty()) return usage();
    std::ifstream f(in, std::ios::binary);
    const std::vector<std::uint8_t> all((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    FileHeader h;
    if (all.size() < kHeaderSize + kFusionBlockSize) {
        std::cerr << in << ": " << all.size() << " bytes, shorter than a raw file's header and fusion block\n";
        return 3;
    }
    if (const char* bad = decode_raw_header(all.data(), h)) {
        std::cerr << in << ": " << bad << "\n";
        return 3;
    }
    namespace sl = insole::protocol::link;
    if (all.size() != kHeaderSize + kFusionBlockSize + std::size_t(h.record_count) * sl::kRawPayload) {
        std::cerr << in << ": " << all.size() << " bytes, header says " << h.record_count << " raw records\n";
        return 3;
    }
    insole::nav::ArrayFusionConfig<float> fcfg;
    insole::nav::RobustFusionConfig<float> rcfg;
    decode_fusion(all.data() + kHeaderSize, fcfg, rcfg);
    insole::nav::ArrayFusion<float> fusion(fcfg, nullptr, rcfg);
    const insole::nav::NavConfig cfg{};
    insole::nav::Navigator<float> nav(cfg, static_cast<double>(h.rate_mhz) * 1e-3);
    insole::nav::NavOutput<float> state;
    insole::nav::ImuSample<float> fused;
    std::vector<std::uint8_t> poses(std::size_t(h.record_count) * kRecordSize);
    auto outs = std::make_unique<BoardOutputs>(candump, floors_path, serial_path);
    const std::uint8_t* rec = all.data() + kHeaderSize + kFusionBlockSize;
    for (std::uint32_t k = 0; k < h.record_count; ++k, rec += sl::kRawPayload) {
        sl::RawRecord r;
        if (!sl::decode(rec, sl::kRawPayload, r)) {
            std::cerr << in << ": raw record " << k << " does not decode\n";
            return 3;
        }
        const PoseRecord p = raw_replay_step(fusion, nav, to_nav_frame(r, r.t_us, r.frame), fused, state);
        encode(p, poses.data() + std::size_t(k) * kRecordSize);
        outs->on_record(nav, state, p);
    }
    outs.reset();  // the candump log closed
    FileHeader oh;
    std::memcpy(oh.magic, kPoseMagic, 8);
    oh.record_count = h.record_count;
    oh.rate_mhz = h.rate_mhz;
    if (!write_file(out, oh, poses)) return 3;
    std::cerr << "run-raw: " << h.record_count << " frames -> " << out << ", zupt " << nav.health().zupt_updates
              << ", frames without a usable IMU " << fusion.counters().frames_without_imu << "\n";
    return 0;
}

int cmd_compare(int argc, char** argv) {
    std::string a, b;
    double tol = 1e-3;
    bool exact = false;
    for (int i = 0; i < argc; ++i) {
        const std::string s = argv[i];
        if (s == "--tolerance-m" && i + 1 < argc) tol = std::atof(argv[++i]);
        else if (s == "--bit-identical") exact = true;
        else if (a.empty()) a = s;
        else if (b.empty()) b = s;
        else return usage();
    }
    if (a.empty() || b.empty()) return usage();
    FileHeader ha, hb;
    std::vector<std::uint8_t> ba, bb;
    if (!read_file(a, kPoseMagic, ha, ba) || !read_file(b, kPoseMagic, hb, bb)) return 3;
    if (ha.record_count != hb.record_count) {
        std::cerr << "compare: " << ha.record_count << " vs " << hb.record_count << " records\n";
        return 1;
    }
    double dpos = 0, dvel = 0, deul = 0;
    std::uint64_t differing = 0, flag_diff = 0, first = ~0ull;
    for (std::uint32_t k = 0; k < ha.record_count; ++k) {
        PoseRecord pa, pb;
        decode(ba.data() + std::size_t(k) * kRecordSize, pa);
        decode(bb.data() + std::size_t(k) * kRecordSize, pb);
        if (std::memcmp(ba.data() + std::size_t(k) * kRecordSize, bb.data() + std::size_t(k) * kRecordSize,
                        kRecordSize) != 0) {
            ++differing;
            if (first == ~0ull) first = k;
        }
        if (pa.flags != pb.flags || pa.t_us != pb.t_us) ++flag_diff;
        for (int i = 0; i < 3; ++i) {
            dpos = std::max(dpos, std::fabs(double(pa.pos[i]) - double(pb.pos[i])));
            dvel = std::max(dvel, std::fabs(double(pa.vel[i]) - double(pb.vel[i])));
            deul = std::max(deul, std::fabs(double(pa.euler[i]) - double(pb.euler[i])));
        }
    }
    std::printf("compare: %u records, %llu not bit-identical (first at %lld), %llu flag/time "
                "mismatches, max |dpos| %.3g m, max |dvel| %.3g m/s, max |deuler| %.3g rad\n",
                ha.record_count, static_cast<unsigned long long>(differing),
                differing ? static_cast<long long>(first) : -1LL,
                static_cast<unsigned long long>(flag_diff), dpos, dvel, deul);
    if (exact && differing > 0) {
        std::printf("compare: FAIL %llu records are not bit-identical (--bit-identical)\n",
                    static_cast<unsigned long long>(differing));
        return 1;
    }
    return (dpos <= tol && flag_diff == 0) ? 0 : 1;
}
}  // namespace

int main(int argc, char** argv) {
    if (argc < 2) return usage();
    const std::string cmd = argv[1];
    if (cmd == "--help" || cmd == "-h") return usage(std::cout, 0);
    try {
        if (cmd == "make") return cmd_make(argc - 2, argv + 2);
        if (cmd == "run") return cmd_run(argc - 2, argv + 2);
        if (cmd == "run-raw") return cmd_run_raw(argc - 2, argv + 2);
        if (cmd == "compare") return cmd_compare(argc - 2, argv + 2);
    } catch (const std::exception& e) {
        std::cerr << "insole_replay_ref: " << e.what() << "\n";
        return 3;
    }
    return usage();
}
