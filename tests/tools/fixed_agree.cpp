// Agreement of the fixed-point detectors (firmware/nav/include/insole/nav/fixed_detectors.hpp)
// with the float ones on a recording: every sample through ShoeDetector<float> and
// ShoeDetectorFx, every stance's magnetic features (from Navigator<float>, as the heading aid sees
// them) through QsfDetector<float> and QsfDetectorFx. Prints the agreement and exits 1 when it is
// below the bounds; --export writes the vectors the Cortex-M4 image replays under QEMU.
#include "config_json.hpp"
#include "nav_sample.hpp"

#include "../qemu/fixed_vectors.hpp"
#include "insole/nav/array_fusion.hpp"
#include "insole/nav/fixed_detectors.hpp"
#include "insole/nav/navigator.hpp"
#include "insole/nav/qsf_detector.hpp"
#include "insole/nav/shoe.hpp"
#include "insole/recording/recording.hpp"
#include "insole/world/board.hpp"
#include "insole/world/raw_frame.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <memory>
#include <string>
#include <vector>

namespace nav = insole::nav;
namespace fx = insole::nav::fx;
namespace fxv = insole::fxv;

namespace {

const char kHelp[] = R"(usage: insole_fixed_agree RECORDING [--seconds N] [--config PARAMS.json] [--export VECTORS.bin]
                          [--min-samples 0.999] [--min-steps 0.999]

Runs the float and the fixed-point SHOE (with its adaptive threshold) on every sample, and the
float and fixed-point QSF / iQSF / proposed GLRT on every stance's magnetic features (those of
Navigator<float>, identity calibration), and prints how often the decisions agree. Exit status 1
when the SHOE agreement over samples (the stance, and the stance admitted by the stride floor
alone) or the proposed-GLRT agreement over ready steps is below its bound, 2 on bad arguments, 3 on an unreadable recording.
  --seconds N       only the first N seconds (default: all)
  --config FILE     parameter overrides, as for 'insole replay'
  --export FILE     the vectors for the Cortex-M4 check (tests/qemu/run_fixed_agree.sh)
)";

struct Counts {
    std::uint64_t n = 0, agree = 0;
    void add(bool a, bool b) {
        ++n;
        agree += a == b ? 1u : 0u;
    }
    double frac() const { return n ? static_cast<double>(agree) / static_cast<double>(n) : 1.0; }
};

[[noreturn]] void usage(const std::string& what) {
    std::fprintf(stderr, "insole_fixed_agree: %s (see --help)\n", what.c_str());
    std::exit(2);
}

}  // namespace

