// `insole live`: the navigator on a live LCM bus. Subscribes to INSOLE_IMU (fused samples) and
// INSOLE_RAW (8-IMU frames, fused with the board description of the INSOLE_INFO seen first),
// publishes INSOLE_POSE / STEP / DETECTOR / HEALTH like `insole replay --lcm`.
#include "checkins.hpp"
#include "cli.hpp"
#include "commands.hpp"
#include "config_json.hpp"
#include "config_ranges.hpp"
#include "lcm_publisher.hpp"
#include "nav_report.hpp"
#include "nav_sample.hpp"
#include "replay_driver.hpp"
#include "serial_host.hpp"

#include "insole/nav/navigator.hpp"
#include "insole/protocol/channels.hpp"

#include <insole/checkin_t.hpp>
#include <insole/imu_sample_t.hpp>
#include <insole/raw_frame_t.hpp>
#include <insole/recording_info_t.hpp>

#include <lcm/lcm-cpp.hpp>

#include <chrono>
#include <algorithm>
#include <csignal>
#include <cstdio>
#include <memory>
#include <optional>

namespace insole::cli {
namespace {

const char kHelp[] = R"(usage: insole live [--lcm URL] [--duration S] [--rate HZ] [--config PARAMS.json]
                   [--pose-hz HZ]
       insole live --serial DEV [--baud N] [--board NAME] [--forward-pose] [--max-wait S] [--lcm URL] ...

Run the navigator on samples arriving on LCM and publish its outputs on the same bus:
  in:  INSOLE_INFO (recording_info_t: the first one sets the nominal rate, the recording's noise
       figures and the board description), INSOLE_IMU (imu_sample_t), INSOLE_RAW (raw_frame_t,
       fused with the INSOLE_INFO "board"; frames before such an INSOLE_INFO are dropped)
       INSOLE_CHECKIN (checkin_t: a known point, applied as a position fix before the first sample
       at or after its t_us; --checkin-gate X gates it, chi2 with 3 dof, default 0: no gate)
  out: INSOLE_POSE (every output, or --pose-hz), INSOLE_STEP, INSOLE_DETECTOR, INSOLE_HEALTH (1 Hz)
The navigator starts at the first sample, with the configuration `insole replay` would use for
the same recording, so `lcm-logplayer RECORDING` into `insole live` gives the offline trajectory.
Messages that do not decode are counted and skipped. Ends after --duration seconds or on SIGINT
(Ctrl-C) with a summary on stderr.

