// Magnetic heading aid: features, calibration fits, detectors, the navigator's heading update.
#include "insole/nav/array_fusion.hpp"
#include "insole/nav/fixed_detectors.hpp"
#include "insole/nav/mag_calibration.hpp"
#include "insole/nav/mag_features.hpp"
#include "insole/nav/navigator.hpp"
#include "insole/nav/qsf_detector.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <new>
#include <vector>

namespace nav = insole::nav;
namespace {
using nav::kPi;
constexpr double kDeg = kPi / 180.0;

TEST(MagWrap, HandlesManyTurnsAndBoundary) {
    EXPECT_NEAR(nav::wrap_pi(3.0 * kPi + 0.1), -kPi + 0.1, 1e-12);
    EXPECT_NEAR(nav::wrap_pi(-7.0 * kPi - 0.2), kPi - 0.2, 1e-12);
    EXPECT_DOUBLE_EQ(nav::wrap_pi(kPi), -kPi);
    EXPECT_NEAR(nav::wrap_pi(179.0 * kDeg - (-179.0 * kDeg)), -2.0 * kDeg, 1e-12);
    EXPECT_NEAR(nav::wrap_pi(1.0f * 10.0f), 10.0f - 4.0f * static_cast<float>(kPi), 1e-5f);
}

TEST(MagFeatures, HeadingInclinationAcrossPlusMinusPi) {
    // Field N 20, D 44 uT (inclination ~65.6 deg); foot at heading 179.5 deg, rolled and pitched.
    const nav::Vec3<double> m_n(20.0, 0.0, 44.0);
    for (double yaw_deg : {179.5, -179.5, 0.0, 90.0}) {
        const double roll = 0.05, pitch = -0.08, yaw = yaw_deg * kDeg;
        const Eigen::Matrix3d C = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                                   Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                                   Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX())).toRotationMatrix();
        const nav::Vec3<double> m_b = C.transpose() * m_n;
        nav::MagStanceFeatures<double> f;
        nav::heading_features(nav::calibrated_levelled(nav::MagCalibration<double>{}, m_b, roll, pitch), 0.0, f);
        EXPECT_NEAR(nav::wrap_pi(f.heading - yaw), 0.0, 1e-9) << yaw_deg;
        EXPECT_NEAR(f.inclination, std::atan2(44.0, 20.0), 1e-9);
        EXPECT_NEAR(f.magnitude, m_n.norm(), 1e-9);
        // accelerometer levelling gives the same attitude at rest
        const nav::Vec2<double> rp = nav::roll_pitch_from_accel<double>(C.transpose() * nav::Vec3<double>(0, 0, -9.8));
        EXPECT_NEAR(rp.x(), roll, 1e-9);
        EXPECT_NEAR(rp.y(), pitch, 1e-9);
    }
}

std::vector<nav::Vec2<double>> ellipse_points(int n, double a, double b, double alpha, nav::Vec2<double> o) {
    std::vector<nav::Vec2<double>> p;
    const Eigen::Matrix2d R = Eigen::Rotation2Dd(alpha).toRotationMatrix();
    for (int i = 0; i < n; ++i) {
        const double t = 2.0 * kPi * i / n;
        p.push_back(o + R * nav::Vec2<double>(a * std::cos(t), b * std::sin(t)));
    }
    return p;
}

TEST(MagCalibration, EllipseAndPaperRecoverIron) {
    const auto p = ellipse_points(72, 30.0, 20.0, 0.6, nav::Vec2<double>(-8.0, 5.0));
    for (int method = 0; method < 2; ++method) {
        nav::MagCalibration<double> c;
        const auto st = method == 0 ? nav::fit_paper(p.data(), p.size(), 1, c) : nav::fit_ellipse(p.data(), p.size(), c);
        ASSERT_EQ(st, nav::MagCalStatus::Ok);
        EXPECT_NEAR(c.offset2.x(), -8.0, 0.1);
        EXPECT_NEAR(c.offset2.y(), 5.0, 0.1);
        EXPECT_NEAR(c.a, 30.0, 0.2);
        EXPECT_NEAR(c.b, 20.0, 0.2);
        EXPECT_NEAR(c.alpha, 0.6, 0.05);
        for (const auto& q : p) EXPECT_NEAR((c.matrix2 * (q - c.offset2)).norm(), 20.0, method == 0 ? 0.3 : 1e-6);
    }
}

