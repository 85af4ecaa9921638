#include "checkins.hpp"
#include "cli.hpp"
#include "commands.hpp"
#include "config_json.hpp"
#include "config_ranges.hpp"
#include "nav_report.hpp"
#include "nav_sample.hpp"
#include "replay_driver.hpp"

#include "insole/nav/navigator.hpp"
#include "insole/recording/recording.hpp"
#include "insole/recording/trajectory_csv.hpp"
#include "insole/world/board.hpp"
#include "insole/world/error.hpp"
#include "insole/world/imu_calib.hpp"
#include "insole/world/raw_frame.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <utility>
#include <vector>

namespace insole::cli {
namespace {

const char kHelp[] = R"(usage: insole replay RECORDING -o TRAJ.csv [--config PARAMS.json] [--method zupt]
                     [--float | --double] [--imu-calib FILE] [--fusion-json FILE]

Run the navigator on every sample of a canonical recording and write the trajectory. A raw
recording (INSOLE_RAW frames of the 8-IMU array, e.g. from 'insole sim') is first fused with
the array fusion, configured from the "board" object of its INSOLE_INFO json. Output:
  t,x,y,z,vx,vy,vz,roll,pitch,yaw,stance,qsf,floor
(t in s, NED m, m/s, rad, 0/1 flags, floor index), one row per accepted sample.

