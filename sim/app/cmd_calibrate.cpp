// `insole calibrate`: magnetometer calibration from the stance phases of a calibration walk
// (paper 2.3), and the calib.json reader used by `insole replay --calib`.
#include "cli.hpp"
#include "commands.hpp"
#include "config_json.hpp"
#include "replay_driver.hpp"

#include "insole/nav/mag_calibration.hpp"
#include "insole/nav/navigator.hpp"
#include "insole/recording/trajectory_csv.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace insole::cli {
namespace {

// --max-heading-error-deg's default: chosen by two-fold cross-validation on simulated calibration
// loops, seeds 1-5 against 6-10, clean and in the four magnetic environments
// (docs/results.md#calibration-heading-gate): every clean-field ellipse fit leaves at most 0.29 deg,
// every fit in a disturbed environment at least 1.34 deg, and 1.34 deg already made the aided
// office and mall tracks worse than pure ZUPT. Each fold's midpoint (0.63, 0.78 deg) classifies
// the other fold without error; the default lies between them.
constexpr double kMaxHeadingErrorDeg = 0.7;

const char kHelp[] = R"(usage: insole calibrate RECORDING -o CALIB.json [--method paper|ellipse|ellipsoid]
                        [--config PARAMS.json] [--min-coverage-deg D] [--min-stances N]
                        [--max-residual-pct P] [--max-heading-error-deg E] [--truth TRUTH.csv]

Magnetometer calibration from a calibration walk (a loop turning 15-35 deg per step so the stance
headings cover the circle). The navigator (ZUPT only) finds the stance phases; each stance's mean
field (fresh magnetometer frames only) is levelled with the stance roll/pitch and fitted:
  ellipse    least-squares 2-D ellipse (algebraic conic fit with the ellipse constraint), refitted
             once without the stances whose radius lies more than 3 robust sigmas off (a disturbed
             patch of floor); the default: the most accurate on every simulated board
             (docs/results.md#calibration), where the paper's method leaves about 2.7 deg
  paper      max/min 2-D method: hard iron from averaged extremes, soft iron from the major and
             minor axes
  ellipsoid  3-D ellipsoid over every fresh body-frame sample of the recording
Refuses (exit 1, nothing written) when the walk's headings (gyro) cover less than
--min-coverage-deg (default 270), there are fewer than --min-stances (default 20) stances, or
the fit is bad: the RMS radial residual of the calibrated horizontal field about its mean radius
exceeds --max-residual-pct (default 10) percent of that radius (a disturbed field, or a sensor
whose distortion is not an ellipse): calibrate away from steel floors (outdoors, or on a wooden
or tiled floor away from columns) and replay without --calib until then (the aid then has to
rely on its detector alone). It also refuses when the calibrated stance headings leave the gyro
headings by more than --max-heading-error-deg (default 0.7) deg RMS about their mean: over a walk
of a minute the gyro is good to a fraction of a degree, so that spread is the heading error the
calibration will leave, the part no estimated heading offset removes (on simulated loops it
matches the error against the true heading to 0.1 deg). A fit in a disturbed building can leave
1.3-7.6 deg there with a radial residual under 4 %; calibrate outdoors or in a clean room. Without an accepted calibration 'insole replay --method ...' switches the aid off.

  -o, --output FILE   calibration JSON (read by 'insole replay --calib')
  --config FILE       navigator parameters (e.g. mag.declination_rad, mag.level_with_ekf)
  --truth FILE        truth CSV of 'insole sim': also report the heading error per stance against
                      the true heading, before and after calibration
)";


double interp_yaw(const std::vector<recording::TrajectoryRow>& truth, double t) {
    const auto it = std::lower_bound(truth.begin(), truth.end(), t,
                                     [](const recording::TrajectoryRow& r, double x) { return r.t_s < x; });
    if (it == truth.end()) return truth.back().euler_rad[2];
    return it->euler_rad[2];
}

struct HeadingStats {
    double rms_deg = 0, mean_deg = 0, rms_debiased_deg = 0;
};

HeadingStats heading_stats(const std::vector<double>& err) {
    HeadingStats h;
    if (err.empty()) return h;
    double s = 0, c = 0, ss = 0;
    for (double e : err) {
        s += std::sin(e);
        c += std::cos(e);
        ss += e * e;
    }
    const double mean = std::atan2(s, c);
    double sd = 0;
    for (double e : err) {
        const double d = nav::wrap_pi(e - mean);
        sd += d * d;
    }
    const double n = static_cast<double>(err.size()), deg = 180.0 / nav::kPi;
    h.rms_deg = std::sqrt(ss / n) * deg;
    h.mean_deg = mean * deg;
    h.rms_debiased_deg = std::sqrt(sd / n) * deg;
    return h;
}

nlohmann::json vec_json(const double* v, int n) {
    nlohmann::json a = nlohmann::json::array();
    for (int i = 0; i < n; ++i) a.push_back(v[i]);
    return a;
}

// One refit of the ellipse without the stances whose calibrated radius lies more than 3 robust
// sigmas (1.4826 MAD) from the median: a patch of disturbed floor in the calibration walk. Kept
// only when enough stances remain.
void refit_without_outliers(std::vector<nav::Vec2<double>>& pts, std::uint64_t min_stances, nav::MagCalibration<double>& cal) {
    std::vector<double> r;
    for (const auto& p : pts) r.push_back((cal.matrix2 * (p - cal.offset2)).norm());
    std::vector<double> s = r;
    std::nth_element(s.begin(), s.begin() + static_cast<std::ptrdiff_t>(s.size() / 2), s.end());
    const double med = s[s.size() / 2];
    for (double& x : s) x = std::fabs(x - med);
    std::nth_element(s.begin(), s.begin() + static_cast<std::ptrdiff_t>(s.size() / 2), s.end());
    const double sigma = 1.4826 * s[s.size() / 2];
    std::vector<nav::Vec2<double>> kept;
    for (std::size_t i = 0; i < pts.size(); ++i)
        if (std::fabs(r[i] - med) <= 3.0 * sigma) kept.push_back(pts[i]);
    if (kept.size() == pts.size() || kept.size() < min_stances) return;
    nav::MagCalibration<double> c2;
    if (nav::fit_ellipse(kept.data(), kept.size(), c2) != nav::MagCalStatus::Ok) return;
    std::fprintf(stderr, "insole calibrate: refitted without %zu of %zu stances more than 3 sigma off the circle\n",
                 pts.size() - kept.size(), pts.size());
    cal = c2;
}

}  // namespace