TEST(MagCalibration, EllipsoidAndDegenerateInput) {
    std::vector<nav::Vec3<double>> m;
    Eigen::Matrix3d A;
    A << 1.1, 0.05, 0.0, 0.05, 0.9, 0.02, 0.0, 0.02, 1.0;
    const nav::Vec3<double> o(5, -3, 8);
    for (int i = 0; i < 20; ++i)
        for (int j = 1; j < 10; ++j) {
            const double az = 2 * kPi * i / 20, el = kPi * j / 10 - kPi / 2;
            m.push_back(A * nav::Vec3<double>(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el)) * 40.0 + o);
        }
    nav::MagCalibration<double> c;
    ASSERT_EQ(nav::fit_ellipsoid(m.data(), m.size(), c), nav::MagCalStatus::Ok);
    EXPECT_NEAR((c.offset3 - o).norm(), 0.0, 1e-6);
    double r0 = (c.matrix3 * (m[0] - c.offset3)).norm();
    for (const auto& x : m) EXPECT_NEAR((c.matrix3 * (x - c.offset3)).norm(), r0, 1e-6);
    // collinear points: no ellipse
    std::vector<nav::Vec2<double>> line;
    for (int i = 0; i < 20; ++i) line.push_back(nav::Vec2<double>(i, 2.0 * i));
    EXPECT_NE(nav::fit_ellipse(line.data(), line.size(), c), nav::MagCalStatus::Ok);
    EXPECT_EQ(nav::fit_ellipse(line.data(), 3, c), nav::MagCalStatus::TooFewPoints);
}

TEST(MagCalibration, Coverage) {
    std::vector<double> h;
    for (int i = 0; i < 10; ++i) h.push_back((170.0 + 2.0 * i) * kDeg);  // across +-180
    EXPECT_NEAR(nav::heading_coverage_deg(h.data(), h.size()), 19.0, 1.5);
    h.clear();
    for (int i = 0; i < 36; ++i) h.push_back(10.0 * i * kDeg);
    EXPECT_GE(nav::heading_coverage_deg(h.data(), h.size()), 350.0);
}

TEST(QsfDetector, ProposedPassesTurnsIqsfDoesNot) {
    nav::MagConfig mc;
    nav::QsfDetector<double> d;
    d.configure(mc);
    nav::QsfDecision<double> r;
    for (int k = 0; k < 6; ++k) {
        const double psi = nav::wrap_pi(170.0 * kDeg + 5.0 * kDeg * k);  // turning through +-pi
        r = d.push(psi, psi + 0.3, 1.1, 49.0);
    }
    EXPECT_TRUE(r.ready);
    EXPECT_TRUE(r.proposed);
    EXPECT_TRUE(r.qsf);
    EXPECT_FALSE(r.iqsf);
    r = d.push(10.0 * kDeg, 200.0 * kDeg, 1.1, 49.0);  // magnetic heading jumps, gyro does not follow
    EXPECT_FALSE(r.proposed);
    d.reset();
    EXPECT_FALSE(d.push(0.0, 0.0, 1.1, 49.0).ready);
}

// The optional gradient term: (1/W) sum g_k^2/sigma_grad^2 on the step-to-step change of the
// array's magnetometer spread; computed always, added to T only when enabled; a step without a
// spread contributes nothing.
TEST(QsfDetector, GradientTerm) {
    nav::MagConfig mc;
    mc.sigma_grad_ut = 0.1;
    nav::QsfDetector<double> off, on;
    off.configure(mc);
    mc.gradient_term = true;
    on.configure(mc);
    const double spreads[] = {0.10, 0.10, 0.10, 0.10, 0.60};  // a gradient appears at the last step
    nav::QsfDecision<double> a, b;
    for (double sp : spreads) {
        a = off.push(0.0, 0.0, 1.1, 49.0, sp, true);
        b = on.push(0.0, 0.0, 1.1, 49.0, sp, true);
    }
    ASSERT_TRUE(a.ready && b.ready);
    const double expect = (0.5 * 0.5) / (0.1 * 0.1) / 3.0;  // one change of 0.5 uT over W = 3: 8.33
    EXPECT_NEAR(a.glrt_grad, expect, 1e-9);
    EXPECT_NEAR(b.glrt_grad, expect, 1e-9);
    EXPECT_NEAR(a.glrt, 0.0, 1e-12);  // disabled: T unchanged
    EXPECT_TRUE(a.proposed);
    EXPECT_NEAR(b.glrt, expect, 1e-9);
    EXPECT_FALSE(b.proposed);  // 8.33 > gamma 7.5
    // Without a spread (single-IMU recording) the term is 0 and the test passes.
    nav::QsfDetector<double> none;
    none.configure(mc);
    for (double sp : spreads) b = none.push(0.0, 0.0, 1.1, 49.0, sp, false);
    EXPECT_EQ(b.glrt_grad, 0.0);
    EXPECT_TRUE(b.proposed);
}