  -o, --output F   trajectory output (the old spelling --csv still works, with a warning)
  --config FILE    parameter overrides (see 'insole config --dump'); applied on top of the
                   defaults and of the recording's own "noise" figures
  --method NAME    heading aid at quasi-static stances: zupt (default, none), qsf, iqsf, proposed
  --calib FILE     magnetometer calibration of 'insole calibrate'; 'identity': the raw field. Without
                   it a heading aid runs only on a recording whose magnetometer is calibrated at the
                   source (descriptor mag_calibration.factory); otherwise it is switched off, said so
                   in the summary, and the track is pure ZUPT's
  --detector-csv F per-stance magnetic features and detector decisions, one row per stance with
                   magnetic data: t,x,y,valid,psi_mag,psi_gyro,psi_ins,incl,mag_ut,glrt,qsf,iqsf,
                   proposed,applied,innovation,nis,suspended (radians, uT; x,y NED metres;
                   applied = heading aid; nis, suspended: its consistency fall-back)
  --steps-csv F    one row per step: t,index,dx,dy,dz,run,rise,sigma_dz,kind,floor,floor_conf
                   (NED m; rise = height gained before the level constraint, m; sigma_dz the
                   step's own height std; kind 0 unknown, 1 level, 2/3 stair up/down, 4/5 ramp
                   up/down)
  --imu-calib FILE per-IMU bias/scale/misalignment calibration of the array fusion
                   (format insole-imu-calib/1, see docs/usage.md#imu-calib)
  --fusion-json F  write the array fusion's exclusion episodes per IMU and magnetometer (JSON)
  --checkins FILE  known points (t_s,north_m,east_m,down_m,sigma_n_m,sigma_e_m,sigma_d_m,label,
                   docs/usage.md#check-ins), each applied as a position fix
                   (Navigator::position_fix) before the first sample at or after its time
  --checkin-gate X chi2 gate of those fixes (3 degrees of freedom, e.g. 11.34 = 99 %; default
                   0: no gate, a check-in is trusted)
  --float          run the core in single precision
  --double         run the core in double precision (default)
  --lcm [URL]      also publish on LCM (default udpm://239.255.76.67:7667?ttl=0, stays on this
                   host): INSOLE_POSE and INSOLE_DETECTOR for every output row (the CSV's rows),
                   INSOLE_STEP per step event, INSOLE_HEALTH at 1 Hz of sample time. Sends never
                   wait for a listener; failed sends are counted in the summary
  --pose-hz HZ     decimate INSOLE_POSE to HZ on the sample clock (e.g. 50, the CAN rate)
  --lcm-batch N    every output on INSOLE_POSE_BATCH / INSOLE_DETECTOR_BATCH, N per message (the
                   affordable full rate, see `insole lcm-bench`); INSOLE_POSE then at --pose-hz
                   (default 50) and no per-sample INSOLE_DETECTOR
  --candump-out F  also write the board's CAN stream (protocol Streamer: pose 50 Hz, steps,
                   health + heartbeat 1 Hz) as a candump log, timestamps = sample time
  --speed X        pace the samples at X times real time (1 real time; default 0, as fast as
                   possible)
  With --lcm or --candump-out, -o may be left out.

Bad samples (non-finite, time not increasing) are skipped and reported. A truncated or
corrupted recording is processed up to the damage, then the command exits with status 3.
)";

constexpr std::size_t kMaxWarningsShown = 10;

// Exclusion episodes of the array fusion, per IMU (accel/gyro) and per magnetometer.
class FusionLog {
public:
    struct Episode {
        std::int64_t from_frame = 0, from_t_us = 0, to_frame = -1;  // to_frame -1: still open
        unsigned reasons = 0;                                        // union of kImuHealth* bits
    };
    static constexpr std::size_t kMaxEpisodes = 200;

    void set_counters(const nav::FusionCounters& c) { counters_ = c; }
    void on_frame(const insole::raw_frame_t& raw, const nav::FusionHealth& h) {
        ++frames_;
        for (int i = 0; i < nav::kArrayImuCount; ++i) {
            const auto bit = static_cast<std::uint8_t>(1u << i);
            track(imu_[i], (h.excluded & bit) != 0, raw, h.reason[i] & nav::kImuHealthFaultBits);
            track(mag_[i], (h.mag_excluded & bit) != 0, raw, h.reason[i] & nav::kImuHealthMagFault);
        }
        excluded_ = h.excluded;
    }
    std::uint8_t excluded() const { return excluded_; }

    // "IMU 3 excluded 2 times, 1234 frames (dead), first at frame 48000 (t 120.000 s)".
    std::string summary() const {
        std::string s;
        for (int i = 0; i < nav::kArrayImuCount; ++i) {
            s += line("IMU", i, imu_[i]);
            s += line("mag", i, mag_[i]);
        }
        return s.empty() ? "no IMU or magnetometer excluded" : s.substr(2);
    }

    nlohmann::json json() const {
        const auto one = [](const Series& t) {
            nlohmann::json eps = nlohmann::json::array();
            for (const auto& e : t.episodes)
                eps.push_back({{"from_frame", e.from_frame}, {"from_t_us", e.from_t_us}, {"to_frame", e.to_frame},
                               {"reasons", reason_text(e.reasons)}});
            return nlohmann::json{{"excluded_frames", t.frames}, {"episodes", t.count}, {"first", eps}};
        };
        nlohmann::json imus = nlohmann::json::array();
        for (int i = 0; i < nav::kArrayImuCount; ++i)
            imus.push_back({{"index", i}, {"imu", one(imu_[i])}, {"mag", one(mag_[i])},
                            {"accel_beyond_gate", counters_.accel_gated[i]}, {"gyro_beyond_gate", counters_.gyro_gated[i]},
                            {"mag_beyond_gate", counters_.mag_gated[i]}});
        return {{"frames", frames_}, {"imus", imus}};
    }

    static std::string reason_text(unsigned r) {
        static const std::pair<unsigned, const char*> names[] = {
            {nav::kImuHealthDead, "dead"},           {nav::kImuHealthStuck, "stuck"},
            {nav::kImuHealthSaturated, "saturated"}, {nav::kImuHealthAccelOutlier, "accel outlier"},
            {nav::kImuHealthGyroOutlier, "gyro outlier"}, {nav::kImuHealthMagFault, "mag fault"}};
        std::string s;
        for (const auto& [bit, name] : names)
            if (r & bit) s += (s.empty() ? "" : "+") + std::string(name);
        return s;
    }

private:
    struct Series {
        std::vector<Episode> episodes;
        std::uint64_t frames = 0, count = 0;
        bool open = false;
    };
    void track(Series& t, bool on, const insole::raw_frame_t& raw, unsigned reasons) {
        if (on) {
            ++t.frames;
            if (!t.open) {
                t.open = true;
                ++t.count;
                if (t.episodes.size() < kMaxEpisodes) t.episodes.push_back({raw.frame, raw.t_us, -1, 0});
            }
            if (t.count <= kMaxEpisodes) t.episodes.back().reasons |= reasons;
        } else if (t.open) {
            t.open = false;
            if (t.count <= kMaxEpisodes) t.episodes.back().to_frame = raw.frame;
        }
    }
    static std::string line(const char* what, int i, const Series& t) {
        if (t.count == 0) return "";
        unsigned r = 0;
        for (const auto& e : t.episodes) r |= e.reasons;
        char b[256];
        std::snprintf(b, sizeof b, "%s%s %d excluded %llu times, %llu frames (%s), first at frame %lld (t %.3f s)",
                      "; ", what, i, static_cast<unsigned long long>(t.count), static_cast<unsigned long long>(t.frames),
                      reason_text(r).c_str(), static_cast<long long>(t.episodes.front().from_frame),
                      static_cast<double>(t.episodes.front().from_t_us) * 1e-6);
        return b;
    }
    Series imu_[nav::kArrayImuCount], mag_[nav::kArrayImuCount];
    nav::FusionCounters counters_{};
    std::uint64_t frames_ = 0;
    std::uint8_t excluded_ = 0;
};

struct ReplayResult {
    std::uint64_t rows = 0;
    std::uint64_t stance_rows = 0;
    nav::HealthCounters health{};
    nav::AlignmentReport<double> alignment{};
    Eigen::Vector3d final_gyro_bias = Eigen::Vector3d::Zero();
    double heading_offset_rad = 0.0, heading_offset_var = 0.0;  // Navigator::heading_offset()
    std::uint32_t steps = 0;
    double distance_m = 0.0;
    std::array<double, 3> final_pos_m{};
    std::uint64_t raw_frames = 0;
    std::uint64_t raw_frames_unfused = 0;  // no live IMU in the frame
    // The vertical channel at the end (NavOutput's floor fields).
    int floor = 0;
    double floor_confidence = 0.0, climbed_m = 0.0, descended_m = 0.0, lift_dz_m = 0.0, final_sigma_z_m = 0.0;
    unsigned stairs_up = 0, stairs_down = 0;
    bool height_observed = true;
    FusionLog fusion;
};

template <typename S> recording::TrajectoryRow to_row(const nav::NavOutput<S>& out) {
    recording::TrajectoryRow r;
    r.t_s = static_cast<double>(out.t_us) * 1e-6;
    for (int i = 0; i < 3; ++i) {
        r.pos_m[static_cast<std::size_t>(i)] = static_cast<double>(out.pos[i]);
        r.vel_m_s[static_cast<std::size_t>(i)] = static_cast<double>(out.vel[i]);
        r.euler_rad[static_cast<std::size_t>(i)] = static_cast<double>(out.euler[i]);
    }
    r.stance = out.stance;
    r.qsf = out.qsf;
    r.floor = out.floor;
    return r;
}

bool finite(const recording::TrajectoryRow& r) {
    const auto ok = [](const std::array<double, 3>& v) {
        return std::all_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); });
    };
    return ok(r.pos_m) && ok(r.vel_m_s) && ok(r.euler_rad);
}

