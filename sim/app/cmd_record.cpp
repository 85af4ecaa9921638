// `insole record --serial DEV`: captures the board's raw stream into a canonical recording.
#include "cli.hpp"
#include "commands.hpp"
#include "serial_host.hpp"

#include "insole/protocol/channels.hpp"
#include "insole/recording/recording.hpp"

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <vector>

namespace insole::cli {
namespace {

const char kHelp[] = R"(usage: insole record --serial DEV [--baud N] -o RECORDING [--board NAME] [--stream raw|both]
                     [--max-wait S] [--duration S] [--check-nak]

Capture the board's serial stream (framed records, see docs/protocol.md#serial) into
a canonical recording: INSOLE_INFO (the board description of --board, as `insole sim` writes it,
so `insole replay` fuses the frames) then one INSOLE_RAW event per raw record received. t_us and
frame count from the first frame captured; a gap in them is a frame lost on the link. With
--stream both the board's own pose, steps and health are stored too, as the LCM messages
`insole live` publishes (INSOLE_POSE, INSOLE_STEP, INSOLE_HEALTH; no covariance), on the same
time base; `insole replay` skips and reports them, `lcm-logplayer` replays them.
The board is told what to stream (and acknowledges it); the command is repeated until it does.
Progress and the link counters (CRC / COBS / unknown-type rejects, sequence gaps, the board's own
count of records it dropped because the link was full) go to stderr every second.

The file is flushed every 100 ms and whenever the link drops, so it is a valid recording up to
the last complete record at any time. Unplug (EOF/EIO on DEV) does not end the capture: the file
is kept and DEV reopened every 200 ms until it returns, or --max-wait runs out, or Ctrl-C. It
ends normally on Ctrl-C / SIGTERM, after --duration, or when the board reports the end of its
source (the QEMU replay image); then the board is told to stop streaming.