// The stance spread is that of the stance-mean fields: per-IMU deviations averaged first, so
// zero-mean noise averages out; a changing set of magnetometers or fewer than 3 is invalid.
template <typename S> void check_stance_spread() {
    nav::StanceMagAccumulator<S> acc;
    acc.reset();
    nav::ImuSample<S> in;
    in.mag_valid = true;
    in.mag = nav::Vec3<S>(S(20), S(0), S(45));
    in.mag_mask = 0x0F;  // IMUs 0-3
    const S offs[4] = {S(0.3), S(-0.3), S(0.1), S(-0.1)};  // x deviations (a gradient along x)
    for (int k = 0; k < 40; ++k) {
        const S noise = (k % 2 == 0) ? S(0.5) : S(-0.5);
        for (int i = 0; i < 4; ++i) in.mag_dev[i] = nav::Vec3<S>(offs[i] + noise, -noise, S(0));
        acc.add(in);
    }
    ASSERT_TRUE(acc.spread_valid());
    EXPECT_NEAR(static_cast<double>(acc.spread()), std::sqrt((0.09 + 0.09 + 0.01 + 0.01) / 4.0), 1e-5);
    in.mag_mask = 0x07;  // IMU 3 dropped mid-stance
    acc.add(in);
    EXPECT_FALSE(acc.spread_valid());
    EXPECT_EQ(acc.spread(), S(0));
    acc.reset();
    in.mag_mask = 0x03;  // two magnetometers: no spread
    acc.add(in);
    EXPECT_FALSE(acc.spread_valid());
}
TEST(StanceMagAccumulator, SpreadOfStanceMeans) {
    check_stance_spread<float>();
    check_stance_spread<double>();
}

// A freshly constructed accumulator is empty without a reset(): the navigator can start in a
// stance and add to it before any reset. Built in memory filled with 0xFF bytes (NaN as floats),
// so a sum the constructor leaves indeterminate shows as a NaN spread.
template <typename S> void check_constructed_empty() {
    alignas(nav::StanceMagAccumulator<S>) unsigned char buf[sizeof(nav::StanceMagAccumulator<S>)];
    std::memset(buf, 0xFF, sizeof buf);
    auto* acc = new (buf) nav::StanceMagAccumulator<S>;  // default-initialised, as a member is
    nav::ImuSample<S> in;
    in.mag_valid = true;
    in.mag = nav::Vec3<S>(S(20), S(0), S(45));
    in.mag_mask = 0x07;
    for (int i = 0; i < 3; ++i) in.mag_dev[i] = nav::Vec3<S>(S(0.1) * S(i), S(0), S(0));
    acc->add(in);
    ASSERT_TRUE(acc->spread_valid());
    EXPECT_NEAR(static_cast<double>(acc->spread()), std::sqrt((0.0 + 0.01 + 0.04) / 3.0), 1e-6);
    EXPECT_NEAR(static_cast<double>(acc->mean_mag().z()), 45.0, 1e-6);
    acc->~StanceMagAccumulator<S>();
}
TEST(StanceMagAccumulator, ConstructedEmpty) {
    check_constructed_empty<float>();
    check_constructed_empty<double>();
}

// The stance's last `tail` samples (the toe-off SHOE has not yet seen) stay out of the means.
// Every stance length and tail against a brute-force mean over the samples it says it used:
// between tail and tail + every - 1 left out, all of them when the stance is too short, and
// (tail 0) the whole stance.
template <typename S> void check_stance_tail() {
    auto sample = [](int k) {
        nav::ImuSample<S> in;
        in.accel = nav::Vec3<S>(S(0.01) * S(k), S(-0.02) * S(k % 7), S(-9.8));
        in.mag_valid = (k % 4) == 1;  // 100 Hz magnetometer in 400 Hz frames
        in.mag = nav::Vec3<S>(S(20) + S(0.1) * S(k), S(0), S(45));
        in.mag_mask = 0x07;
        for (int i = 0; i < 3; ++i) in.mag_dev[i] = nav::Vec3<S>(S(0.01) * S(i) * S(k), S(0), S(0));
        return in;
    };
    const double tol = sizeof(S) == 4 ? 2e-4 : 1e-9;
    constexpr std::uint32_t spans = nav::StanceMagAccumulator<S>::kSnapshots - 1;  // intervals the ring spans
    for (std::uint32_t tail : {0u, 1u, 3u, 14u, 35u}) {
        const std::uint32_t every = (tail + spans - 1u) / spans;  // the snapshot interval, ceil(tail / spans)
        nav::StanceMagAccumulator<S> acc;
        acc.configure(tail);
        for (int n = 1; n <= 200; ++n) {
            if (n == 1) acc.reset();
            acc.add(sample(n - 1));
            ASSERT_EQ(acc.samples(), static_cast<std::uint32_t>(n));
            const std::uint32_t used = acc.used_samples();
            if (tail == 0u) {
                ASSERT_EQ(used, acc.samples());
            } else if (used != acc.samples()) {  // trimmed: by tail .. tail + every - 1
                ASSERT_GE(n - used, tail) << "tail " << tail << " n " << n;
                ASSERT_LT(n - used, tail + every) << "tail " << tail << " n " << n;
            } else {  // too short to trim
                ASSERT_LT(static_cast<std::uint32_t>(n), tail + every + 4u) << "tail " << tail << " n " << n;
            }
            double ax = 0, mx = 0, dx = 0;
            int na = 0, nm = 0;
            for (std::uint32_t k = 0; k < used; ++k) {
                const nav::ImuSample<S> in = sample(static_cast<int>(k));
                ax += static_cast<double>(in.accel.x());
                ++na;
                if (in.mag_valid) {
                    mx += static_cast<double>(in.mag.x());
                    dx += static_cast<double>(in.mag_dev[2].x());
                    ++nm;
                }
            }
            ASSERT_EQ(acc.mag_samples(), static_cast<std::uint32_t>(nm));
            EXPECT_NEAR(static_cast<double>(acc.mean_accel().x()), ax / na, tol) << "tail " << tail << " n " << n;
            if (nm > 0) {
                EXPECT_NEAR(static_cast<double>(acc.mean_mag().x()), mx / nm, tol * 10) << "tail " << tail << " n " << n;
                ASSERT_TRUE(acc.spread_valid());
                const double d2 = dx / nm, d1 = d2 / 2.0;  // deviations 0, 0.01 k, 0.02 k
                EXPECT_NEAR(static_cast<double>(acc.spread()), std::sqrt((d1 * d1 + d2 * d2) / 3.0), tol * 10);
            }
        }
    }
}
TEST(StanceMagAccumulator, TailLeftOut) {
    check_stance_tail<float>();
    check_stance_tail<double>();
}