// An optional side output: nothing when the path is empty, else the file with its header line.
class OptionalCsv {
public:
    OptionalCsv(const std::string& path, const char* what, const char* header) : path_(path) {
        if (path.empty()) return;
        f_ = std::fopen(path.c_str(), "w");
        if (!f_) throw std::runtime_error(path + ": cannot write the " + what);
        std::fprintf(f_, "%s\n", header);
    }
    ~OptionalCsv() {
        if (f_) std::fclose(f_);
    }
    OptionalCsv(const OptionalCsv&) = delete;
    OptionalCsv& operator=(const OptionalCsv&) = delete;
    void close() {
        if (f_ && std::fclose(f_) != 0) {
            f_ = nullptr;
            throw std::runtime_error(path_ + ": write failed");
        }
        f_ = nullptr;
    }

protected:
    std::string path_;
    std::FILE* f_ = nullptr;
};

// --detector-csv: one row per stance with magnetic data (the plots of tools/plots read it).
class DetectorCsv : public OptionalCsv {
public:
    static constexpr const char* kHeader =
        "t,x,y,valid,psi_mag,psi_gyro,psi_ins,incl,mag_ut,glrt,qsf,iqsf,proposed,applied,innovation,nis,suspended";
    explicit DetectorCsv(const std::string& path) : OptionalCsv(path, "detector CSV", kHeader) {}
    template <typename S> void on_output(const nav::NavOutput<S>& o) {
        if (!f_ || !o.mag_event) return;
        const auto d = [](S v) { return static_cast<double>(v); };
        std::fprintf(f_, "%.6f,%.4f,%.4f,%d,%.6f,%.6f,%.6f,%.6f,%.4f,%.6g,%d,%d,%d,%d,%.6f,%.6g,%d\n",
                     static_cast<double>(o.t_us) * 1e-6, d(o.pos.x()), d(o.pos.y()), o.mag_valid ? 1 : 0,
                     d(o.mag_heading), d(o.gyro_heading), d(o.ins_heading), d(o.mag_inclination), d(o.mag_magnitude),
                     d(o.mag_glrt), o.det_qsf ? 1 : 0, o.det_iqsf ? 1 : 0, o.det_proposed ? 1 : 0, o.qsf ? 1 : 0,
                     d(o.heading_innovation), d(o.heading_nis), o.heading_suspended ? 1 : 0);
        ++rows_;
    }
    std::uint64_t rows() const { return rows_; }

private:
    std::uint64_t rows_ = 0;
};

