// insole_link_tool: test helper of the board-to-host serial link (not part of the product CLI).
//   board-file RECORDING -o RAW.bin [--seconds S]
//       the QEMU streaming image's input (firmware/protocol/include/insole/protocol/raw_stream_file.hpp):
//       the recording's INSOLE_RAW frames + the fusion constants of its INSOLE_INFO board
//   feed RECORDING --link PATH [--seconds S] [--corrupt-every N] [--unknown-every N]
//        [--cut-after K] [--replug-after K] [--replug-gap S] [--end]
//       plays a board: makes a pty pair, points the symlink PATH at its slave, waits for the
//       host's first command byte, then writes the recording's raw frames as framed records,
//       with faults: every Nth record with one byte changed, an unknown-type record after every
//       Nth, the link cut in the middle of record K+1 (the pty closed), or unplugged after K
//       records and plugged back (a new pty behind PATH) after S seconds. --end: a final health
//       record flagged end-of-stream. Prints what it did on stderr, one "feed:" line per fact.
//   board --link PATH --flash FILE [--seconds S] [--flash-ignore-writes]
//       an emulated board's configuration side on a pty: the board's own BoardLink and config
//       sector code (insole/app/config_store.hpp) over a host fake flash sector kept in FILE
//       (blank when FILE does not exist; written back after every accepted identity). With the
//       pose stream on it sends a PoseFloor record every 20 ms (floor (k / 50) % 3, so the floor
//       changes every second) and health + identity every second. --flash-ignore-writes: the
//       sector does not take writes (like QEMU's). Runs for S seconds of wall time (default 20).
#include "hal/flash.hpp"
#include "insole/app/config_store.hpp"
#include "insole/protocol/board_link.hpp"
#include "insole/protocol/raw_stream_file.hpp"
#include "insole/protocol/serial_link.hpp"
#include "insole/recording/recording.hpp"
#include "insole/world/board.hpp"
#include "insole/world/imu_calib.hpp"
#include "insole/world/raw_frame.hpp"

#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <poll.h>
#include <pty.h>
#include <string>
#include <termios.h>
#include <thread>
#include <unistd.h>
#include <vector>

namespace sl = insole::protocol::link;
namespace replay = insole::protocol::replay;