// A toe-off in the tail does not move the stance's features: 100 still samples, then 14 with the
// foot pitching up and accelerating forwards; with the tail left out the mean is the still one.
TEST(StanceMagAccumulator, ToeOffDoesNotTilt) {
    nav::StanceMagAccumulator<double> with, without;
    with.configure(14);
    without.configure(0);
    nav::ImuSample<double> in;
    in.mag_valid = true;
    in.mag = nav::Vec3<double>(20.0, 0.0, 45.0);
    for (int k = 0; k < 114; ++k) {
        in.accel = k < 100 ? nav::Vec3<double>(0.0, 0.0, -9.80665) : nav::Vec3<double>(4.0, 0.0, -9.0);
        with.add(in);
        without.add(in);
    }
    EXPECT_NEAR(with.mean_accel().x(), 0.0, 1e-12);
    EXPECT_GT(without.mean_accel().x(), 0.4);  // 14 of 114 samples at 4 m/s^2: 0.49 m/s^2, 2.9 deg
}

// ArrayFusion emits each used magnetometer's deviation from the fused mean (before the relative
// offsets have learned anything, the deviations are the raw differences), none between samples.
template <typename S> void check_fusion_deviations() {
    nav::ArrayFusionConfig<S> cfg;  // identity mounting, ASA 128
    nav::ArrayFusion<S> fusion(cfg);
    nav::RawArrayFrame f;
    for (int i = 0; i < nav::kArrayImuCount; ++i) {
        f.imu_status[i] = nav::kImuAlive;
        f.accel_lsb[i][2] = -2048;
    }
    // IMUs 0-3 fresh: AK counts [100 + 10 i, 200, 300] -> AK uT x = 15 + 1.5 i -> body y.
    for (int i = 0; i < 4; ++i) {
        f.mag_lsb[i][0] = static_cast<std::int16_t>(100 + 10 * i);
        f.mag_lsb[i][1] = 200;
        f.mag_lsb[i][2] = 300;
        f.mag_status[i] = nav::kMagFresh;
    }
    nav::ImuSample<S> out;
    ASSERT_TRUE(fusion.fuse(f, out));
    ASSERT_TRUE(out.mag_valid);
    EXPECT_EQ(out.mag_mask, 0x0F);
    const double tol = sizeof(S) == 4 ? 1e-4 : 1e-9;
    for (int i = 0; i < 4; ++i) {
        EXPECT_NEAR(static_cast<double>(out.mag_dev[i].y()), 1.5 * (i - 1.5), tol) << "IMU " << i;
        EXPECT_NEAR(static_cast<double>(out.mag_dev[i].x()), 0.0, tol);
        EXPECT_NEAR(static_cast<double>(out.mag_dev[i].z()), 0.0, tol);
    }
    // No fresh magnetometer: no deviations.
    for (int i = 0; i < 4; ++i) f.mag_status[i] = 0;
    ASSERT_TRUE(fusion.fuse(f, out));
    EXPECT_FALSE(out.mag_valid);
    EXPECT_EQ(out.mag_mask, 0);
}
TEST(ArrayFusionMag, DeviationsFromTheMean) {
    check_fusion_deviations<float>();
    check_fusion_deviations<double>();
}