// --steps-csv: one row per step event, with the height aid's class (the measurement of
// docs/results.md#height-aid).
class StepsCsv : public OptionalCsv {
public:
    explicit StepsCsv(const std::string& path)
        : OptionalCsv(path, "steps CSV", "t,index,dx,dy,dz,run,rise,sigma_dz,kind,floor,floor_conf") {}
    template <typename S> void on_output(const nav::NavOutput<S>& o) {
        if (!f_ || !o.step_event) return;
        const auto d = [](S v) { return static_cast<double>(v); };
        const nav::StepEvent<S>& e = o.step;
        const double var = d(e.cov(nav::StepState::dp.idx + 2, nav::StepState::dp.idx + 2));
        std::fprintf(f_, "%.6f,%u,%.4f,%.4f,%.4f,%.4f,%.4f,%.5f,%u,%d,%.3f\n", static_cast<double>(e.t_us) * 1e-6, e.index,
                     d(e.dp.x()), d(e.dp.y()), d(e.dp.z()), std::hypot(d(e.dp.x()), d(e.dp.y())), d(e.rise),
                     var > 0.0 ? std::sqrt(var) : 0.0, static_cast<unsigned>(e.kind), o.floor, d(o.floor_confidence));
    }
};

template <typename S>
ReplayResult run(recording::RecordingReader& reader, const std::string& path, const nav::NavConfig& cfg,
                 recording::TrajectoryCsvWriter& csv, ReplayExtras& extras, const nav::MagCalibration<double>& cal,
                 DetectorCsv& det, StepsCsv& steps_csv, const std::string& imu_calib, CheckinApplier& checkins) {
    auto navigator = std::make_unique<nav::Navigator<S>>(cfg, reader.info().nominal_rate_hz);
    navigator->set_mag_calibration(cal.template cast<S>());
    ReplayResult res;
    RawFusion<S> raw(reader.info().json, path + ": INSOLE_INFO json",
                     reader.info().nominal_rate_hz > 0.0 ? reader.info().nominal_rate_hz : 400.0);
    if (!imu_calib.empty()) raw.set_calibration_file(imu_calib);
    std::uint8_t alive = 0;
    recording::Record rec;
    const recording::Sample& s = rec.imu;
    nav::NavOutput<S> out;
    nav::ImuSample<S> in;
    while (reader.next(rec)) {
        if (rec.kind == recording::Record::Kind::Raw) {
            ++res.raw_frames;
            rec.imu.event_number = rec.event_number;
            rec.imu.imu.source_row = rec.raw.frame;
            rec.imu.imu.t_us = rec.raw.t_us;
            const bool fused = raw.fuse(rec.raw, in);
            res.fusion.on_frame(rec.raw, raw.fusion()->health());
            alive = 0;
            for (int i = 0; i < nav::kArrayImuCount; ++i)
                if (rec.raw.imu_status[i] & nav::kImuAlive) alive = static_cast<std::uint8_t>(alive | (1u << i));
            if (!fused) {
                ++res.raw_frames_unfused;
                continue;
            }
        } else {
            in = to_nav_sample<S>(s.imu);
        }
        extras.pacer.wait(in.t_us);
        checkins.before_sample(*navigator, in.t_us, out.mode == nav::NavMode::Navigating);
        if (!navigator->process(in, out)) continue;
        const recording::TrajectoryRow row = to_row(out);
        if (!finite(row))
            throw std::runtime_error(path + ": event " + std::to_string(s.event_number) + " (source row " +
                                     std::to_string(s.imu.source_row) + ", t_us " + std::to_string(s.imu.t_us) +
                                     "): the navigator produced a non-finite output; stopped, " +
                                     std::to_string(res.rows) + " rows written");
        csv.write(row);
        extras.on_output(out, navigator->health(), alive, res.fusion.excluded(),
                         raw.fusion() ? &raw.fusion()->health() : nullptr);
        det.on_output(out);
        steps_csv.on_output(out);
        ++res.rows;
        res.stance_rows += row.stance ? 1 : 0;
        res.steps = out.step_count;
        res.distance_m = static_cast<double>(out.distance);
        res.final_pos_m = row.pos_m;
        res.floor = out.floor;
        res.floor_confidence = static_cast<double>(out.floor_confidence);
        res.final_sigma_z_m = std::sqrt(static_cast<double>(out.p_diag(nav::State::pos.idx + 2)));
    }
    res.health = navigator->health();
    const nav::HeightSummary<S> hs = navigator->height_summary();
    res.stairs_up = hs.stairs_up;
    res.stairs_down = hs.stairs_down;
    res.climbed_m = static_cast<double>(hs.climbed_m);
    res.descended_m = static_cast<double>(hs.descended_m);
    res.lift_dz_m = static_cast<double>(hs.lift_dz);
    res.height_observed = hs.height_observed;
    res.alignment = navigator->alignment().template cast<double>();
    res.final_gyro_bias = navigator->state().bg.template cast<double>();
    res.heading_offset_rad = static_cast<double>(navigator->heading_offset());
    res.heading_offset_var = static_cast<double>(navigator->heading_offset_var());
    if (raw.fusion()) res.fusion.set_counters(raw.fusion()->counters());
    return res;
}