int main(int argc, char** argv) {
    std::string path, config_path, export_path;
    double seconds = 0.0, min_samples = 0.999, min_steps = 0.999;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        const auto value = [&]() -> std::string {
            if (i + 1 >= argc) usage(a + " needs a value");
            return argv[++i];
        };
        const auto number = [&]() {
            const std::string v = value();
            char* end = nullptr;
            const double d = std::strtod(v.c_str(), &end);
            if (end == v.c_str() || *end != '\0' || !(d >= 0.0)) usage(a + ": not a non-negative number: '" + v + "'");
            return d;
        };
        if (a == "--help" || a == "-h") {
            std::fputs(kHelp, stdout);
            return 0;
        } else if (a == "--seconds") {
            seconds = number();
        } else if (a == "--config") {
            config_path = value();
        } else if (a == "--export") {
            export_path = value();
        } else if (a == "--min-samples") {
            min_samples = number();
        } else if (a == "--min-steps") {
            min_steps = number();
        } else if (!a.empty() && a[0] == '-') {
            usage("unknown option " + a);
        } else if (path.empty()) {
            path = a;
        } else {
            usage("one RECORDING only");
        }
    }
    if (path.empty()) usage("RECORDING is required");

    try {
        insole::recording::RecordingReader reader(path);
        nav::NavConfig cfg;
        insole::config::apply_recording_noise(reader.info().json, path + ": INSOLE_INFO json", cfg);
        if (!config_path.empty()) insole::config::apply_config_file(config_path, cfg);
        const double rate = reader.info().nominal_rate_hz > 0.0 ? reader.info().nominal_rate_hz : 400.0;

        auto navigator = std::make_unique<nav::Navigator<float>>(cfg, rate);
        nav::ShoeDetector<float> shoe_f;
        nav::ShoeDetector<double> shoe_d;
        fx::ShoeDetectorFx shoe_x;
        shoe_f.configure(cfg.shoe, rate, static_cast<float>(cfg.gravity_m_s2));
        shoe_d.configure(cfg.shoe, rate, cfg.gravity_m_s2);
        shoe_x.configure(cfg.shoe, rate, cfg.gravity_m_s2);
        nav::QsfDetector<float> qsf_f;
        fx::QsfDetectorFx qsf_x;
        qsf_f.configure(cfg.mag);
        qsf_x.configure(cfg.mag);

        std::unique_ptr<nav::ArrayFusion<float>> fusion;
        std::vector<fxv::SampleRec> samples;
        std::vector<fxv::StepRec> steps;
        Counts c_shoe, c_shoe_floor, c_shoe_fd, c_shoe_nav, c_prop, c_prop_ready, c_qsf, c_iqsf, c_step_nav;
        std::uint64_t stance_f = 0, stance_x = 0, prop_f = 0, ready = 0;
        bool have_prev = false, pending_reset = false;
        std::int64_t prev_t = 0, first_t = 0;
        std::uint32_t missing_seen = 0;
        double max_rel_shoe = 0.0, max_rel_th = 0.0, max_rel_glrt = 0.0, max_rel_grad = 0.0;  // fixed against float
        insole::recording::Record rec;
        nav::ImuSample<float> in;
        nav::NavOutput<float> out;
        while (reader.next(rec)) {
            if (rec.kind == insole::recording::Record::Kind::Raw) {
                if (!fusion) {
                    const auto j = nlohmann::json::parse(reader.info().json, nullptr, false);
                    if (j.is_discarded() || !j.is_object() || !j.contains("board"))
                        throw std::runtime_error(path + ": raw frames but no \"board\" in INSOLE_INFO");
                    fusion = std::make_unique<nav::ArrayFusion<float>>(insole::world::fusion_config_cast<float>(
                        insole::world::fusion_config_from_info(j["board"], path + ": INSOLE_INFO json")));
                }
                if (!fusion->fuse(insole::world::to_nav_frame(rec.raw), in)) continue;
            } else {
                in = insole::cli::to_nav_sample<float>(rec.imu.imu);
            }
            if (!have_prev) first_t = in.t_us;
            if (seconds > 0.0 && static_cast<double>(in.t_us - first_t) * 1e-6 > seconds) break;
            if (!navigator->process(in, out)) continue;  // dropped: the detectors never see it
            // dt exactly as the navigator forms it.
            double dt_s = 1.0 / rate;
            std::uint32_t dt_us = static_cast<std::uint32_t>(std::lround(1e6 / rate));
            if (have_prev) {
                dt_s = static_cast<double>(in.t_us - prev_t) * 1e-6;
                dt_us = static_cast<std::uint32_t>(in.t_us - prev_t);
                if (dt_s > cfg.max_dt_s) {
                    dt_s = cfg.max_dt_s;
                    dt_us = static_cast<std::uint32_t>(std::lround(cfg.max_dt_s * 1e6));
                }
            }
            have_prev = true;
            prev_t = in.t_us;
            const float dt_f = static_cast<float>(dt_s);

            fxv::SampleRec sr;
            for (int i = 0; i < 3; ++i) {
                sr.accel[i] = fx::accel_q(static_cast<double>(in.accel[i]));
                sr.gyro[i] = fx::gyro_q(static_cast<double>(in.gyro[i]));
            }
            sr.dt_us = dt_us;
            const bool sf = shoe_f.update(in.accel, in.gyro, dt_f);
            const bool sd = shoe_d.update(in.accel.cast<double>(), in.gyro.cast<double>(), static_cast<double>(dt_f));
            const bool sx = shoe_x.update(sr.accel, sr.gyro, dt_us);
            c_shoe.add(sf, sx);
            c_shoe_floor.add(shoe_f.floor_only(), shoe_x.floor_only());  // admitted by the stride floor alone
            if (shoe_f.statistic() > 1.0f) {
                const double tf = static_cast<double>(shoe_f.statistic());
                const double e = std::fabs(shoe_x.statistic() - tf) / tf;
                if (e > max_rel_shoe) max_rel_shoe = e;
                const double thf = static_cast<double>(shoe_f.threshold());
                const double thx = std::exp2(static_cast<double>(shoe_x.log2_threshold_q32()) / 4294967296.0);
                const double et = std::fabs(thx - thf) / thf;
                if (et > max_rel_th) max_rel_th = et;
            }
            c_shoe_fd.add(sf, sd);
            c_shoe_nav.add(sf, out.stance);
            stance_f += sf ? 1u : 0u;
            stance_x += sx ? 1u : 0u;
            sr.flags = static_cast<std::uint8_t>((sf ? 1u : 0u) | (sx ? 2u : 0u));
            if (!export_path.empty()) samples.push_back(sr);

            // Per stance: the navigator resets its detector after a stance without usable data.
            if (navigator->health().mag_stances_missing != missing_seen) {
                missing_seen = navigator->health().mag_stances_missing;
                pending_reset = true;
            }
            if (!out.mag_event) continue;
            if (!out.mag_valid) {
                pending_reset = true;
                continue;
            }
            fxv::StepRec st;
            if (pending_reset) {
                qsf_f.reset();
                qsf_x.reset();
                st.flags |= 1u;
                pending_reset = false;
            }
            st.psi_mag = fx::angle_bam(static_cast<double>(out.mag_heading));
            st.psi_g = fx::angle_bam(static_cast<double>(out.gyro_heading));
            st.incl = fx::angle_bam(static_cast<double>(out.mag_inclination));
            st.mag = fx::mag_q(static_cast<double>(out.mag_magnitude));
            st.spread = fx::mag_q(static_cast<double>(out.mag_spread));
            st.spread_valid = out.mag_spread_valid;
            const nav::QsfDecision<float> df = qsf_f.push(out.mag_heading, out.gyro_heading, out.mag_inclination,
                                                          out.mag_magnitude, out.mag_spread, out.mag_spread_valid);
            const fx::QsfDecisionFx dx = qsf_x.push(st.psi_mag, st.psi_g, st.incl, st.mag, st.spread, st.spread_valid);
            c_step_nav.add(df.proposed, out.det_proposed);
            c_prop.add(df.proposed, dx.proposed);
            if (df.ready && df.glrt > 0.01f) {
                const double e = std::fabs(fx::stat_to_double(dx.glrt_q16) - static_cast<double>(df.glrt)) /
                                 static_cast<double>(df.glrt);
                if (e > max_rel_glrt) max_rel_glrt = e;
            }
            if (df.ready && df.glrt_grad > 0.01f) {
                const double e = std::fabs(fx::stat_to_double(dx.glrt_grad_q16) - static_cast<double>(df.glrt_grad)) /
                                 static_cast<double>(df.glrt_grad);
                if (e > max_rel_grad) max_rel_grad = e;
            }
            if (df.ready) {
                ++ready;
                c_prop_ready.add(df.proposed, dx.proposed);
            }
            c_qsf.add(df.qsf, dx.qsf);
            c_iqsf.add(df.iqsf, dx.iqsf);
            prop_f += df.proposed ? 1u : 0u;
            st.glrt_q16 = dx.glrt_q16;
            st.flags = static_cast<std::uint8_t>(st.flags | (df.ready ? 2u : 0u) | (df.proposed ? 4u : 0u) |
                                                 (df.qsf ? 8u : 0u) | (df.iqsf ? 16u : 0u) | (dx.proposed ? 32u : 0u) |
                                                 (dx.qsf ? 64u : 0u) | (dx.iqsf ? 128u : 0u));
            if (!export_path.empty()) steps.push_back(st);
        }
        if (c_shoe.n == 0) throw std::runtime_error(path + ": no sample reached the detectors");

        if (!export_path.empty()) {
            fxv::Header h;
            h.samples = static_cast<std::uint32_t>(samples.size());
            h.steps = static_cast<std::uint32_t>(steps.size());
            h.shoe = cfg.shoe;
            h.rate_hz = rate;
            h.gravity = cfg.gravity_m_s2;
            h.mag = cfg.mag;
            std::FILE* f = std::fopen(export_path.c_str(), "wb");
            if (!f) throw std::runtime_error(export_path + ": cannot write: " + std::strerror(errno));
            std::uint8_t buf[fxv::kHeaderSize];
            fxv::encode(h, buf);
            bool ok = std::fwrite(buf, 1, sizeof buf, f) == sizeof buf;
            for (const auto& r : samples) {
                fxv::encode(r, buf);
                ok = ok && std::fwrite(buf, 1, fxv::kRecordSize, f) == fxv::kRecordSize;
            }
            for (const auto& r : steps) {
                fxv::encode(r, buf);
                ok = ok && std::fwrite(buf, 1, fxv::kRecordSize, f) == fxv::kRecordSize;
            }
            ok = std::fclose(f) == 0 && ok;
            if (!ok) throw std::runtime_error(export_path + ": write failed");
        }

        std::printf("SHOE    fixed vs float: %llu of %llu samples agree (%.5f %%); stance float %.2f %%, fixed %.2f %%\n",
                    static_cast<unsigned long long>(c_shoe.agree), static_cast<unsigned long long>(c_shoe.n),
                    100.0 * c_shoe.frac(), 100.0 * static_cast<double>(stance_f) / static_cast<double>(c_shoe.n),
                    100.0 * static_cast<double>(stance_x) / static_cast<double>(c_shoe.n));
        std::printf("SHOE    floor-only stances, fixed vs float: %llu of %llu samples agree (%.5f %%)\n",
                    static_cast<unsigned long long>(c_shoe_floor.agree), static_cast<unsigned long long>(c_shoe_floor.n),
                    100.0 * c_shoe_floor.frac());
        std::printf("SHOE    float vs double (for scale): %.5f %%; float detector vs the navigator's stance: %.5f %%\n",
                    100.0 * c_shoe_fd.frac(), 100.0 * c_shoe_nav.frac());
        std::printf("GLRT    fixed vs float: %llu of %llu ready steps agree (%.4f %%), %llu of %llu steps in all; "
                    "%llu steps pass (float)\n",
                    static_cast<unsigned long long>(c_prop_ready.agree), static_cast<unsigned long long>(c_prop_ready.n),
                    100.0 * c_prop_ready.frac(), static_cast<unsigned long long>(c_prop.agree),
                    static_cast<unsigned long long>(c_prop.n), static_cast<unsigned long long>(prop_f));
        std::printf("QSF / iQSF fixed vs float: %.4f %% / %.4f %% of steps; float GLRT vs the navigator's: %.4f %%\n",
                    100.0 * c_qsf.frac(), 100.0 * c_iqsf.frac(), 100.0 * c_step_nav.frac());
        std::printf("largest relative difference fixed - float: SHOE statistic %.2e, adaptive threshold %.2e, "
                    "GLRT statistic %.2e, gradient term %.2e (%s)\n", max_rel_shoe, max_rel_th, max_rel_glrt,
                    max_rel_grad, cfg.mag.gradient_term ? "in T" : "computed, not in T");
        std::fflush(stdout);
        const bool pass = c_shoe.frac() >= min_samples && c_shoe_floor.frac() >= min_samples &&
                          c_prop_ready.frac() >= min_steps && ready > 0 &&
                          c_shoe_nav.agree == c_shoe_nav.n && c_step_nav.agree == c_step_nav.n;
        std::fprintf(stderr, "insole_fixed_agree: %s: %llu samples, %llu steps (%llu ready): SHOE %.5f %% (bound %.3f %%), "
                     "GLRT %.4f %% (bound %.3f %%): %s%s%s\n",
                     path.c_str(), static_cast<unsigned long long>(c_shoe.n), static_cast<unsigned long long>(c_prop.n),
                     static_cast<unsigned long long>(ready), 100.0 * c_shoe.frac(), 100.0 * min_samples,
                     100.0 * c_prop_ready.frac(), 100.0 * min_steps, pass ? "pass" : "FAIL",
                     export_path.empty() ? "" : ", vectors ", export_path.c_str());
        return pass ? 0 : 1;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "insole_fixed_agree: %s\n", e.what());
        return 3;
    }
}