// A non-finite spread: with the term enabled the proposed test fails (T is NaN), QSF and iQSF
// (which do not use it) decide as before; disabled, nothing changes. The accumulator never
// reports a non-finite spread as valid.
TEST(QsfDetector, GradientTermNaN) {
    nav::MagConfig mc;
    nav::QsfDetector<double> off, on, ref;
    off.configure(mc);
    ref.configure(mc);
    mc.gradient_term = true;
    on.configure(mc);
    nav::QsfDecision<double> a, b, r;
    for (int k = 0; k < 5; ++k) {
        const double sp = k == 4 ? std::nan("") : 0.1;
        a = off.push(0.0, 0.0, 1.1, 49.0, sp, true);
        b = on.push(0.0, 0.0, 1.1, 49.0, sp, true);
        r = ref.push(0.0, 0.0, 1.1, 49.0);
    }
    ASSERT_TRUE(a.ready && b.ready);
    EXPECT_TRUE(std::isnan(b.glrt));
    EXPECT_FALSE(b.proposed);
    EXPECT_TRUE(b.qsf);
    EXPECT_TRUE(b.iqsf);
    EXPECT_EQ(a.glrt, r.glrt);
    EXPECT_TRUE(a.proposed);
    EXPECT_TRUE(a.qsf && a.iqsf);

    nav::StanceMagAccumulator<double> acc;
    acc.reset();
    nav::ImuSample<double> in;
    in.mag_valid = true;
    in.mag = nav::Vec3<double>(20.0, 0.0, 45.0);
    in.mag_mask = 0x07;
    for (int i = 0; i < 3; ++i) in.mag_dev[i] = nav::Vec3<double>(0.1 * i, 0.0, 0.0);
    in.mag_dev[1].z() = std::numeric_limits<double>::infinity();
    acc.add(in);
    EXPECT_FALSE(acc.spread_valid());
    EXPECT_EQ(acc.spread(), 0.0);
}

// Disabled (the default), T is bit-for-bit the three-term statistic whatever the spreads and
// sigma_grad: the same as a detector never given a spread, and the hand-computed sum.
TEST(QsfDetector, GradientTermOffLeavesTUnchanged) {
    nav::MagConfig mc;
    ASSERT_FALSE(mc.gradient_term);
    nav::QsfDetector<double> plain, fed;
    plain.configure(mc);
    mc.sigma_grad_ut = 1e-6;
    fed.configure(mc);
    std::vector<double> psi, incl, mag;
    for (int k = 0; k < 12; ++k) {
        psi.push_back(0.01 * std::sin(1.3 * k));
        incl.push_back(1.1 + 0.003 * std::cos(0.7 * k));
        mag.push_back(49.0 + 0.2 * std::sin(2.1 * k));
        const nav::QsfDecision<double> p = plain.push(psi.back(), 0.0, incl.back(), mag.back());
        const nav::QsfDecision<double> f = fed.push(psi.back(), 0.0, incl.back(), mag.back(), 0.3 * k, true);
        ASSERT_EQ(p.ready, f.ready);
        EXPECT_EQ(std::memcmp(&p.glrt, &f.glrt, sizeof(double)), 0) << "step " << k;
        EXPECT_EQ(p.proposed, f.proposed);
        if (!p.ready) continue;
        EXPECT_GT(f.glrt_grad, 1e9);  // the term is computed (and huge), just not added
        double t = 0.0;
        for (int j = k - 2; j <= k; ++j) {
            const double d = psi[j] - psi[j - 1], di = incl[j] - incl[j - 1], dm = mag[j] - mag[j - 1];
            t += d * d / (1.0 * kDeg * 1.0 * kDeg) + di * di / (0.4 * kDeg * 0.4 * kDeg) + dm * dm / (0.25 * 0.25);
        }
        EXPECT_NEAR(p.glrt, t / 3.0, 1e-9 * (1.0 + t));
    }
}