nav::NavConfig build_config(const recording::RecordingReader& reader, const std::string& path,
                            const std::optional<std::string>& config_file) {
    nav::NavConfig cfg;
    config::apply_recording_noise(reader.info().json, path + ": INSOLE_INFO json", cfg);
    if (config_file) config::apply_config_file(*config_file, cfg);
    return cfg;
}

void print_warnings(const recording::ReadReport& rep) {
    const std::size_t shown = std::min(rep.problems.size(), kMaxWarningsShown);
    for (std::size_t i = 0; i < shown; ++i) std::fprintf(stderr, "insole replay: warning: %s\n", rep.problems[i].c_str());
    if (rep.problem_count > shown)
        std::fprintf(stderr, "insole replay: warning: ... and %llu more\n",
                     static_cast<unsigned long long>(rep.problem_count - shown));
    for (const auto& [channel, n] : rep.unknown_channels)
        std::fprintf(stderr, "insole replay: note: skipped %llu events on unknown channel '%s'\n",
                     static_cast<unsigned long long>(n), channel.c_str());
    if (!rep.damage.empty())
        std::fprintf(stderr, "insole replay: warning: %s; processed the valid part before it\n", rep.damage.c_str());
}

std::string dropped_text(const recording::ReadReport& rep, std::uint64_t by_navigator) {
    const std::uint64_t total = rep.samples_rejected() + by_navigator;
    std::string s = std::to_string(total) + " dropped";
    if (total == 0) return s;
    std::string why;
    const auto add = [&why](std::uint64_t n, const char* what) {
        if (n != 0) why += (why.empty() ? "" : ", ") + std::to_string(n) + " " + what;
    };
    add(rep.nonfinite_samples, "non-finite");
    add(rep.time_not_increasing, "time not increasing");
    add(rep.undecodable_events, "undecodable");
    add(by_navigator, "by the navigator");
    return s + " (" + why + ")";
}