namespace {

[[noreturn]] void die(const std::string& m) {
    std::fprintf(stderr, "insole_link_tool: error: %s\n", m.c_str());
    std::exit(2);
}

struct Opts {
    std::vector<std::string> pos;
    std::string out, link, flash;
    bool flash_ignore_writes = false;
    double seconds = 0, replug_gap = 1.0;
    long corrupt_every = 0, unknown_every = 0, cut_after = -1, replug_after = -1;
    bool end = false;
};

Opts parse(int argc, char** argv) {
    Opts o;
    for (int i = 2; i < argc; ++i) {
        const std::string a = argv[i];
        auto val = [&]() -> std::string {
            if (i + 1 >= argc) die(a + " needs a value");
            return argv[++i];
        };
        if (a == "-o") o.out = val();
        else if (a == "--link") o.link = val();
        else if (a == "--seconds") o.seconds = std::atof(val().c_str());
        else if (a == "--corrupt-every") o.corrupt_every = std::atol(val().c_str());
        else if (a == "--unknown-every") o.unknown_every = std::atol(val().c_str());
        else if (a == "--cut-after") o.cut_after = std::atol(val().c_str());
        else if (a == "--replug-after") o.replug_after = std::atol(val().c_str());
        else if (a == "--replug-gap") o.replug_gap = std::atof(val().c_str());
        else if (a == "--end") o.end = true;
        else if (a == "--flash") o.flash = val();
        else if (a == "--flash-ignore-writes") o.flash_ignore_writes = true;
        else if (!a.empty() && a[0] == '-') die("unknown option " + a);
        else o.pos.push_back(a);
    }
    if (o.pos.size() != 1 && std::string(argv[1]) != "board") die("expected one RECORDING");
    return o;
}

// The raw frames of a recording (up to `seconds` of them) and its fusion constants.
// The robust gates' noise figures come from the recording's sensor model, as `insole replay` takes them.
std::vector<sl::RawRecord> load_raw(const std::string& path, double seconds,
                                    insole::nav::ArrayFusionConfig<float>* fusion,
                                    insole::nav::RobustFusionConfig<float>* robust = nullptr) {
    insole::recording::RecordingReader r(path);
    if (fusion) {
        const auto j = nlohmann::json::parse(r.info().json, nullptr, false);
        if (j.is_discarded() || !j.contains("board")) die(path + ": INSOLE_INFO json has no \"board\"");
        *fusion = insole::world::fusion_config_cast<float>(insole::world::fusion_config_from_info(j["board"], path));
        if (robust)
            *robust = insole::world::robust_config_cast<float>(
                insole::world::robust_config_from_info(j, static_cast<double>(replay::FileHeader{}.rate_mhz) * 1e-3));
    }
    std::vector<sl::RawRecord> out;
    insole::recording::Record rec;
    while (r.next(rec)) {
        if (rec.kind != insole::recording::Record::Kind::Raw) continue;
        if (seconds > 0 && static_cast<double>(rec.raw.t_us) * 1e-6 > seconds) break;
        out.push_back(replay::to_link_record(insole::world::to_nav_frame(rec.raw)));
    }
    if (out.empty()) die(path + ": no INSOLE_RAW frames");
    return out;
}

int board_file(const Opts& o) {
    if (o.out.empty()) die("board-file needs -o RAW.bin");
    insole::nav::ArrayFusionConfig<float> fusion;
    insole::nav::RobustFusionConfig<float> robust;
    const auto frames = load_raw(o.pos[0], o.seconds, &fusion, &robust);
    replay::FileHeader h;
    std::memcpy(h.magic, replay::kRawMagic, 8);
    h.record_size = sl::kRawPayload;
    h.record_count = static_cast<std::uint32_t>(frames.size());
    std::vector<std::uint8_t> bytes(replay::kHeaderSize + replay::kFusionBlockSize +
                                    frames.size() * sl::kRawPayload);
    std::uint8_t hb[replay::kHeaderSize];
    replay::encode(h, hb);
    std::memcpy(bytes.data(), hb, sizeof(hb));
    replay::encode_fusion(fusion, robust, bytes.data() + replay::kHeaderSize);
    std::uint8_t* p = bytes.data() + replay::kHeaderSize + replay::kFusionBlockSize;
    for (const auto& f : frames) {
        sl::encode(f, p);
        p += sl::kRawPayload;
    }
    std::ofstream out(o.out, std::ios::binary);
    out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
    if (!out) die(o.out + ": write failed");
    std::fprintf(stderr, "insole_link_tool: wrote %s: %zu raw frames\n", o.out.c_str(), frames.size());
    return 0;
}

// One pty "board": master fd, the slave published at `link`.
int open_board_pty(const std::string& link) {
    int master = -1, slave = -1;
    char name[256];
    if (openpty(&master, &slave, name, nullptr, nullptr) != 0) die(std::string("openpty: ") + std::strerror(errno));
    termios t{};
    tcgetattr(slave, &t);
    cfmakeraw(&t);
    tcsetattr(slave, TCSANOW, &t);
    ::close(slave);  // the host opens it by name; master reads give EIO until then
    ::unlink(link.c_str());
    if (::symlink(name, link.c_str()) != 0) die(link + ": symlink: " + std::strerror(errno));
    std::fprintf(stderr, "feed: board pty %s at %s\n", name, link.c_str());
    return master;
}

// Waits for the host's first bytes (its stream command): the host has the slave open then.
void wait_for_host(int master) {
    const auto t0 = std::chrono::steady_clock::now();
    for (;;) {
        pollfd p{master, POLLIN, 0};
        if (::poll(&p, 1, 100) > 0 && (p.revents & POLLIN)) {
            std::uint8_t b[256];
            if (::read(master, b, sizeof(b)) > 0) return;
        }
        if (std::chrono::steady_clock::now() - t0 > std::chrono::seconds(30)) die("no host on the pty within 30 s");
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
}

void write_all(int fd, const std::uint8_t* p, std::size_t n) {
    while (n > 0) {
        const ssize_t k = ::write(fd, p, n);
        if (k < 0) {
            if (errno == EINTR || errno == EAGAIN) continue;
            die(std::string("write to the pty: ") + std::strerror(errno));
        }
        p += k;
        n -= static_cast<std::size_t>(k);
    }
}

// Lets the host read what is in the pty before the master goes away (closing the master
// hangs the slave up, and unread input is lost with it).
void drain(int) { std::this_thread::sleep_for(std::chrono::milliseconds(300)); }

int feed(const Opts& o) {
    if (o.link.empty()) die("feed needs --link PATH");
    const auto frames = load_raw(o.pos[0], o.seconds, nullptr);
    int master = open_board_pty(o.link);
    wait_for_host(master);
    std::uint8_t buf[sl::kMaxEncoded];
    std::uint16_t seq = 0;
    long corrupted = 0, unknown = 0;
    const std::uint8_t zero = 0;
    write_all(master, &zero, 1);
    for (std::size_t k = 0; k < frames.size(); ++k) {
        std::size_t n = sl::frame(sl::RecordType::Raw, seq++, frames[k], buf, sizeof(buf));
        if (o.cut_after >= 0 && static_cast<long>(k) == o.cut_after) {
            write_all(master, buf, n / 2);
            drain(master);
            ::close(master);
            std::fprintf(stderr, "feed: cut the link after %ld records, in the middle of the next\n", o.cut_after);
            return 0;
        }
        if (o.corrupt_every > 0 && static_cast<long>(k % static_cast<std::size_t>(o.corrupt_every)) == o.corrupt_every - 1) {
            std::uint8_t& b = buf[n / 2];
            b = b == 1 ? 2 : static_cast<std::uint8_t>(b ^ 1u);
            ++corrupted;
        }
        write_all(master, buf, n);
        if (o.unknown_every > 0 && (k + 1) % static_cast<std::size_t>(o.unknown_every) == 0) {
            const std::uint8_t payload[6] = {1, 2, 3, 4, 5, 6};
            n = sl::frame_record(0x7E, seq++, payload, sizeof(payload), buf, sizeof(buf));
            write_all(master, buf, n);
            ++unknown;
        }
        if (o.replug_after >= 0 && static_cast<long>(k + 1) == o.replug_after) {
            drain(master);
            ::close(master);
            ::unlink(o.link.c_str());
            std::fprintf(stderr, "feed: unplugged after %ld records for %.1f s\n", o.replug_after, o.replug_gap);
            std::this_thread::sleep_for(std::chrono::duration<double>(o.replug_gap));
            master = open_board_pty(o.link);
            wait_for_host(master);
            write_all(master, &zero, 1);
        }
    }
    if (o.end) {
        sl::HealthRecord h;
        h.flags = sl::kHealthEndOfStream;
        h.raw_sent = static_cast<std::uint32_t>(frames.size());
        const std::size_t n = sl::frame(sl::RecordType::Health, seq++, h, buf, sizeof(buf));
        write_all(master, buf, n);
    }
    std::fprintf(stderr, "feed: sent %zu raw records, %ld corrupted, %ld unknown-type records\n", frames.size(),
                 corrupted, unknown);
    // Keep the pty open until the host lets go (it closes the slave: reads give EIO), at most 10 s.
    const auto t0 = std::chrono::steady_clock::now();
    while (std::chrono::steady_clock::now() - t0 < std::chrono::seconds(10)) {
        pollfd p{master, POLLIN, 0};
        if (::poll(&p, 1, 100) > 0) {
            std::uint8_t b[256];
            if (::read(master, b, sizeof(b)) < 0 && errno == EIO) break;
        }
    }
    ::close(master);
    ::unlink(o.link.c_str());
    return 0;
}

using BoardFlash = hal::FakeFlashSector<4096>;

void load_flash(BoardFlash& f, const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) return;  // no file: a blank (erased) sector
    in.read(reinterpret_cast<char*>(f.bytes()), static_cast<std::streamsize>(f.size()));
    if (in.gcount() != static_cast<std::streamsize>(f.size()))
        die(path + ": " + std::to_string(in.gcount()) + " bytes, a flash image is " + std::to_string(f.size()));
}
void save_flash(BoardFlash& f, const std::string& path) {
    std::ofstream out(path, std::ios::binary);
    out.write(reinterpret_cast<const char*>(f.bytes()), static_cast<std::streamsize>(f.size()));
    if (!out) die(path + ": write failed");
}

int board(const Opts& o) {
    namespace sl = insole::protocol::link;
    if (o.link.empty() || o.flash.empty()) die("board needs --link PATH and --flash FILE");
    static BoardFlash flash;
    load_flash(flash, o.flash);
    flash.set_ignore_program(o.flash_ignore_writes);
    insole::app::ConfigStore store(flash);
    sl::BoardIdentity id;
    const sl::ConfigSource src = store.load(id);
    static sl::BoardLink link;
    link.set_identity(id, src);
    link.set_store(&store);
    std::fprintf(stderr, "board: config sector: %s; wearer %u '%s' foot %c node %u\n", sl::config_source_text(src),
                 static_cast<unsigned>(id.wearer.id), std::string(id.wearer.name, id.wearer.name_length()).c_str(),
                 insole::protocol::foot_letter(id.wearer.foot), static_cast<unsigned>(id.can_node));
    const int master = open_board_pty(o.link);
    const double seconds = o.seconds > 0 ? o.seconds : 20.0;
    const auto t0 = std::chrono::steady_clock::now();
    auto now_us = [&] {
        return std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::steady_clock::now() - t0).count();
    };
    std::uint32_t gen = link.identity_generation(), poses = 0;
    std::int64_t next_pose = 0, next_slow = 0;
    while (now_us() < static_cast<std::int64_t>(seconds * 1e6)) {
        pollfd p{master, POLLIN, 0};
        if (::poll(&p, 1, 5) > 0 && (p.revents & POLLIN)) {
            std::uint8_t b[256];
            const ssize_t n = ::read(master, b, sizeof(b));
            for (ssize_t i = 0; i < n; ++i) link.on_rx(b[i]);
        }
        if (link.identity_generation() != gen) {
            gen = link.identity_generation();
            if (link.config_source() == sl::ConfigSource::Flash) save_flash(flash, o.flash);
            std::fprintf(stderr, "board: identity now wearer %u foot %c node %u (%s)\n",
                         static_cast<unsigned>(link.identity().wearer.id),
                         insole::protocol::foot_letter(link.identity().wearer.foot),
                         static_cast<unsigned>(link.identity().can_node), sl::config_source_text(link.config_source()));
        }
        const std::int64_t t = now_us();
        if (link.wants_pose() && t >= next_pose) {
            next_pose = t + 20000;
            sl::PoseFloorRecord r;
            r.pose.t_us = static_cast<std::uint32_t>(t);
            r.pose.pos[0] = 0.01f * static_cast<float>(poses);
            r.pose.flags = sl::kPoseNavigating;
            r.floor = static_cast<std::int16_t>((poses / 50) % 3);
            r.floor_confidence = sl::floor_confidence_code(0.9f);
            if (link.send_pose_floor(r)) ++poses;
        }
        if (link.mode() != sl::StreamMode::Off && t >= next_slow) {
            next_slow = t + 1000000;
            sl::HealthRecord h;
            h.t_us = static_cast<std::uint32_t>(t);
            link.send_health(h);
            link.send_identity();
        }
        std::uint8_t out[512];
        std::size_t n = 0;
        while (link.pending() > 0 && n < sizeof(out)) out[n++] = link.pop();
        if (n > 0 && ::write(master, out, n) < 0 && errno != EIO && errno != EAGAIN)
            die(std::string("write to the pty: ") + std::strerror(errno));
    }
    std::fprintf(stderr, "board: %u pose records, %u commands ok, %u refused\n", poses, link.counters().commands_ok,
                 link.counters().commands_bad);
    ::close(master);
    ::unlink(o.link.c_str());
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    if (argc < 2 || std::string(argv[1]) == "--help") {
        std::fputs("usage: insole_link_tool board-file RECORDING -o RAW.bin [--seconds S]\n"
                   "       insole_link_tool feed RECORDING --link PATH [--seconds S] [--corrupt-every N]\n"
                   "            [--unknown-every N] [--cut-after K] [--replug-after K] [--replug-gap S] [--end]\n"
                   "       insole_link_tool board --link PATH --flash FILE [--seconds S] [--flash-ignore-writes]\n",
                   argc < 2 ? stderr : stdout);
        return argc < 2 ? 2 : 0;
    }
    const std::string cmd = argv[1];
    try {
        const Opts o = parse(argc, argv);
        if (cmd == "board-file") return board_file(o);
        if (cmd == "feed") return feed(o);
        if (cmd == "board") return board(o);
    } catch (const std::exception& e) {
        die(e.what());
    }
    die("unknown command " + cmd);
}