// QSF and iQSF each have their own magnitude threshold: a 0.5 uT step passes one and fails the
// other, in float and in fixed point, whichever way round they are set.
TEST(QsfDetector, QsfAndIqsfMagnitudeThresholdsAreIndependent) {
    for (const bool qsf_tighter : {true, false}) {
        SCOPED_TRACE(qsf_tighter);
        nav::MagConfig mc;
        mc.qsf_mag_rate_ut = qsf_tighter ? 0.35 : 1.0;
        mc.iqsf_mag_rate_ut = qsf_tighter ? 1.0 : 0.35;
        nav::QsfDetector<double> d;
        nav::fx::QsfDetectorFx fixed;
        d.configure(mc);
        fixed.configure(mc);
        nav::QsfDecision<double> r;
        nav::fx::QsfDecisionFx rf;
        for (int k = 0; k < 5; ++k) {
            const double mag = 49.0 + 0.5 * k;  // 0.5 uT per step, heading constant
            r = d.push(0.1, 0.1, 1.1, mag);
            rf = fixed.push(nav::fx::angle_bam(0.1), nav::fx::angle_bam(0.1), nav::fx::angle_bam(1.1), nav::fx::mag_q(mag));
        }
        ASSERT_TRUE(r.ready && rf.ready);
        EXPECT_EQ(r.qsf, !qsf_tighter);
        EXPECT_EQ(r.iqsf, qsf_tighter);
        EXPECT_EQ(rf.qsf, r.qsf);
        EXPECT_EQ(rf.iqsf, r.iqsf);
    }
}

// The statistics behind the decisions (what `insole roc` sweeps) agree with the decisions.
TEST(QsfDetector, StatisticsMatchDecisions) {
    nav::MagConfig mc;
    nav::QsfDetector<double> d;
    d.configure(mc);
    nav::QsfDecision<double> r;
    const double mags[] = {49.0, 49.2, 49.5, 49.4, 52.0};
    for (int k = 0; k < 5; ++k) {
        r = d.push(0.1 + 0.01 * k, 0.1, 1.1, mags[k]);
        if (!r.ready) continue;
        EXPECT_EQ(r.qsf, r.qsf_stat < mc.qsf_mag_rate_ut);
        EXPECT_EQ(r.iqsf, r.iqsf_stat < 1.0);
        EXPECT_EQ(r.proposed, r.glrt < mc.gamma);
    }
    EXPECT_NEAR(r.qsf_stat, 2.6, 1e-9);                    // the 49.4 -> 52.0 step
    EXPECT_NEAR(r.iqsf_stat, 2.6 / mc.iqsf_mag_rate_ut, 1e-9);
    EXPECT_FALSE(r.qsf);
    d.reset();
    for (int k = 0; k < 5; ++k) r = d.push(0.0, 0.0, 1.1, k == 4 ? std::nan("") : 49.0);
    EXPECT_TRUE(r.ready);
    EXPECT_FALSE(r.qsf);   // a NaN fails every test
    EXPECT_FALSE(r.iqsf);
    EXPECT_FALSE(r.proposed);
}

// Walk simulator for the navigator: stance 0.3 s, swing 0.7 s (1 m forward) at 400 Hz, mag at
// 100 Hz from a fixed earth field, optional disturbance.
struct Walk {
    double rate = 400.0;
    std::int64_t t_us = 0;
    int frame = 0;
    bool mag_on = true;
    template <typename F> void run(nav::Navigator<double>& n, int steps, F mag_of, std::vector<nav::NavOutput<double>>* outs) {
        nav::NavOutput<double> out;
        for (int s = 0; s < steps + 1; ++s) {
            for (int i = 0; i < 400; ++i, ++frame) {
                nav::ImuSample<double> in;
                in.t_us = t_us;
                t_us += 2500;
                const bool swing = s > 0 && i >= 280;
                const double ph = (i - 280) / 120.0;
                in.accel = nav::Vec3<double>(swing ? 6.0 * std::sin(2 * kPi * ph) : 0.0, 0.0, -9.80665);
                in.gyro = nav::Vec3<double>(0.0, swing ? 2.0 * std::sin(2 * kPi * ph) : 0.0, 0.0);
                in.mag_valid = mag_on && frame % 4 == 0;
                in.mag = mag_of(s, in.mag_valid);
                n.process(in, out);
                if (outs && out.mag_event) outs->push_back(out);
            }
        }
    }
};

// The update's mechanics from the first fix: the consistency fall-back (on by default, its first
// 16 fixes only tested) is off here and has its own test below.
nav::NavConfig cfg_with(std::uint32_t method) {
    nav::NavConfig c;
    c.mag.method = method;
    c.mag.consistency_window = 0;
    return c;
}

TEST(NavigatorMag, MissingMagnetometerNeverAids) {
    nav::Navigator<double> n(cfg_with(3), 400.0);
    Walk w;
    w.mag_on = false;
    w.run(n, 8, [](int, bool) { return nav::Vec3<double>::Zero(); }, nullptr);
    EXPECT_EQ(n.health().mag_stances, 0u);
    EXPECT_EQ(n.health().heading_updates, 0u);
    EXPECT_GE(n.health().mag_stances_missing, 1u);
}

TEST(NavigatorMag, SaturatedMagnetometerRejected) {
    nav::Navigator<double> n(cfg_with(3), 400.0);
    Walk w;
    w.run(n, 8, [](int, bool) { return nav::Vec3<double>(4912.0, 4912.0, -4912.0); }, nullptr);  // AK8963 full scale
    EXPECT_GE(n.health().mag_rejected_magnitude, 4u);
    EXPECT_EQ(n.health().heading_updates, 0u);
}