// The vertical channel: floor, stairs, level constraints and what a lift ride leaves unknown.
std::string height_text(const char* who, const ReplayResult& res, const nav::NavConfig& cfg, double rate_hz) {
    char b[640];
    const nav::HealthCounters& h = res.health;
    std::snprintf(b, sizeof b,
                  "%s: height: final floor %d (confidence %.2f, %s), height std %.3f m; %u level, %u stair "
                  "(%u up %.2f m, %u down %.2f m), %u ramp steps; %u level constraints%s\n",
                  who, res.floor, res.floor_confidence,
                  cfg.height.floor_heights_m.count >= 2 ? "from the site's storey heights" : "from the levels walked",
                  res.final_sigma_z_m, h.height_level_steps, h.height_stair_steps, res.stairs_up, res.climbed_m,
                  res.stairs_down, res.descended_m, h.height_ramp_steps, h.height_updates,
                  cfg.height.aid ? "" : " (height.aid off)");
    std::string s = b;
    if (h.lift_rides > 0) {
        std::snprintf(b, sizeof b,
                      "%s: height: %u lift ride(s) (vertical motion with the foot still, %.1f s): height change %+.2f m "
                      "is the accelerometer's integral, not observed; %s\n",
                      who, h.lift_rides, static_cast<double>(h.lift_samples) / (rate_hz > 0.0 ? rate_hz : 400.0), -res.lift_dz_m,
                      res.height_observed ? "a known level was walked on since, the floor is matched to it"
                                          : "no known level since: the floor is a guess (confidence capped at 0.5)");
        s += b;
    }
    return s;
}

std::string fusion_text(const ReplayResult& res) {
    if (res.raw_frames == 0) return "";
    return "; " + std::to_string(res.raw_frames) + " raw frames fused from the 8-IMU array" +
           (res.raw_frames_unfused ? " (" + std::to_string(res.raw_frames_unfused) + " without a live IMU, dropped)" : "");
}

// Timestamp gaps, jitter, duplicates and reversals the reader saw (issue 20: in the summary line,
// not only in a JSON). Gaps and jitter are against INSOLE_INFO nominal_rate_hz.
std::string timing_text(const recording::ReadReport& rep, double nominal_hz) {
    char b[320];
    const std::uint64_t reversed = rep.time_not_increasing - rep.time_duplicates;
    std::snprintf(b, sizeof b,
                  "; timing at %.6g Hz: periods %.3f-%.3f ms, %llu gaps > 1.5 periods, %llu off by > 10 %%, "
                  "%llu duplicate and %llu reversed timestamps (dropped)",
                  nominal_hz, static_cast<double>(rep.period_min_us) * 1e-3, static_cast<double>(rep.period_max_us) * 1e-3,
                  static_cast<unsigned long long>(rep.time_gaps), static_cast<unsigned long long>(rep.time_jitter),
                  static_cast<unsigned long long>(rep.time_duplicates), static_cast<unsigned long long>(reversed));
    return b;
}

// The stances the false-stance guard refused (NavConfig::false_stance_swing_s), when there were any.
std::string guard_text(const nav::HealthCounters& h) {
    if (h.false_stances_rejected == 0u) return {};
    return " (" + std::to_string(h.false_stances_rejected) + " stances early in a swing at speed refused)";
}

void print_summary(const std::string& path, const recording::ReadReport& rep, const ReplayResult& res,
                   double nominal_hz) {
    const std::uint64_t read = rep.samples_accepted + rep.raw_frames_accepted + rep.samples_rejected();
    const double stance_pct = res.rows ? 100.0 * static_cast<double>(res.stance_rows) / static_cast<double>(res.rows) : 0.0;
    std::fprintf(stderr,
                 "insole replay: %s: %llu samples read, %s, %llu unknown-channel events; stance %.1f %%, "
                 "%u steps%s, distance %.3f m, final position N %.3f E %.3f D %.3f m%s%s%s\n",
                 path.c_str(), static_cast<unsigned long long>(read),
                 dropped_text(rep, rep.samples_accepted + res.raw_frames - res.raw_frames_unfused - res.rows).c_str(),
                 static_cast<unsigned long long>(rep.unknown_channel_events), stance_pct, res.steps,
                 guard_text(res.health).c_str(), res.distance_m,
                 res.final_pos_m[0], res.final_pos_m[1], res.final_pos_m[2],
                 rep.damage.empty() ? "" : " (recording damaged)", fusion_text(res).c_str(),
                 timing_text(rep, nominal_hz).c_str());
}

