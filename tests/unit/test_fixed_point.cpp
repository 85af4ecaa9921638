// Fixed-point detectors: primitives saturate and never wrap, angles wrap at +-pi, and the
// detectors decide as the float ones on synthetic input (the mall agreement is
// tests/qemu/run_fixed_agree.sh).
#include "insole/nav/fixed_detectors.hpp"
#include "insole/nav/qsf_detector.hpp"
#include "insole/nav/shoe.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>

namespace nav = insole::nav;
namespace fx = insole::nav::fx;
namespace {
using nav::kPi;

TEST(FixedPoint, ConversionsSaturateNeverWrap) {
    EXPECT_EQ(fx::accel_q(1e9), static_cast<std::int32_t>(256 << 20));
    EXPECT_EQ(fx::accel_q(-1e9), -static_cast<std::int32_t>(256 << 20));
    EXPECT_EQ(fx::accel_q(std::numeric_limits<double>::quiet_NaN()), 0);
    EXPECT_EQ(fx::gyro_q(std::numeric_limits<double>::infinity()), static_cast<std::int32_t>(64 << 24));
    EXPECT_EQ(fx::mag_q(-5.0), 0);
    EXPECT_EQ(fx::mag_q(1e12), static_cast<std::int32_t>(32767 << 16));
    EXPECT_EQ(fx::add_sat(fx::kU64Max - 1u, 5u), fx::kU64Max);
    EXPECT_EQ(fx::sq(std::numeric_limits<std::int64_t>::min()), fx::kU64Max);
    EXPECT_EQ(fx::sq(-3), 9u);
    EXPECT_EQ(fx::mul_scale(fx::kU64Max, fx::make_scale(1e6)), fx::kU64Max);
    EXPECT_EQ(fx::mul_scale(fx::kU64Max, fx::make_scale(1e30)), fx::kU64Max);
    EXPECT_EQ(fx::mul_scale(1000u, fx::make_scale(0.5)), 500u);
    EXPECT_EQ(fx::mul_scale(1u << 20, fx::make_scale(3.0e9)), std::uint64_t{3000000000} << 20);
    EXPECT_EQ(fx::isqrt64(fx::kU64Max), 4294967295u);
    EXPECT_EQ(fx::isqrt64(1u << 20), 1024u);
}

TEST(FixedPoint, Log2IsAccurate) {
    for (double v : {1.0, 2.0, 3.0, 1e-3, 1e4, 2e6, 1e7, 6.0e15}) {
        const double got = static_cast<double>(fx::log2_q32(v)) / 4294967296.0;
        EXPECT_NEAR(got, std::log2(v), 1e-6) << v;
    }
    EXPECT_EQ(fx::log2_q32(std::uint64_t{0}), fx::kLogZero);
}

TEST(FixedPoint, BinaryAnglesWrapAtPi) {
    const std::int32_t a = fx::angle_bam(179.0 * kPi / 180.0), b = fx::angle_bam(-179.0 * kPi / 180.0);
    EXPECT_NEAR(fx::angle_diff(b, a) * 2.0 * kPi / 4294967296.0, 2.0 * kPi / 180.0, 1e-8);
    EXPECT_NEAR(fx::angle_diff(a, b) * 2.0 * kPi / 4294967296.0, -2.0 * kPi / 180.0, 1e-8);
    EXPECT_EQ(fx::angle_bam(kPi), std::numeric_limits<std::int32_t>::min());  // +pi == -pi
    EXPECT_NEAR(fx::angle_bam(7.0 * kPi + 0.25) * 2.0 * kPi / 4294967296.0, -kPi + 0.25, 1e-8);
    EXPECT_EQ(fx::angle_bam(std::numeric_limits<double>::quiet_NaN()), 0);
}

TEST(FixedPoint, ShoeAgreesWithFloatOnASyntheticGait) {
    nav::ShoeConfig cfg;
    nav::ShoeDetector<double> fd;
    fx::ShoeDetectorFx xd;
    fd.configure(cfg, 400.0, 9.80665);
    xd.configure(cfg, 400.0, 9.80665);
    EXPECT_EQ(xd.window(), fd.window());
    std::mt19937 rng(7);
    std::normal_distribution<double> n(0.0, 1.0);
    int agree = 0, total = 0, stance = 0;
    for (int k = 0; k < 400 * 60; ++k) {
        const double ph = std::fmod(k / 400.0, 1.0);
        const bool still = ph < 0.4;
        const double amp = still ? 0.0 : std::sin(kPi * (ph - 0.4) / 0.6);
        nav::Vec3<double> f(0.02 * n(rng) + 8.0 * amp, 0.02 * n(rng), -9.80665 + 0.02 * n(rng) + 5.0 * amp);
        nav::Vec3<double> w(0.002 * n(rng), 0.002 * n(rng) + 6.0 * amp, 0.002 * n(rng));
        const std::int32_t fq[3] = {fx::accel_q(f.x()), fx::accel_q(f.y()), fx::accel_q(f.z())};
        const std::int32_t wq[3] = {fx::gyro_q(w.x()), fx::gyro_q(w.y()), fx::gyro_q(w.z())};
        const bool a = fd.update(f, w, 0.0025), b = xd.update(fq, wq, 2500u);
        agree += a == b ? 1 : 0;
        stance += a ? 1 : 0;
        ++total;
    }
    EXPECT_GT(stance, total / 5);
    EXPECT_GE(agree, total - total / 1000) << agree << " of " << total;
}

// The window in samples from 50 to 1000 Hz (35 ms): the nearest odd number, at least 3, except 2
// where 2 is nearer to 35 ms than 3 (below 71 Hz: a 3-sample minimum lost the running stances at
// 60 Hz, docs/results.md#rates); and at 60 Hz, with its 2-sample window, the fixed-point
// detector still decides as the float one on the synthetic gait.
TEST(FixedPoint, ShoeWindowFollowsTheRateAndTwoSamplesAgreeWithFloat) {
    const double w = nav::ShoeConfig{}.window_s;
    const struct { double hz; int n; } table[] = {{50, 2}, {60, 2}, {70, 2}, {72, 3}, {100, 3}, {128, 5}, {200, 7},
                                                   {250, 9}, {256, 9}, {400, 15}, {800, 29}, {1000, 31}};
    for (const auto& r : table) EXPECT_EQ(nav::shoe_window_samples(w, r.hz, 31), r.n) << r.hz << " Hz";
    nav::ShoeConfig cfg;
    nav::ShoeDetector<double> fd;
    fx::ShoeDetectorFx xd;
    fd.configure(cfg, 60.0, 9.80665);
    xd.configure(cfg, 60.0, 9.80665);
    ASSERT_EQ(fd.window(), 2);
    ASSERT_EQ(xd.window(), 2);
    std::mt19937 rng(5);
    std::normal_distribution<double> n(0.0, 1.0);
    int agree = 0, total = 0, stance = 0, swing_stance = 0;
    for (int k = 0; k < 60 * 120; ++k) {
        const double ph = std::fmod(k / 60.0, 1.0);
        const bool still = ph < 0.4;
        const double amp = still ? 0.0 : std::sin(kPi * (ph - 0.4) / 0.6);
        nav::Vec3<double> f(0.02 * n(rng) + 8.0 * amp, 0.02 * n(rng), -9.80665 + 0.02 * n(rng) + 5.0 * amp);
        nav::Vec3<double> wv(0.002 * n(rng), 0.002 * n(rng) + 6.0 * amp, 0.002 * n(rng));
        const std::int32_t fq[3] = {fx::accel_q(f.x()), fx::accel_q(f.y()), fx::accel_q(f.z())};
        const std::int32_t wq[3] = {fx::gyro_q(wv.x()), fx::gyro_q(wv.y()), fx::gyro_q(wv.z())};
        const bool a = fd.update(f, wv, 1.0 / 60.0), b = xd.update(fq, wq, 16667u);
        agree += a == b ? 1 : 0;
        stance += a ? 1 : 0;
        swing_stance += a && amp > 0.2 ? 1 : 0;
        ++total;
    }
    EXPECT_GT(stance, total / 4);  // the still 40 % of each stride, less the window's one-sample lag
    EXPECT_EQ(swing_stance, 0);
    EXPECT_GE(agree, total - total / 200) << agree << " of " << total;
}

// A fast gait whose stance never stops rolling (0.7 rad/s through the whole stance: T about
// 1.6e5, ten times the power-law threshold at this swing level). Without the stride floor no
// stance is found; with it every stride from the third on has one, none in the middle of a swing,
// and the fixed-point detector decides alike. Those stances are the floor's alone (floor_only:
// T at or above the power-law threshold, which float and fixed point expose alike).
TEST(FixedPoint, ShoeStrideFloorFindsARollingStanceAndAgreesWithFloat) {
    for (const bool floor_on : {false, true}) {
        nav::ShoeConfig cfg;
        cfg.floor_factor = floor_on ? 3.0 : 0.0;
        cfg.valley_ratio = 30.0;
        nav::ShoeDetector<double> fd;
        fx::ShoeDetectorFx xd;
        fd.configure(cfg, 200.0, 9.80665);
        xd.configure(cfg, 200.0, 9.80665);
        std::mt19937 rng(11);
        std::normal_distribution<double> n(0.0, 1.0);
        int agree = 0, total = 0, strides_with_stance = 0, mid_swing_stance = 0, stance_in_stride = 0;
        int floor_agree = 0, floor_only = 0, stances = 0, pl_above = 0;
        double max_rel_pl = 0.0;
        const int per_stride = 200;  // 1 s strides, stance 40 %
        for (int k = 0; k < per_stride * 30; ++k) {
            const double ph = static_cast<double>(k % per_stride) / per_stride;
            const bool still = ph < 0.4;
            const double amp = still ? 0.0 : std::sin(kPi * (ph - 0.4) / 0.6);
            const double roll = still ? 0.7 : 0.0;
            nav::Vec3<double> f(0.02 * n(rng) + 8.0 * amp, 0.02 * n(rng), -9.80665 + 0.02 * n(rng) + 5.0 * amp);
            nav::Vec3<double> w(0.002 * n(rng), roll + 0.01 * n(rng) + 6.0 * amp, 0.002 * n(rng));
            const std::int32_t fq[3] = {fx::accel_q(f.x()), fx::accel_q(f.y()), fx::accel_q(f.z())};
            const std::int32_t wq[3] = {fx::gyro_q(w.x()), fx::gyro_q(w.y()), fx::gyro_q(w.z())};
            const bool a = fd.update(f, w, 0.005), b = xd.update(fq, wq, 5000u);
            agree += a == b ? 1 : 0;
            floor_agree += fd.floor_only() == xd.floor_only() ? 1 : 0;
            stances += a ? 1 : 0;
            floor_only += fd.floor_only() ? 1 : 0;
            if (fd.floor_only() && !a) ADD_FAILURE() << "floor_only on a swing sample " << k;
            pl_above += fd.power_law_threshold() > fd.threshold() ? 1 : 0;
            const double plx = std::exp2(static_cast<double>(xd.log2_power_law_threshold_q32()) / 4294967296.0);
            max_rel_pl = std::max(max_rel_pl, std::fabs(plx - fd.power_law_threshold()) / fd.power_law_threshold());
            ++total;
            if (a && still) ++stance_in_stride;
            if (a && amp > 0.5) ++mid_swing_stance;
            if (k % per_stride == per_stride - 1) {
                if (k / per_stride >= 2 && stance_in_stride >= 10) ++strides_with_stance;
                stance_in_stride = 0;
            }
        }
        EXPECT_EQ(pl_above, 0);  // the floor only ever raises the threshold
        EXPECT_LT(max_rel_pl, 1e-4);
        EXPECT_GE(floor_agree, total - total / 500) << floor_agree << " of " << total;
        if (floor_on) {
            EXPECT_GT(floor_only, stances * 9 / 10) << floor_only << " of " << stances;
            EXPECT_EQ(strides_with_stance, 28);
            EXPECT_GT(fd.stride_floor(), 1e4);  // set: the power law missed the last valley
        } else {
            EXPECT_EQ(floor_only, 0);
            EXPECT_EQ(strides_with_stance, 0);
            EXPECT_EQ(fd.stride_floor(), 0.0);
        }
        EXPECT_EQ(mid_swing_stance, 0);
        EXPECT_GE(agree, total - total / 500) << agree << " of " << total << (floor_on ? " (floor on)" : "");
    }
}

// Minimum stance duration (ShoeConfig::min_stance_s): a still run is a stance only from its
// ceil(min_stance_s x rate)-th sample on, so a blip mid-swing (a 50 ms pause in the swing of a
// synthetic gait, still for fewer samples than the minimum) is swing, a long stance starts that
// many samples late and ends on the same sample; the same in seconds at 100 and 400 Hz.
TEST(FixedPoint, ShoeMinStanceDurationDropsShortStillRuns) {
    EXPECT_EQ(nav::ShoeDetector<double>::min_stance_samples(0.0, 400.0), 0);
    EXPECT_EQ(nav::ShoeDetector<double>::min_stance_samples(0.02, 100.0), 2);
    EXPECT_EQ(nav::ShoeDetector<double>::min_stance_samples(0.04, 100.0), 4);
    EXPECT_EQ(nav::ShoeDetector<double>::min_stance_samples(0.04, 400.0), 16);
    EXPECT_EQ(nav::ShoeDetector<double>::min_stance_samples(0.001, 100.0), 1);
    for (const double hz : {100.0, 400.0}) {
        nav::ShoeConfig off, on;
        on.min_stance_s = 0.04;
        const int n = nav::ShoeDetector<double>::min_stance_samples(on.min_stance_s, hz);
        nav::ShoeDetector<double> raw, gated;
        raw.configure(off, hz, 9.80665);
        gated.configure(on, hz, 9.80665);
        EXPECT_EQ(gated.min_stance_run(), n);
        std::mt19937 rng(11);
        std::normal_distribution<double> g(0.0, 1.0);
        int run = 0, short_runs = 0, long_runs = 0, mismatches = 0, gated_stance = 0;
        for (int k = 0; k < static_cast<int>(hz) * 30; ++k) {
            const double ph = std::fmod(k / hz, 1.0);
            const bool still = ph < 0.4 || (ph >= 0.66 && ph < 0.71);  // stance, and a 50 ms pause
            const double amp = still ? 0.0 : std::sin(kPi * (ph - 0.4) / 0.6);
            nav::Vec3<double> f(0.02 * g(rng) + 8.0 * amp, 0.02 * g(rng), -9.80665 + 0.02 * g(rng) + 5.0 * amp);
            nav::Vec3<double> w(0.002 * g(rng), 0.002 * g(rng) + 6.0 * amp, 0.002 * g(rng));
            const bool r = raw.update(f, w, 1.0 / hz), s = gated.update(f, w, 1.0 / hz);
            if (r) {
                ++run;
            } else {
                if (run > 0 && run < n) ++short_runs;
                if (run >= n) ++long_runs;
                run = 0;
            }
            mismatches += s != (r && run >= n) ? 1 : 0;
            gated_stance += s ? 1 : 0;
        }
        EXPECT_GT(short_runs, 10) << hz << " Hz: the pause must give still runs shorter than the minimum";
        EXPECT_GT(long_runs, 20) << hz << " Hz";
        EXPECT_GT(gated_stance, static_cast<int>(hz) * 30 / 5) << hz << " Hz";
        EXPECT_EQ(mismatches, 0) << hz << " Hz";
    }
}

TEST(FixedPoint, ShoeSaturatesOnExtremeInput) {
    nav::ShoeConfig cfg;
    cfg.adaptive = false;
    fx::ShoeDetectorFx xd;
    xd.configure(cfg, 400.0, 9.80665);
    const std::int32_t f[3] = {fx::accel_q(1e9), fx::accel_q(-1e9), fx::accel_q(1e9)};
    const std::int32_t w[3] = {fx::gyro_q(1e9), fx::gyro_q(-1e9), fx::gyro_q(1e9)};
    const std::int32_t f2[3] = {fx::accel_q(-1e9), fx::accel_q(1e9), fx::accel_q(-1e9)};
    for (int k = 0; k < 40; ++k) EXPECT_FALSE(xd.update(k % 2 ? f : f2, w, 2500u));
    EXPECT_GT(xd.statistic(), 1e9);  // the clamped inputs give ~3e9: huge, not wrapped to a small value
    const std::int32_t z[3] = {0, 0, 0};
    for (int k = 0; k < 40; ++k) xd.update(z, z, 2500u);  // zero force: no division by zero
    EXPECT_LT(xd.statistic(), 1e9);
}

// The float and the fixed-point GLRT, configured alike, and the noise of a synthetic walk.
struct GlrtPair {
    nav::QsfDetector<double> f;
    fx::QsfDetectorFx x;
    std::mt19937 rng;
    std::normal_distribution<double> normal{0.0, 1.0};
    GlrtPair(const nav::MagConfig& c, unsigned seed) : rng(seed) {
        f.configure(c);
        x.configure(c);
    }
    double n() { return normal(rng); }
};

TEST(FixedPoint, GlrtAgreesWithFloatAcrossTheWrap) {
    GlrtPair d{nav::MagConfig{}, 3};
    int agree = 0, passed = 0;
    double psi_g = 3.0;
    for (int k = 0; k < 2000; ++k) {
        psi_g = nav::wrap_pi(psi_g + 0.3 * d.n());  // turning, through +-pi many times
        const bool disturbed = (k / 20) % 3 == 0;
        const double psi_m = nav::wrap_pi(psi_g + 0.2 + (disturbed ? 0.2 : 0.02) * d.n());
        const double incl = 1.1 + 0.005 * d.n(), mag = 48.0 + (disturbed ? 3.0 : 0.3) * d.n();
        const auto a = d.f.push(psi_m, psi_g, incl, mag);
        const auto b = d.x.push(fx::angle_bam(psi_m), fx::angle_bam(psi_g), fx::angle_bam(incl), fx::mag_q(mag));
        EXPECT_EQ(a.ready, b.ready);
        agree += (a.proposed == b.proposed && a.qsf == b.qsf && a.iqsf == b.iqsf) ? 1 : 0;
        passed += a.proposed ? 1 : 0;
        if (a.ready) {
            EXPECT_NEAR(fx::stat_to_double(b.glrt_q16), a.glrt, 1e-4 * a.glrt + 1e-4) << k;
        }
    }
    EXPECT_GT(passed, 200);
    EXPECT_GE(agree, 1998);
}

// The optional fourth term (array-gradient spread): computed in both whether on or off, in T only
// when on, and a stance without a spread contributes nothing.
TEST(FixedPoint, GlrtGradientTermAgreesWithFloat) {
    for (const bool on : {false, true}) {
        nav::MagConfig cfg;
        cfg.gradient_term = on;
        cfg.sigma_grad_ut = 0.05;
        GlrtPair d{cfg, 5};
        int agree = 0, flipped = 0;
        double psi_g = 0.5;
        for (int k = 0; k < 2000; ++k) {
            psi_g = nav::wrap_pi(psi_g + 0.2 * d.n());
            const double psi_m = nav::wrap_pi(psi_g + 0.1 + 0.01 * d.n());
            const double incl = 1.1 + 0.002 * d.n(), mag = 48.0 + 0.1 * d.n();
            // A quiet field whose gradient changes in bursts; every 7th stance has no spread.
            const bool burst = (k / 15) % 2 == 0, has_spread = k % 7 != 0;
            const double spread = 0.6 + (burst ? 0.15 : 0.005) * d.n();
            const auto a = d.f.push(psi_m, psi_g, incl, mag, spread, has_spread);
            const auto b = d.x.push(fx::angle_bam(psi_m), fx::angle_bam(psi_g), fx::angle_bam(incl), fx::mag_q(mag),
                                    fx::mag_q(spread), has_spread);
            ASSERT_EQ(a.ready, b.ready);
            agree += a.proposed == b.proposed ? 1 : 0;
            if (!a.ready) continue;
            // The spread's steps in the quiet phase are ~300 LSB of Q16 uT: 1e-3 relative.
            EXPECT_NEAR(fx::stat_to_double(b.glrt_grad_q16), a.glrt_grad, 1e-3 * a.glrt_grad + 1e-4) << k;
            EXPECT_NEAR(fx::stat_to_double(b.glrt_q16), a.glrt, 1e-3 * a.glrt + 1e-4) << k;
            // The term's share of T: all of it when on, none when off.
            const double three = fx::stat_to_double(b.glrt_q16) - (on ? fx::stat_to_double(b.glrt_grad_q16) : 0.0);
            flipped += (three < cfg.gamma) != b.proposed ? 1 : 0;
        }
        EXPECT_GE(agree, 1998) << "gradient term " << on;
        // On, the bursts must fail steps the three terms alone pass; off, none.
        if (on) {
            EXPECT_GT(flipped, 100);
        } else {
            EXPECT_EQ(flipped, 0);
        }
    }
}

}  // namespace