TEST(NavigatorMag, StraightWalkAidsAndZuptIsUntouched) {
    const auto field = [](int, bool) { return nav::Vec3<double>(20.0, 0.0, 44.0); };
    nav::Navigator<double> aided(cfg_with(3), 400.0), plain(cfg_with(0), 400.0);
    std::vector<nav::NavOutput<double>> o1, o2;
    Walk w1, w2;
    w1.run(aided, 10, field, &o1);
    w2.run(plain, 10, field, &o2);
    EXPECT_GE(aided.health().heading_updates, 5u);
    EXPECT_EQ(plain.health().heading_updates, 0u);
    EXPECT_EQ(plain.health().heading_detections, 0u);
    ASSERT_FALSE(o2.empty());
    EXPECT_NEAR(o2.back().mag_heading, 0.0, 1e-6);
    bool any_qsf = false;
    for (const auto& o : o1) any_qsf = any_qsf || o.qsf;
    EXPECT_TRUE(any_qsf);
}

TEST(NavigatorMag, ConsistencyFallBackSuspendsADriftingFieldOnly) {
    // A straight walk (the gyro turns nothing) whose magnetic heading creeps 1.5 deg a step: iQSF
    // passes every step (under its 2 deg/step), so without the fall-back every fix is applied and
    // drags the heading along; with it (K = 8, sigma 2 deg, suspend 4, resume 2) the magnetic
    // heading leaves the gyro's by more than a constant, the aid is suspended, counted, and stays
    // so. A constant field is never suspended after its first K fixes (tested, not applied).
    const auto creeping = [](int s, bool) {
        const double h = 1.5 * kDeg * s;
        return nav::Vec3<double>(20.0 * std::cos(h), 20.0 * std::sin(h), 44.0);
    };
    const auto constant = [](int, bool) { return nav::Vec3<double>(20.0, 0.0, 44.0); };
    nav::NavConfig on = cfg_with(2);
    on.mag.consistency_window = 8;
    on.mag.consistency_sigma_rad = 2.0 * kDeg;
    on.mag.consistency_suspend = 4.0;
    on.mag.consistency_resume = 2.0;
    nav::NavConfig off = on;
    off.mag.consistency_window = 0;
    nav::Navigator<double> a(on, 400.0), b(off, 400.0), c(on, 400.0);
    std::vector<nav::NavOutput<double>> oa, ob;
    Walk w1, w2, w3;
    w1.run(a, 30, creeping, &oa);
    w2.run(b, 30, creeping, &ob);
    w3.run(c, 30, constant, nullptr);
    EXPECT_GE(b.health().heading_detections, 20u);
    EXPECT_EQ(b.health().heading_suspended, 0u);
    EXPECT_EQ(a.health().heading_detections, b.health().heading_detections);
    EXPECT_EQ(a.health().heading_suspensions, 1u);
    EXPECT_GE(a.health().heading_suspended, 10u);
    EXPECT_EQ(a.health().heading_updates + a.health().heading_suspended + a.health().heading_rejected_gate,
              a.health().heading_detections);
    ASSERT_FALSE(oa.empty());
    EXPECT_TRUE(oa.back().heading_suspended);
    // Suspended, the heading stays with the gyro's (0: 1e-4 deg at the end); without the
    // fall-back the creeping field drags it (0.56 deg at the end of this walk: the gate refuses
    // the larger innovations, so it does not follow the field's 45 deg).
    EXPECT_LT(std::fabs(oa.back().euler.z()), 0.05 * kDeg);
    EXPECT_GT(std::fabs(ob.back().euler.z()), 0.3 * kDeg);
    EXPECT_GE(c.health().heading_updates, 15u);
    EXPECT_LE(c.health().heading_suspended, 8u);  // only the first window, tested before the aid starts
    EXPECT_EQ(c.health().heading_suspensions, 0u);
}

TEST(NavigatorMag, InnovationFailingTheGateIsCounted) {
    // The field is quasi-static but points 60 deg away from the INS heading (known to 0.1 deg):
    // every detection's innovation fails the chi-square gate; nothing is applied.
    const double h = 60.0 * kDeg;
    const auto field = [h](int, bool) { return nav::Vec3<double>(20.0 * std::cos(h), 20.0 * std::sin(h), 44.0); };
    // With the site's declination known (the offset's prior 3 deg) every detection's innovation
    // fails the chi-square gate; nothing is applied.
    nav::NavConfig known = cfg_with(3);
    known.mag.offset_sigma_rad = nav::kOffsetSigmaSiteRad;
    nav::Navigator<double> n(known, 400.0);
    Walk w;
    w.run(n, 10, field, nullptr);
    EXPECT_GE(n.health().heading_detections, 5u);
    EXPECT_EQ(n.health().heading_rejected_gate, n.health().heading_detections);
    EXPECT_EQ(n.health().heading_updates, 0u);
    // With the offset unknown (the default) the same constant 60 deg is learnt as the offset, and
    // the track heading stays where the INS had it.
    nav::Navigator<double> u(cfg_with(3), 400.0);
    Walk w2;
    w2.run(u, 10, field, nullptr);
    EXPECT_GE(u.health().heading_updates, 5u);
    EXPECT_NEAR(u.heading_offset(), -h, 2.0 * kDeg);
    EXPECT_LT(std::sqrt(u.heading_offset_var()), 12.0 * kDeg);
}