// The heading offset delta (psi_mag + D = psi + delta) the filter estimated, and which frame the
// output is in.
std::string heading_offset_text(const nav::NavConfig& cfg, const ReplayResult& res) {
    const double deg = 180.0 / nav::kPi, d = cfg.mag.declination_rad * deg;
    char b[400];
    if (cfg.mag.initial_heading_from_mag && res.health.heading_initialised)
        std::snprintf(b, sizeof b, "insole replay: frame: MAGNETIC north%s (the start heading came from the "
                      "magnetometer; a declination or calibration error turns the whole track)\n",
                      cfg.mag.declination_rad != 0.0 ? " plus the configured declination" : "");
    else if (res.heading_offset_var >= 0.99 * cfg.mag.offset_sigma_rad * cfg.mag.offset_sigma_rad &&
             cfg.mag.offset_sigma_rad > 0.0)
        std::snprintf(b, sizeof b, "insole replay: heading offset not estimated (no heading update): the frame is the "
                      "start heading's; declination %.2f deg configured\n", d);
    else
        std::snprintf(b, sizeof b, "insole replay: heading offset (magnetic heading + declination %.2f deg - track "
                      "heading) estimated %+.2f +- %.2f deg (1 sigma; prior %.1f deg%s); frame: the start heading's\n",
                      d, res.heading_offset_rad * deg, std::sqrt(std::max(res.heading_offset_var, 0.0)) * deg,
                      cfg.mag.offset_sigma_rad * deg,
                      cfg.mag.offset_sigma_rad >= 3.0 ? ": unknown, learnt from the first quasi-static stances" : "");
    return b;
}


}  // namespace