int run_calibrate(const Args& argv) {
    const cli::ParsedArgs args = cli::parse_args(argv, {{"--output", true, "-o"}, {"--method", true}, {"--config", true},
                                                        {"--min-coverage-deg", true}, {"--min-stances", true},
                                                        {"--max-residual-pct", true}, {"--max-heading-error-deg", true},
                                                        {"--truth", true}});
    if (args.help) {
        std::fputs(kHelp, stdout);
        return cli::kExitOk;
    }
    cli::expect_positionals(args, 1, "RECORDING");
    const std::string path = args.positional[0];
    const std::string out_path = args.required("--output");
    const std::string method = args.value("--method").value_or("ellipse");
    if (method != "paper" && method != "ellipse" && method != "ellipsoid")
        throw cli::UsageError("unknown method '" + method + "' (paper, ellipse, ellipsoid)");
    const double min_cov = args.number("--min-coverage-deg", 270.0);
    const std::uint64_t min_stances = args.count("--min-stances", 20);
    const double max_res_pct = args.number("--max-residual-pct", 10.0);
    if (!(max_res_pct > 0)) throw cli::UsageError("--max-residual-pct must be positive");
    const double max_head_deg = args.number("--max-heading-error-deg", kMaxHeadingErrorDeg);
    if (!(max_head_deg > 0)) throw cli::UsageError("--max-heading-error-deg must be positive");

    ReplayDriver<double> drv(path, 0.0);
    nav::NavConfig cfg;
    config::apply_recording_noise(drv.reader().info().json, path + ": INSOLE_INFO json", cfg);
    if (const auto f = args.value("--config")) config::apply_config_file(*f, cfg);
    cfg.mag.method = 0;  // calibration walk: no heading aid
    auto navigator = std::make_unique<nav::Navigator<double>>(cfg, drv.reader().info().nominal_rate_hz);

    std::vector<nav::Vec3<double>> samples;  // every fresh body-frame sample (ellipsoid)
    std::vector<nav::Vec2<double>> pts;      // levelled stance means (2-D methods)
    std::vector<double> gyro;                // gyro heading of each stance (coverage)
    nav::ImuSample<double> in;
    nav::NavOutput<double> out;
    while (drv.next(in)) {
        if (!navigator->process(in, out)) continue;
        if (in.mag_valid && out.mode == nav::NavMode::Navigating && in.mag.allFinite()) samples.push_back(in.mag);
        if (!out.mag_event) continue;
        const double raw = out.mag_mean_body.norm();
        if (!(raw >= cfg.mag.min_field_ut && raw <= cfg.mag.max_field_ut)) continue;
        pts.push_back(out.mag_levelled.head<2>());  // identity calibration: the levelled raw field
        gyro.push_back(out.gyro_heading);
    }
    if (!drv.reader().report().damage.empty())
        std::fprintf(stderr, "insole calibrate: warning: %s; used the valid part\n", drv.reader().report().damage.c_str());
    const std::size_t n_stances = pts.size();
    const double coverage = nav::heading_coverage_deg(gyro.data(), gyro.size());
    char why[256];
    if (n_stances < min_stances) {
        std::snprintf(why, sizeof why, "only %zu stance phases with magnetometer data (need %llu)", n_stances,
                      static_cast<unsigned long long>(min_stances));
        throw std::runtime_error(path + ": refusing to calibrate: " + why);
    }
    if (coverage < min_cov) {
        std::snprintf(why, sizeof why, "stance headings cover only %.0f deg of the circle (need %.0f): walk a loop "
                      "turning 15-35 deg per step", coverage, min_cov);
        throw std::runtime_error(path + ": refusing to calibrate: " + why);
    }

    nav::MagCalibration<double> cal;
    nav::MagCalStatus st;
    if (method == "paper")
        st = nav::fit_paper(pts.data(), pts.size(), 3, cal);
    else if (method == "ellipse") {
        st = nav::fit_ellipse(pts.data(), pts.size(), cal);
        if (st == nav::MagCalStatus::Ok) refit_without_outliers(pts, min_stances, cal);
    }
    else
        st = nav::fit_ellipsoid(samples.data(), samples.size(), cal);
    if (st != nav::MagCalStatus::Ok) throw std::runtime_error(path + ": calibration failed: " + nav::to_string(st));

    // Residuals: the calibrated horizontal field should be a circle. For the spatial fit the
    // points are re-levelled through the navigator again (third pass) with the calibration.
    std::vector<double> radius, head_cal, head_raw, head_gyro, times;
    {
        ReplayDriver<double> d3(path, 0.0);
        nav::Navigator<double> nv(cfg, d3.reader().info().nominal_rate_hz);
        nv.set_mag_calibration(cal);
        std::size_t k = 0;
        while (d3.next(in)) {
            if (!nv.process(in, out) || !out.mag_event) continue;
            const double raw = out.mag_mean_body.norm();
            if (!(raw >= cfg.mag.min_field_ut && raw <= cfg.mag.max_field_ut)) continue;
            radius.push_back(out.mag_levelled.head<2>().norm());
            head_cal.push_back(out.mag_heading);
            head_gyro.push_back(out.gyro_heading);
            const nav::Vec2<double> p = k < pts.size() ? pts[k] : nav::Vec2<double>::Zero();
            head_raw.push_back(nav::wrap_pi(std::atan2(-p.y(), p.x()) + cfg.mag.declination_rad));
            times.push_back(static_cast<double>(out.t_us) * 1e-6);
            ++k;
        }
    }
    double rmean = 0;
    for (double r : radius) rmean += r;
    rmean /= static_cast<double>(radius.size());
    double rres = 0;
    for (double r : radius) rres += (r - rmean) * (r - rmean);
    rres = std::sqrt(rres / static_cast<double>(radius.size()));
    const double res_pct = rmean > 0 ? 100.0 * rres / rmean : 1e9;
    if (!(res_pct <= max_res_pct)) {
        std::snprintf(why, sizeof why,
                      "bad fit: RMS radial residual %.2f uT is %.1f %% of the fitted radius %.2f uT (limit %.1f %%, "
                      "--max-residual-pct): the field is disturbed or not an ellipse",
                      rres, res_pct, rmean, max_res_pct);
        throw std::runtime_error(path + ": refusing to calibrate: " + why);
    }

    // The heading error the calibration leaves, against the gyro: over a walk of a minute the gyro
    // heading is good to a fraction of a degree, so the spread of (calibrated magnetic - gyro)
    // heading about its mean is the calibration's heading-dependent error, the part no estimated
    // offset removes (the mean is the offset: declination plus what the calibration rotates).
    std::vector<double> mag_minus_gyro;
    for (std::size_t i = 0; i < head_cal.size(); ++i) mag_minus_gyro.push_back(nav::wrap_pi(head_cal[i] - head_gyro[i]));
    const double head_err = heading_stats(mag_minus_gyro).rms_debiased_deg;
    if (!(head_err <= max_head_deg)) {
        std::snprintf(why, sizeof why,
                      "the calibrated heading leaves the gyro's by %.2f deg RMS (limit %.2f deg, --max-heading-error-deg; "
                      "radial residual %.1f %%): the field of the calibration walk is disturbed; the heading aid would "
                      "follow it",
                      head_err, max_head_deg, res_pct);
        throw std::runtime_error(path + ": refusing to calibrate: " + why);
    }

    nlohmann::json j;
    j["format"] = config::kMagCalibFormat;
    j["method"] = method;
    j["kind"] = cal.spatial ? "spatial" : "planar";
    if (cal.spatial) {
        j["offset_ut"] = vec_json(cal.offset3.data(), 3);
        const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> m = cal.matrix3;
        j["matrix"] = vec_json(m.data(), 9);
    } else {
        j["offset_ut"] = vec_json(cal.offset2.data(), 2);
        const Eigen::Matrix<double, 2, 2, Eigen::RowMajor> m = cal.matrix2;
        j["matrix"] = vec_json(m.data(), 4);
    }
    j["a_ut"] = cal.a;
    j["b_ut"] = cal.b;
    j["angle_rad"] = cal.alpha;
    j["stances"] = n_stances;
    j["samples"] = method == "ellipsoid" ? samples.size() : pts.size();
    j["heading_coverage_deg"] = coverage;
    j["horizontal_radius_ut"] = rmean;
    j["radius_residual_rms_ut"] = rres;
    j["radius_residual_pct"] = res_pct;
    j["expected_heading_error_deg"] = std::atan2(rres, rmean) * 180.0 / nav::kPi;
    j["gyro_heading_error_deg"] = head_err;
    j["recording"] = path;
    std::string truth_text;
    if (const auto tp = args.value("--truth")) {
        const auto truth = recording::read_trajectory_csv(*tp);
        if (truth.empty()) throw std::runtime_error(*tp + ": empty truth");
        std::vector<double> e_cal, e_raw;
        for (std::size_t i = 0; i < times.size(); ++i) {
            const double yaw = interp_yaw(truth, times[i]);
            e_cal.push_back(nav::wrap_pi(head_cal[i] - yaw));
            e_raw.push_back(nav::wrap_pi(head_raw[i] - yaw));
        }
        const HeadingStats hc = heading_stats(e_cal), hr = heading_stats(e_raw);
        j["truth_heading_error"] = {{"calibrated_rms_deg", hc.rms_deg},
                                    {"calibrated_mean_deg", hc.mean_deg},
                                    {"calibrated_rms_debiased_deg", hc.rms_debiased_deg},
                                    {"raw_rms_deg", hr.rms_deg}};
        char buf[256];
        std::snprintf(buf, sizeof buf, "; heading error vs truth: %.2f deg RMS (mean %+.2f, %.2f debiased), raw %.1f deg RMS",
                      hc.rms_deg, hc.mean_deg, hc.rms_debiased_deg, hr.rms_deg);
        truth_text = buf;
    }
    std::ofstream f(out_path);
    f << j.dump(2) << "\n";
    if (!f) throw std::runtime_error(out_path + ": cannot write");
    std::fprintf(stderr,
                 "insole calibrate: %s: method %s%s, %zu stances, coverage %.0f deg, offset %s uT, a %.2f b %.2f uT, angle "
                 "%.3f rad, radius %.2f uT residual %.3f uT RMS (%.1f %%): heading error against the gyro %.2f deg RMS "
                 "per stance (what the heading aid is left with once its offset is learnt)%s\n",
                 out_path.c_str(), method.c_str(), args.value("--method") ? "" : " (the default)", n_stances, coverage,
                 j["offset_ut"].dump().c_str(), cal.a, cal.b, cal.alpha, rmean, rres, res_pct,
                 head_err, truth_text.c_str());
    return cli::kExitOk;
}

}  // namespace insole::cli