  --lcm URL        bus (default udpm://239.255.76.67:7667?ttl=0; ttl=0 keeps it on this host)
  --duration S     stop after S seconds of wall time (default: until SIGINT)
  --rate HZ        nominal sample rate when no INSOLE_INFO came first (default 400)
  --config FILE    parameter overrides, applied last (see 'insole config --dump')
  --pose-hz HZ     decimate INSOLE_POSE to this rate on the sample clock (default: every output)

With --serial the input is the board's serial link instead of LCM (docs/protocol.md#serial):
the board streams raw frames, fused with --board (default insole_v1) and navigated here,
or with --forward-pose its own pose / step / health records, republished as INSOLE_POSE /
INSOLE_STEP / INSOLE_HEALTH (the board's pose carries no covariance: cov_diag is 0; it carries
the floor and its confidence). With --forward-pose the board's own identity (set with `insole
link set-identity`) picks the channels (INSOLE_POSE/<id>/<L|R|U>); --wearer/--foot override it. An unplugged
device is reopened every 200 ms (--max-wait S gives up after S s; default: until Ctrl-C).
  --serial DEV     tty of the board; --baud N line rate (default 921600)
  --board NAME     board description for the fusion of raw frames (sim/boards, or a path)
  --forward-pose   forward the board's pose instead of navigating its raw frames
  --max-wait S     stop when DEV stays away for S seconds
)";

volatile std::sig_atomic_t g_stop = 0;
extern "C" void on_sigint(int) { g_stop = 1; }

class Live {
public:
    Live(lcm::LCM& lc, PublishOptions opt, double rate_hz, std::optional<std::string> config_file)
        : pub_(lc, opt), rate_hz_(rate_hz), config_file_(std::move(config_file)), fusion_("", "INSOLE_INFO") {}

    void on_info(const lcm::ReceiveBuffer* rb, const std::string&) {
        ++info_msgs_;
        insole::recording_info_t m;
        if (m.decode(rb->data, 0, static_cast<int>(rb->data_size)) < 0) {
            ++malformed_;
            return;
        }
        if (have_info_ || navigator_) return;  // the first one before any sample configures the run
        info_ = m;
        have_info_ = true;
        fusion_.set_info(m.json);
    }

    void on_imu(const lcm::ReceiveBuffer* rb, const std::string&) {
        ++imu_msgs_;
        insole::imu_sample_t m;
        if (m.decode(rb->data, 0, static_cast<int>(rb->data_size)) < 0) {
            ++malformed_;
            return;
        }
        process(to_nav_sample<double>(m));
    }

    void on_checkin(const lcm::ReceiveBuffer* rb, const std::string&) {
        insole::checkin_t m;
        Checkin c;
        std::string why;
        if (m.decode(rb->data, 0, static_cast<int>(rb->data_size)) < 0) {
            ++malformed_;
            return;
        }
        if (!checkin_from_message(m, c, why)) {
            ++malformed_;
            std::fprintf(stderr, "insole live: warning: INSOLE_CHECKIN '%s' refused: %s\n", m.label.c_str(), why.c_str());
            return;
        }
        checkins_.add(c);
    }
    void set_checkin_gate(double g) { checkins_ = CheckinApplier(g); }

    void on_raw(const lcm::ReceiveBuffer* rb, const std::string&) {
        insole::raw_frame_t m;
        if (m.decode(rb->data, 0, static_cast<int>(rb->data_size)) < 0) {
            ++raw_msgs_;
            ++malformed_;
            return;
        }
        on_raw_frame(m);
    }

    // The recording info of a serial source (no INSOLE_INFO on the bus then).
    void set_info(const insole::recording_info_t& m) {
        info_ = m;
        have_info_ = true;
        fusion_.set_info(m.json);
    }
    LcmPublisher& publisher() { return pub_; }

    void on_raw_frame(const insole::raw_frame_t& m) {
        ++raw_msgs_;
        nav::ImuSample<double> s;
        try {
            if (!fusion_.fuse(m, s)) {
                ++raw_unfused_;
                return;
            }
        } catch (const std::exception&) {
            ++raw_unfused_;  // no board description yet
            return;
        }
        process(s);
    }

    void summary(double wall_s) const {
        std::fprintf(stderr,
                     "insole live: %.1f s: received %llu INSOLE_IMU, %llu INSOLE_RAW, %llu INSOLE_INFO; %llu malformed "
                     "skipped, %llu raw frames not fused; %llu samples processed, %llu outputs; published %s; "
                     "steps %u, distance %.3f m, final position N %.3f E %.3f D %.3f m\n",
                     wall_s, ull(imu_msgs_), ull(raw_msgs_), ull(info_msgs_), ull(malformed_), ull(raw_unfused_),
                     ull(samples_), ull(outputs_), pub_.summary().c_str(), last_.step_count,
                     static_cast<double>(last_.distance), last_.pos[0], last_.pos[1], last_.pos[2]);
        if (checkins_.applied() + checkins_.gated() + checkins_.refused() + checkins_.pending() > 0)
            std::fprintf(stderr, "insole live: %s\n", checkins_.summary().c_str());
    }

private:
    static unsigned long long ull(std::uint64_t v) { return static_cast<unsigned long long>(v); }

    void process(const nav::ImuSample<double>& s) {
        if (!navigator_) {
            nav::NavConfig cfg;
            double rate = rate_hz_;
            if (have_info_) {
                config::apply_recording_noise(info_.json, "INSOLE_INFO json", cfg);
                if (info_.nominal_rate_hz > 0.0) rate = info_.nominal_rate_hz;
            }
            if (config_file_) config::apply_config_file(*config_file_, cfg);
            for (const std::string& w : config::rate_warnings(cfg, rate, "live stream")) config::warn(w);
            navigator_ = std::make_unique<nav::Navigator<double>>(cfg, rate);
        }
        ++samples_;
        checkins_.before_sample(*navigator_, s.t_us, last_.mode == nav::NavMode::Navigating);
        if (!navigator_->process(s, last_)) return;
        if (!aligned_ && last_.mode == nav::NavMode::Navigating) {  // said once, when it happens
            aligned_ = true;
            std::fputs(alignment_text("insole live", navigator_->alignment(), navigator_->config()).c_str(), stderr);
        }
        ++outputs_;
        pub_.on_output(last_, navigator_->health());
    }

    LcmPublisher pub_;
    double rate_hz_;
    std::optional<std::string> config_file_;
    RawFusion<double> fusion_;
    insole::recording_info_t info_{};
    bool have_info_ = false;
    std::unique_ptr<nav::Navigator<double>> navigator_;
    nav::NavOutput<double> last_{};
    CheckinApplier checkins_{};
    bool aligned_ = false;
    std::uint64_t imu_msgs_ = 0, raw_msgs_ = 0, info_msgs_ = 0, malformed_ = 0, raw_unfused_ = 0, samples_ = 0,
                  outputs_ = 0;
};

// The board's own pose / step / health records, republished (conversion: BoardMessages).
class PoseForwarder {
public:
    // host_identity: --wearer was given, it overrides the board's own identity.
    PoseForwarder(LcmPublisher& pub, bool host_identity) : pub_(pub), host_identity_(host_identity) {}
    void on_record(const sl::DecodedRecord& r, SerialHost& host) {
        const BoardMessage m = msgs_.convert(r, host);
        switch (m.kind) {
            case BoardMessage::Kind::Pose: pub_.publish_pose(m.pose); break;
            case BoardMessage::Kind::Step: pub_.publish_step(m.step); break;
            case BoardMessage::Kind::Health: pub_.publish_health(m.health); break;
            case BoardMessage::Kind::Identity: adopt(m.identity); break;
            case BoardMessage::Kind::None: break;
        }
    }
    // The board's identity (its Identity records) sets the channels unless --wearer was given.
    void adopt(const protocol::WearerIdentity& w) {
        if (host_identity_) return;
        const protocol::WearerIdentity& cur = pub_.identity();
        if (cur.id == w.id && cur.foot == w.foot && cur.name_length() == w.name_length() &&
            std::equal(w.name, w.name + w.name_length(), cur.name))
            return;
        pub_.set_identity(w);
        std::fprintf(stderr, "insole live: the board says wearer %u '%s' foot %c: publishing on %s\n",
                     static_cast<unsigned>(w.id), std::string(w.name, w.name_length()).c_str(),
                     protocol::foot_letter(w.foot), channel_for(protocol::channel::kPose, w).c_str());
    }
    void summary(double wall_s, const SerialHost& host) const {
        const nav::NavOutput<double>& last = msgs_.last_pose();
        std::fprintf(stderr,
                     "insole live: %.1f s: forwarded %llu board poses from %s; %s; published %s; steps %u, final "
                     "position N %.3f E %.3f D %.3f m\n",
                     wall_s, static_cast<unsigned long long>(msgs_.poses()), "the serial link",
                     host.counters_text().c_str(), pub_.summary().c_str(), last.step_count, last.pos[0], last.pos[1],
                     last.pos[2]);
    }

private:
    LcmPublisher& pub_;
    bool host_identity_;
    BoardMessages msgs_;
};

int run_live_serial(const cli::ParsedArgs& args, Live& live, double duration) {
    SerialOptions so;
    so.tool = "insole live";
    so.device = args.required("--serial");
    const std::uint64_t baud = args.count("--baud", 921600);
    if (baud > 4000000 || !hal::linux_serial::SerialPort::supported_baud(static_cast<unsigned>(baud)))
        throw cli::UsageError("--baud " + std::to_string(baud) + " is not a termios rate (e.g. 115200, 921600)");
    so.baud = static_cast<unsigned>(baud);
    const bool forward = args.flag("--forward-pose");
    so.mode = forward ? sl::StreamMode::Pose : sl::StreamMode::Raw;
    so.max_wait_s = args.number("--max-wait", 0.0);
    if (so.max_wait_s < 0.0) throw cli::UsageError("--max-wait must be >= 0 (0: until Ctrl-C)");
    if (!forward) live.set_info(serial_recording_info(args.value("--board").value_or("insole_v1"), so));
    SerialHost host(so);
    PoseForwarder fwd(live.publisher(), args.value("--wearer").has_value());

    g_stop = 0;
    std::signal(SIGINT, on_sigint);
    std::signal(SIGTERM, on_sigint);
    const auto t0 = std::chrono::steady_clock::now();
    const auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
    const auto on_record = [&](const sl::DecodedRecord& r) {
        if (forward) {
            fwd.on_record(r, host);
        } else if (r.type == static_cast<std::uint8_t>(sl::RecordType::Raw)) {
            sl::RawRecord raw;
            if (sl::decode(r.payload, r.size, raw)) live.on_raw_frame(host.to_raw_frame(raw));
        }
    };
    std::string end = "stopped (signal)";
    if (host.connect(&g_stop)) {
        std::fprintf(stderr, "insole live: reading %s (%s)\n", so.device.c_str(),
                     forward ? "forwarding the board's pose" : "navigating its raw frames");
        while (!g_stop) {
            if (duration > 0.0 && elapsed() >= duration) {
                end = "--duration reached";
                break;
            }
            if (!host.poll(50, on_record)) {
                std::fprintf(stderr, "insole live: %s\n", host.error().c_str());
                if (!host.connect(&g_stop)) {
                    end = g_stop ? "stopped (signal)" : "the device did not come back within --max-wait";
                    break;
                }
            }
            if (host.counts().end_of_stream) {
                end = "the board reported the end of its stream";
                break;
            }
        }
        host.stop_stream(500);
    } else {
        end = "the device did not appear: " + host.error();
    }
    std::signal(SIGINT, SIG_DFL);
    std::signal(SIGTERM, SIG_DFL);
    if (forward) fwd.summary(elapsed(), host);
    else {
        std::fprintf(stderr, "insole live: serial %s: %llu raw records; %s\n", so.device.c_str(),
                     static_cast<unsigned long long>(host.counts().raw), host.counters_text().c_str());
        live.summary(elapsed());
    }
    std::fprintf(stderr, "insole live: %s\n", end.c_str());
    return cli::kExitOk;
}

}  // namespace

int run_live(const Args& argv_in) {
    const Args argv = normalize_lcm_option(argv_in);
    const cli::ParsedArgs args = cli::parse_args(
        argv, {{"--lcm", true}, {"--duration", true}, {"--rate", true}, {"--config", true}, {"--pose-hz", true},
               {"--serial", true}, {"--baud", true}, {"--board", true}, {"--forward-pose", false}, {"--max-wait", true},
               {"--checkin-gate", true}, kWearerOption, kFootOption});
    if (args.help) {
        std::fputs(kHelp, stdout);
        std::fputs(kIdentityHelp, stdout);
        return cli::kExitOk;
    }
    cli::expect_positionals(args, 0, "");
    const double duration = args.number("--duration", 0.0);
    const double rate = args.number("--rate", 400.0);
    PublishOptions opt;
    opt.pose_hz = args.number("--pose-hz", 0.0);
    if (duration < 0.0) throw cli::UsageError("--duration must be >= 0 (0: until SIGINT)");
    if (rate <= 0.0 || rate > 100000.0) throw cli::UsageError("--rate must be in (0, 100000]");
    if (opt.pose_hz < 0.0) throw cli::UsageError("--pose-hz must be >= 0");
    if (auto c = args.value("--config")) {
        nav::NavConfig probe;
        config::apply_config_file(*c, probe);  // reject a bad file now, not at the first sample
    }
    const std::string url = args.value("--lcm").value_or(kDefaultLcmUrl);
    const protocol::WearerIdentity identity = identity_from_args(args);

    auto lc = open_lcm(url);
    Live live(*lc, opt, rate, args.value("--config"));
    const double gate = args.number("--checkin-gate", 0.0);
    if (!(gate >= 0.0)) throw cli::UsageError("--checkin-gate must be >= 0 (0: no gate)");
    live.set_checkin_gate(gate);
    live.publisher().set_identity(identity);
    if (args.value("--serial")) return run_live_serial(args, live, duration);
    for (const char* o : {"--baud", "--board", "--max-wait"})
        if (args.value(o)) throw cli::UsageError(std::string(o) + " needs --serial");
    if (args.flag("--forward-pose")) throw cli::UsageError("--forward-pose needs --serial");
    lc->subscribe(protocol::channel::kInfo, &Live::on_info, &live);
    lc->subscribe(protocol::channel::kImu, &Live::on_imu, &live);
    lc->subscribe(protocol::channel::kRaw, &Live::on_raw, &live);
    lc->subscribe(protocol::channel::kCheckin, &Live::on_checkin, &live);

    g_stop = 0;
    std::signal(SIGINT, on_sigint);
    std::signal(SIGTERM, on_sigint);
    std::fprintf(stderr, "insole live: listening on %s\n", url.c_str());
    std::fflush(stderr);
    const auto t0 = std::chrono::steady_clock::now();
    const auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
    while (!g_stop && (duration <= 0.0 || elapsed() < duration)) {
        // A signal interrupts the wait (-1, EINTR): that is the stop request, not a failure.
        if (lc->handleTimeout(50) < 0 && !g_stop) throw std::runtime_error("LCM receive failed on " + url);
    }
    std::signal(SIGINT, SIG_DFL);
    std::signal(SIGTERM, SIG_DFL);
    live.summary(elapsed());
    return cli::kExitOk;
}

}  // namespace insole::cli