int run_replay(const Args& argv) {
    const cli::ParsedArgs args = cli::parse_args(
        normalize_lcm_option(argv), {{"--lcm", true}, {"--pose-hz", true}, {"--lcm-batch", true}, {"--candump-out", true},
        {"--speed", true}, {"--output", true, "-o", "--csv"}, {"--config", true}, {"--method", true}, {"--calib", true},
        {"--float"}, {"--double"}, {"--detector-csv", true}, {"--steps-csv", true}, {"--imu-calib", true},
        {"--fusion-json", true}, {"--checkins", true}, {"--checkin-gate", true}, kWearerOption, kFootOption});
    if (args.help) {
        std::fputs(kHelp, stdout);
        std::fputs(kIdentityHelp, stdout);
        return cli::kExitOk;
    }
    cli::expect_positionals(args, 1, "RECORDING");
    const std::string path = args.positional[0];
    if (!args.value("--output") && !args.value("--lcm") && !args.value("--candump-out"))
        throw cli::UsageError("give -o TRAJ.csv (and/or --lcm, --candump-out)");
    const std::string csv_path = args.value("--output").value_or("/dev/null");
    ReplayExtras extras;
    extras.pacer = Pacer(parse_speed(args.value("--speed"), 0.0));
    if (const auto url = args.value("--lcm")) {
        PublishOptions opt;
        const std::uint64_t batch = args.count("--lcm-batch", 0);
        if (batch > 10000) throw cli::UsageError("--lcm-batch must be in [0, 10000]");
        opt.batch = static_cast<int>(batch);
        opt.pose_hz = args.number("--pose-hz", batch > 0 ? 50.0 : 0.0);
        if (opt.pose_hz < 0.0) throw cli::UsageError("--pose-hz must be >= 0 (0: every output)");
        extras.lcm = std::make_unique<LcmPublisher>(*url, opt);
        extras.lcm->set_identity(identity_from_args(args));
    } else if (args.value("--pose-hz") || args.value("--lcm-batch")) {
        throw cli::UsageError("--pose-hz and --lcm-batch need --lcm");
    } else if (args.value("--wearer") || args.value("--foot")) {
        throw cli::UsageError("--wearer and --foot need --lcm");
    }
    if (const auto f = args.value("--candump-out")) extras.candump = std::make_unique<CandumpSink>(*f);
    const std::uint32_t method = cli::heading_method(args.value("--method").value_or("zupt"));
    if (args.flag("--float") && args.flag("--double")) throw cli::UsageError("--float and --double exclude each other");
    const bool use_float = args.flag("--float");

    recording::RecordingReader reader(path);
    nav::NavConfig cfg = build_config(reader, path, args.value("--config"));
    if (args.value("--method")) cfg.mag.method = method;
    const config::MagCalibrationChoice mag =
        config::choose_mag_calibration(args.value("--calib"), reader.info().json, path + ": INSOLE_INFO json", cfg);
    const nav::MagCalibration<double>& cal = mag.cal;
    for (const std::string& w : config::rate_warnings(cfg, reader.info().nominal_rate_hz, path)) config::warn(w);
    recording::TrajectoryCsvWriter csv(csv_path);
    DetectorCsv det(args.value("--detector-csv").value_or(""));
    StepsCsv steps_csv(args.value("--steps-csv").value_or(""));
    const std::string imu_calib = args.value("--imu-calib").value_or("");
    if (!imu_calib.empty()) {  // fail on a bad file before reading anything
        try {
            world::load_imu_calibration(imu_calib, nav::RobustFusionConfig<double>{});
        } catch (const world::WorldError& e) {
            throw cli::UsageError(e.what());
        }
    }
    const double gate = args.number("--checkin-gate", 0.0);
    if (!(gate >= 0.0)) throw cli::UsageError("--checkin-gate must be >= 0 (0: no gate)");
    CheckinApplier checkins(gate);
    if (const auto f = args.value("--checkins"))
        for (const Checkin& c : load_checkins(*f)) checkins.add(c);
    const ReplayResult res = use_float ? run<float>(reader, path, cfg, csv, extras, cal, det, steps_csv, imu_calib, checkins)
                                       : run<double>(reader, path, cfg, csv, extras, cal, det, steps_csv, imu_calib, checkins);
    csv.close();
    det.close();
    steps_csv.close();
    if (args.value("--detector-csv"))
        std::fprintf(stderr, "insole replay: wrote %llu stance rows to %s\n", static_cast<unsigned long long>(det.rows()),
                     args.value("--detector-csv")->c_str());
    extras.finish("insole replay");
    print_warnings(reader.report());
    print_summary(path, reader.report(), res, reader.info().nominal_rate_hz);
    std::fputs(alignment_text("insole replay", res.alignment, cfg).c_str(), stderr);
    std::fputs(gyro_bias_text("insole replay", res.alignment, res.final_gyro_bias, res.health, cfg).c_str(), stderr);
    if (res.raw_frames) std::fprintf(stderr, "insole replay: array fusion: %s\n", res.fusion.summary().c_str());
    if (args.value("--checkins")) std::fprintf(stderr, "insole replay: %s\n", checkins.summary().c_str());
    std::fputs(height_text("insole replay", res, cfg, reader.info().nominal_rate_hz).c_str(), stderr);
    if (const auto f = args.value("--fusion-json")) {
        std::FILE* out = std::fopen(f->c_str(), "w");
        if (!out) throw std::runtime_error(*f + ": cannot create");
        const std::string text = res.fusion.json().dump(1) + "\n";
        const bool ok = std::fwrite(text.data(), 1, text.size(), out) == text.size();
        if (std::fclose(out) != 0 || !ok) throw std::runtime_error(*f + ": write failed");
    }
    if (mag.aid_off)
        std::fprintf(stderr, "insole replay: heading aid %s: 0 detections, 0 updates: %s\n",
                     cli::heading_method_name(mag.requested_method), mag.note.c_str());
    else if (!mag.note.empty() && cfg.mag.method != 0)
        std::fprintf(stderr, "insole replay: %s\n", mag.note.c_str());
    if (cfg.mag.method != 0)
        std::fprintf(stderr, "insole replay: heading aid %s: %u stances with magnetic features, %u missing, %u implausible "
                     "|m|, %u detections, %u updates, %u rejected by the gate, %u suspended (%u suspensions by the "
                     "consistency test)%s\n", cli::heading_method_name(cfg.mag.method),
                     res.health.mag_stances, res.health.mag_stances_missing, res.health.mag_rejected_magnitude,
                     res.health.heading_detections, res.health.heading_updates, res.health.heading_rejected_gate,
                     res.health.heading_suspended, res.health.heading_suspensions,
                     !cfg.mag.initial_heading_from_mag ? ""
                     : res.health.heading_initialised ? "; start heading set from the magnetometer"
                                                      : "; start heading NOT set (no quasi-static stance)");
    if (cfg.mag.method != 0) std::fputs(heading_offset_text(cfg, res).c_str(), stderr);
    return reader.report().damage.empty() ? cli::kExitOk : cli::kExitDamaged;
}

}  // namespace insole::cli