TEST(NavigatorMag, HeadingUpdateAcrossPlusMinusPi) {
    // Walking at +179.5 deg (INS) with a field that reads -179.5 deg: the innovation is +1 deg, not
    // -359 deg, so it passes the gate and is applied; the yaw stays at the +-pi boundary.
    const double h = 179.5 * kDeg;
    const auto field = [h](int, bool) { return nav::Vec3<double>(20.0 * std::cos(h), 20.0 * std::sin(h), 44.0); };
    nav::NavConfig c = cfg_with(3);
    c.initial_yaw_rad = 179.5 * kDeg;
    nav::Navigator<double> n(c, 400.0);
    std::vector<nav::NavOutput<double>> outs;
    Walk w;
    w.run(n, 10, field, &outs);
    EXPECT_GE(n.health().heading_updates, 5u);
    EXPECT_EQ(n.health().heading_rejected_gate, 0u);
    double max_innov = 0.0;
    for (const auto& o : outs) {
        if (o.mag_valid) {
            EXPECT_GT(std::fabs(o.mag_heading), 179.0 * kDeg);
        }
        if (o.qsf) max_innov = std::max(max_innov, std::fabs(o.heading_innovation));
    }
    EXPECT_GT(max_innov, 0.0);
    EXPECT_LT(max_innov, 1.5 * kDeg);
    EXPECT_GT(std::fabs(outs.back().euler.z()), 179.0 * kDeg);  // pulled towards -179.5, through pi
}

TEST(NavigatorMag, OverflowedAk8963NeverReachesTheHeading) {
    // Every AK8963 reports ST2.HOFL (counts pinned at full scale) during the walk: the fusion drops
    // each sample, the stances have no magnetic data, the aid never fires.
    nav::ArrayFusionConfig<double> fc;
    nav::ArrayFusion<double> fusion(fc);
    nav::NavConfig cfg = cfg_with(3);
    nav::Navigator<double> n(cfg, 400.0);
    nav::NavOutput<double> out;
    std::int64_t t_us = 0;
    std::uint32_t fused_with_mag = 0;
    for (int s = 0; s < 9; ++s) {
        for (int i = 0; i < 400; ++i) {
            nav::RawArrayFrame f;
            f.t_us = t_us;
            t_us += 2500;
            const bool swing = s > 0 && i >= 280;
            const double ph = (i - 280) / 120.0;
            for (int k = 0; k < nav::kArrayImuCount; ++k) {
                f.imu_status[k] = nav::kImuAlive;
                f.accel_lsb[k][0] = static_cast<std::int16_t>(swing ? 1253.0 * std::sin(2 * kPi * ph) : 0.0);
                f.accel_lsb[k][2] = -2048;
                // A 1-LSB dither, as real sensors have: constant registers are a stuck IMU.
                f.accel_lsb[k][1] = static_cast<std::int16_t>((i + k) % 3 - 1);
                f.gyro_lsb[k][2] = static_cast<std::int16_t>((i + 2 * k) % 3 - 1);
                f.gyro_lsb[k][1] = static_cast<std::int16_t>(swing ? 2.0 / (kPi / 180.0) * 16.4 * std::sin(2 * kPi * ph) : 0.0);
                f.mag_lsb[k][0] = f.mag_lsb[k][1] = 32760;
                f.mag_lsb[k][2] = -32760;
                f.mag_status[k] = i % 4 == 0 ? static_cast<std::uint8_t>(nav::kMagFresh | nav::kMagOverflow) : 0;
            }
            nav::ImuSample<double> in;
            ASSERT_TRUE(fusion.fuse(f, in));
            fused_with_mag += in.mag_valid ? 1u : 0u;
            n.process(in, out);
        }
    }
    EXPECT_EQ(fused_with_mag, 0u);
    EXPECT_GE(fusion.counters().mag_overflow[0], 800u);
    EXPECT_GE(n.health().mag_stances_missing, 5u);
    EXPECT_EQ(n.health().mag_stances, 0u);
    EXPECT_EQ(n.health().heading_updates, 0u);
}

}  // namespace
