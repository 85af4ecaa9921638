// `insole smooth`: the after-the-mission track (issue 23), a fixed-interval RTS smoother over the
// causal navigator's filter (smoother.hpp), with optional check-ins at known points.
#include "checkins.hpp"
#include "cli.hpp"
#include "commands.hpp"
#include "config_json.hpp"
#include "replay_driver.hpp"
#include "smoother.hpp"

#include "insole/nav/navigator.hpp"
#include "insole/recording/trajectory_csv.hpp"

#include <sys/resource.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>

namespace insole::cli {
namespace {

const char kHelp[] = R"(usage: insole smooth RECORDING -o SMOOTHED.csv [--config PARAMS.json] [--method zupt]
                     [--calib FILE] [--imu-calib FILE] [--checkins FILE] [--causal-csv F]
                     [--zupt-heading constrained|navigator] [--heading-offset causal|final]

After the mission: run the causal navigator over the whole recording (exactly what 'insole replay'
does, same options), then a fixed-interval Rauch-Tung-Striebel smoother backwards over its
error-state filter, and write the smoothed trajectory. Output: the trajectory CSV of 'insole
replay -o' plus two columns,
  t,x,y,z,vx,vy,vz,roll,pitch,yaw,stance,qsf,sigma_h,sigma_v
sigma_h = sqrt(var_north + var_east), sigma_v = sqrt(var_down): the smoothed 1-sigma position
uncertainty in m (docs/usage.md#smooth).

  -o, --output F   smoothed trajectory
  --config FILE    parameter overrides, as 'insole replay'
  --method NAME    heading aid of the forward pass: zupt (default), qsf, iqsf, proposed
  --calib FILE     magnetometer calibration of 'insole calibrate'; 'identity': the raw field (without
                   it a heading aid needs a recording calibrated at the source, as in replay)
  --imu-calib FILE per-IMU calibration of the array fusion (raw recordings)
  --checkins FILE  known points (t_s,north_m,east_m,down_m,sigma_n_m,sigma_e_m,sigma_d_m,label,
                   docs/usage.md#check-ins): position measurements of the smoother only; the
                   forward pass stays the causal navigator's
  --causal-csv F   also write the forward (causal) trajectory, identical to 'insole replay -o'
  --chunk N        transitions per recomputed chunk of the backward pass (default 2048)
  --zupt-heading M what the ZUPTs tell the smoother about the heading: 'constrained' (nothing, as
                   in the true system: the observability-constrained ZUPT) or 'navigator' (the
                   navigator's own linearisation, which lends them heading information they do
                   not have). Default: constrained (docs/algorithms.md#smoother-oc)
  --heading-offset W which heading offset the smoother takes the magnetic heading fixes against:
                   'causal' (default: each fix's own, as the navigator took it) or 'final' (the
                   offset filter's estimate at the end, which has seen every fix;
                   docs/algorithms.md#smoother-offset)

Prints the forward and backward times, the record's size and the peak resident memory.
)";

double peak_rss_mb() {
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    return static_cast<double>(u.ru_maxrss) / 1024.0;  // Linux: kB
}

recording::TrajectoryRow row_of(const smooth::SmoothedRow& s) {
    recording::TrajectoryRow r;
    r.t_s = static_cast<double>(s.t_us) * 1e-6;
    const Eigen::Quaterniond q(s.q[0], s.q[1], s.q[2], s.q[3]);
    const Eigen::Vector3d e = nav::euler_from_dcm<double>(q.normalized().toRotationMatrix());
    for (std::size_t i = 0; i < 3; ++i) {
        r.pos_m[i] = s.p[i];
        r.vel_m_s[i] = static_cast<double>(s.v[i]);
        r.euler_rad[i] = e[static_cast<Eigen::Index>(i)];
    }
    r.stance = s.stance;
    r.qsf = s.qsf;
    return r;
}

void write_smoothed(const std::string& path, const std::deque<smooth::SmoothedRow>& rows) {
    std::FILE* f = std::fopen(path.c_str(), "w");
    if (!f) throw std::runtime_error(path + ": cannot open for writing");
    bool ok = std::fprintf(f, "%s,sigma_h,sigma_v\n", recording::kTrajectoryCsvHeaderNoFloor.c_str()) > 0;
    for (const smooth::SmoothedRow& s : rows) {
        const recording::TrajectoryRow r = row_of(s);
        for (const auto& v : {r.pos_m, r.vel_m_s, r.euler_rad})
            for (const double x : v)
                if (!std::isfinite(x)) {
                    std::fclose(f);
                    throw std::runtime_error(path + ": the smoother produced a non-finite value at t " +
                                             std::to_string(r.t_s) + " s; nothing more written");
                }
        ok = ok && std::fprintf(f, "%.6f,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%d,%d,%.6g,%.6g\n", r.t_s,
                                r.pos_m[0], r.pos_m[1], r.pos_m[2], r.vel_m_s[0], r.vel_m_s[1], r.vel_m_s[2],
                                r.euler_rad[0], r.euler_rad[1], r.euler_rad[2], r.stance ? 1 : 0, r.qsf ? 1 : 0,
                                static_cast<double>(s.sigma_h), static_cast<double>(s.sigma_v)) > 0;
    }
    if (std::fclose(f) != 0 || !ok) throw std::runtime_error(path + ": write failed");
}

}  // namespace

int run_smooth(const Args& argv) {
    const ParsedArgs args = parse_args(argv, {{"--output", true, "-o"}, {"--config", true}, {"--method", true},
                                              {"--calib", true}, {"--imu-calib", true}, {"--checkins", true},
                                              {"--causal-csv", true}, {"--chunk", true},
                                              {"--zupt-heading", true}, {"--heading-offset", true}});
    if (args.help) {
        std::fputs(kHelp, stdout);
        return kExitOk;
    }
    expect_positionals(args, 1, "RECORDING");
    const std::string path = args.positional[0];
    const std::string out_path = args.required("--output");
    const std::uint64_t chunk = args.count("--chunk", 2048);
    if (chunk < 1 || chunk > 1000000) throw UsageError("--chunk must be in [1, 1000000]");
    CheckinQueue checkins(args.value("--checkins") ? load_checkins(*args.value("--checkins")) : std::vector<Checkin>{});

    const auto t0 = std::chrono::steady_clock::now();
    ReplayDriver<double> drv(path, 0.0);
    if (const auto f = args.value("--imu-calib")) drv.set_calibration_file(*f);
    nav::NavConfig cfg;
    config::apply_recording_noise(drv.reader().info().json, path + ": INSOLE_INFO json", cfg);
    if (const auto f = args.value("--config")) config::apply_config_file(*f, cfg);
    if (const auto m = args.value("--method")) cfg.mag.method = heading_method(*m);
    const config::MagCalibrationChoice mag =
        config::choose_mag_calibration(args.value("--calib"), drv.reader().info().json, path + ": INSOLE_INFO json", cfg);
    if (!mag.note.empty() && (mag.aid_off || cfg.mag.method != 0))
        std::fprintf(stderr, "insole smooth: %s\n", mag.note.c_str());
    auto navigator = std::make_unique<nav::Navigator<double>>(cfg, drv.reader().info().nominal_rate_hz);
    navigator->set_mag_calibration(mag.cal);
    smooth::SmootherOptions opt;
    opt.chunk_transitions = static_cast<std::uint32_t>(chunk);
    opt.observability_constrained = true;
    if (const auto v = args.value("--zupt-heading")) {
        if (*v != "constrained" && *v != "navigator")
            throw UsageError("--zupt-heading must be 'constrained' or 'navigator', got '" + *v + "'");
        opt.observability_constrained = *v == "constrained";
    }
    bool final_offset = false;
    if (const auto v = args.value("--heading-offset")) {
        if (*v != "final" && *v != "causal")
            throw UsageError("--heading-offset must be 'final' or 'causal', got '" + *v + "'");
        final_offset = *v == "final";
    }
    smooth::Smoother smoother(cfg, opt);
    navigator->set_filter_observer(&smoother);
    std::unique_ptr<recording::TrajectoryCsvWriter> causal;
    if (const auto f = args.value("--causal-csv")) causal = std::make_unique<recording::TrajectoryCsvWriter>(*f);

    nav::ImuSample<double> in;
    nav::NavOutput<double> out;
    std::uint64_t rows = 0, applied = 0;
    const auto apply_due = [&](std::int64_t t_us) {
        while (const Checkin* c = checkins.due(t_us)) {
            if (!smoother.checkin(c->p_ned, c->sigma_m)) return;  // not navigating yet: at the first output that is
            ++applied;
            checkins.pop();
        }
    };
    while (drv.next(in)) {
        apply_due(in.t_us);
        // A heading fix in this sample is taken against the offset from before it.
        const double offset = navigator->heading_offset(), offset_var = navigator->heading_offset_var();
        const std::uint32_t fixes = navigator->health().heading_updates;
        const bool accepted = navigator->process(in, out);
        if (navigator->health().heading_updates != fixes) smoother.heading_fix(offset, offset_var);
        if (!accepted) continue;
        smoother.output(out);
        if (causal) {  // the row 'insole replay -o' writes
            recording::TrajectoryRow r;
            r.t_s = static_cast<double>(out.t_us) * 1e-6;
            for (std::size_t i = 0; i < 3; ++i) {
                const auto k = static_cast<Eigen::Index>(i);
                r.pos_m[i] = out.pos[k];
                r.vel_m_s[i] = out.vel[k];
                r.euler_rad[i] = out.euler[k];
            }
            r.stance = out.stance;
            r.qsf = out.qsf;
            causal->write(r);
        }
        ++rows;
    }
    // Check-ins after the last sample (the end of the mission): at the last output.
    while (checkins.pending()) {
        if (!smoother.checkin(checkins.pending()->p_ned, checkins.pending()->sigma_m)) break;
        ++applied;
        checkins.pop();
    }
    if (causal) causal->close();
    const auto t1 = std::chrono::steady_clock::now();
    const std::size_t record = smoother.record_bytes();
    const std::size_t referred =
        final_offset ? smoother.refer_heading_fixes_to(navigator->heading_offset(), navigator->heading_offset_var()) : 0;
    smoother.smooth();
    write_smoothed(out_path, smoother.rows());
    const auto t2 = std::chrono::steady_clock::now();
    const double fwd = std::chrono::duration<double>(t1 - t0).count();
    const double bwd = std::chrono::duration<double>(t2 - t1).count();
    const smooth::SmoothedRow* last = smoother.rows().empty() ? nullptr : &smoother.rows().back();
    std::fprintf(stderr,
                 "insole smooth: %s: %llu rows, %zu transitions, %llu of %zu check-ins applied%s; smoothed final "
                 "position N %.3f E %.3f D %.3f m (sigma_h %.3f, sigma_v %.3f m); heading offset at the end %.2f "
                 "deg, %zu heading fixes moved to it\n",
                 path.c_str(), static_cast<unsigned long long>(rows), smoother.transitions(),
                 static_cast<unsigned long long>(applied), checkins.size(),
                 applied < checkins.size() ? " (the rest fell before navigation started)" : "", last ? last->p[0] : 0.0,
                 last ? last->p[1] : 0.0, last ? last->p[2] : 0.0, last ? static_cast<double>(last->sigma_h) : 0.0,
                 last ? static_cast<double>(last->sigma_v) : 0.0, navigator->heading_offset() * 180.0 / nav::kPi,
                 referred);
    std::fprintf(stderr,
                 "insole smooth: cost: forward pass %.3f s, backward pass and output %.3f s, record %.1f MB, peak "
                 "resident memory %.1f MB\n",
                 fwd, bwd, static_cast<double>(record) / 1e6, peak_rss_mb());
    return drv.reader().report().damage.empty() ? kExitOk : kExitDamaged;
}

}  // namespace insole::cli