  --serial DEV       tty of the board (/dev/ttyACM0, /dev/ttyUSB0, a pty); a FIFO also works
  --baud N           line rate (default 921600; ignored by USB CDC and ptys)
  -o, --output FILE  recording to write (LCM event log); an existing file is replaced
  --board NAME       board description in sim/boards, or a path (default insole_v1)
  --stream MODE      what the board sends: raw (default) or both (raw + its own pose 50 Hz,
                     steps and health, stored on INSOLE_POSE / INSOLE_STEP / INSOLE_HEALTH)
  --max-wait S       give up when DEV is absent for S seconds (default 0: wait until Ctrl-C);
                     exit 1 when it never appeared at all
  --duration S       stop after S seconds of capture (default: until stopped)
  --check-nak        link self-test: first send a command with a broken CRC and report whether
                     the board NAKs it (exit 1 if it does not)
)";

volatile std::sig_atomic_t g_stop = 0;
extern "C" void on_signal(int) { g_stop = 1; }

// An LCM message as one more event of the recording; event times never go backwards.
template <typename T>
void store(recording::RecordingWriter& rec, const char* channel, std::int64_t t_us, const T& msg,
           std::int64_t& last_event_us, std::vector<std::uint8_t>& buf) {
    buf.resize(static_cast<std::size_t>(msg.getEncodedSize()));
    msg.encode(buf.data(), 0, static_cast<int>(buf.size()));
    last_event_us = std::max(last_event_us, t_us);
    rec.write_event(channel, last_event_us, buf.data(), buf.size());
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

int run_record(const Args& argv) {
    const cli::ParsedArgs args =
        cli::parse_args(argv, {{"--serial", true}, {"--baud", true}, {"--output", true, "-o"}, {"--board", true},
                               {"--stream", true}, {"--max-wait", true}, {"--duration", true}, {"--check-nak", false}});
    if (args.help) {
        std::fputs(kHelp, stdout);
        return cli::kExitOk;
    }
    cli::expect_positionals(args, 0, "");
    SerialOptions opt;
    opt.tool = "insole record";
    opt.device = args.required("--serial");
    const std::string out_path = args.required("--output");
    const std::uint64_t baud = args.count("--baud", 921600);
    if (baud > 4000000 || !hal::linux_serial::SerialPort::supported_baud(static_cast<unsigned>(baud)))
        throw cli::UsageError("--baud " + std::to_string(baud) + " is not a termios rate (e.g. 115200, 921600, 2000000)");
    opt.baud = static_cast<unsigned>(baud);
    opt.mode = parse_stream_mode(args.value("--stream").value_or("raw"));
    if (opt.mode == sl::StreamMode::Pose) throw cli::UsageError("--stream pose records nothing; use raw or both");
    opt.max_wait_s = args.number("--max-wait", 0.0);
    opt.check_nak = args.flag("--check-nak");
    const double duration = args.number("--duration", 0.0);
    if (opt.max_wait_s < 0.0) throw cli::UsageError("--max-wait must be >= 0 (0: until Ctrl-C)");
    if (duration < 0.0) throw cli::UsageError("--duration must be >= 0 (0: until stopped)");
    const std::string board = args.value("--board").value_or("insole_v1");

    const insole::recording_info_t info = serial_recording_info(board, opt);  // a bad --board fails here
    recording::RecordingWriter rec(out_path, info);
    rec.flush();
    SerialHost host(opt);

    g_stop = 0;
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    const auto t0 = std::chrono::steady_clock::now();
    std::string end_reason = "stopped (signal)";
    std::uint64_t written = 0, stored_pose = 0, stored_step = 0, stored_health = 0;
    std::int64_t last_t_us = 0, last_event_us = 0;
    BoardMessages board_msgs;
    std::vector<std::uint8_t> buf;
    const bool connected = host.connect(&g_stop);
    if (!connected) {
        end_reason = g_stop ? "stopped (signal) before the device appeared"
                            : "the device did not appear within --max-wait: " + host.error();
    } else {
        std::fprintf(stderr, "insole record: capturing %s at %u baud into %s (stream %s)\n", opt.device.c_str(),
                     opt.baud, out_path.c_str(), stream_mode_name(opt.mode));
        double next_progress = 1.0;
        const auto on_record = [&](const sl::DecodedRecord& r) {
            if (r.type != static_cast<std::uint8_t>(sl::RecordType::Raw)) {
                const BoardMessage m = board_msgs.convert(r, host);
                namespace ch = protocol::channel;
                switch (m.kind) {
                    case BoardMessage::Kind::Pose:
                        store(rec, ch::kPose, m.pose.t_us, m.pose, last_event_us, buf);
                        ++stored_pose;
                        break;
                    case BoardMessage::Kind::Step:
                        store(rec, ch::kStep, m.step.t_us, m.step, last_event_us, buf);
                        ++stored_step;
                        break;
                    case BoardMessage::Kind::Health:
                        store(rec, ch::kHealth, m.health.t_us, m.health, last_event_us, buf);
                        ++stored_health;
                        break;
                    case BoardMessage::Kind::Identity:
                    case BoardMessage::Kind::None: break;
                }
                return;
            }
            sl::RawRecord raw;
            if (!sl::decode(r.payload, r.size, raw)) return;
            const insole::raw_frame_t m = host.to_raw_frame(raw);
            last_event_us = std::max(last_event_us, m.t_us);
            rec.write(m);
            ++written;
            last_t_us = m.t_us;
        };
        while (!g_stop) {
            if (duration > 0.0 && seconds_since(t0) >= duration) {
                end_reason = "--duration reached";
                break;
            }
            if (!host.poll(100, on_record)) {
                rec.flush();
                std::fprintf(stderr, "insole record: %s; the recording is kept (%llu frames, valid to here)\n",
                             host.error().c_str(), static_cast<unsigned long long>(written));
                if (!host.connect(&g_stop)) {
                    end_reason = g_stop ? "stopped (signal) while the device was away"
                                        : "the device did not come back within --max-wait";
                    break;
                }
                continue;
            }
            rec.flush();
            if (host.counts().end_of_stream) {
                end_reason = "the board reported the end of its stream";
                break;
            }
            if (seconds_since(t0) >= next_progress) {
                next_progress += 1.0;
                std::fprintf(stderr, "insole record: %.0f s: %llu frames (%.1f s of data), %s%s\n", seconds_since(t0),
                             static_cast<unsigned long long>(written), static_cast<double>(last_t_us) * 1e-6,
                             host.counters_text().c_str(), host.acked() ? "" : ", stream command not acknowledged yet");
            }
        }
        host.stop_stream(1000, on_record);  // what the board sent until it stopped is kept too
    }
    std::signal(SIGINT, SIG_DFL);
    std::signal(SIGTERM, SIG_DFL);
    rec.close();

    const SerialCounts& c = host.counts();
    if (c.have_loop) std::fprintf(stderr, "insole record: %s\n", board_loop_text(c).c_str());
    if (stored_pose + stored_step + stored_health > 0) {
        const nav::NavOutput<double>& lp = board_msgs.last_pose();
        std::fprintf(stderr,
                     "insole record: stored the board's %llu poses, %llu steps, %llu health records on INSOLE_POSE / "
                     "INSOLE_STEP / INSOLE_HEALTH; last board pose N %.6f E %.6f D %.6f m\n",
                     static_cast<unsigned long long>(stored_pose), static_cast<unsigned long long>(stored_step),
                     static_cast<unsigned long long>(stored_health), lp.pos[0], lp.pos[1], lp.pos[2]);
    }
    std::fprintf(stderr,
                 "insole record: wrote %s: %llu raw frames (%.2f s of data); %s; records: pose %llu, step %llu, "
                 "health %llu, loop %llu, ack %llu, nak %llu; link lost %llu times (%llu records cut), reconnected %llu; %s\n",
                 out_path.c_str(), static_cast<unsigned long long>(written), static_cast<double>(last_t_us) * 1e-6,
                 host.counters_text().c_str(), static_cast<unsigned long long>(c.pose),
                 static_cast<unsigned long long>(c.step), static_cast<unsigned long long>(c.health),
                 static_cast<unsigned long long>(c.loop), static_cast<unsigned long long>(c.acks), static_cast<unsigned long long>(c.naks),
                 static_cast<unsigned long long>(c.link_losses), static_cast<unsigned long long>(c.partial_at_loss),
                 static_cast<unsigned long long>(c.reconnects),
                 end_reason.c_str());
    if (!connected && !g_stop) return cli::kExitFailure;  // the device never appeared: nothing captured
    if (opt.check_nak && !c.nak_seen) {
        std::fprintf(stderr, "insole record: error: --check-nak: the board never NAKed the command with a broken CRC\n");
        return cli::kExitFailure;
    }
    return cli::kExitOk;
}

}  // namespace insole::cli
