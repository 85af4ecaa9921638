// Magnetic heading aid: features, calibration fits, detectors, the navigator's heading update.
#include "insole/nav/array_fusion.hpp"
#include "insole/nav/mag_calibration.hpp"
#include "insole/nav/mag_features.hpp"
#include "insole/nav/navigator.hpp"
#include "insole/nav/qsf_detector.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace nav = insole::nav;
namespace {
constexpr double kPi = 3.14159265358979323846;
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
    EXPECT_NEAR(r.iqsf_stat, 2.6 / mc.qsf_mag_rate_ut, 1e-9);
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

nav::NavConfig cfg_with(std::uint32_t method) {
    nav::NavConfig c;
    c.mag.method = method;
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

TEST(NavigatorMag, InnovationFailingTheGateIsCounted) {
    // The field is quasi-static but points 60 deg away from the INS heading (known to 0.1 deg):
    // every detection's innovation fails the chi-square gate; nothing is applied.
    const double h = 60.0 * kDeg;
    const auto field = [h](int, bool) { return nav::Vec3<double>(20.0 * std::cos(h), 20.0 * std::sin(h), 44.0); };
    nav::Navigator<double> n(cfg_with(3), 400.0);
    Walk w;
    w.run(n, 10, field, nullptr);
    EXPECT_GE(n.health().heading_detections, 5u);
    EXPECT_EQ(n.health().heading_rejected_gate, n.health().heading_detections);
    EXPECT_EQ(n.health().heading_updates, 0u);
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
