// Robust array fusion (v2): calibration, dead / stuck / saturated / outlier exclusion with
// persistence and hysteresis, lever-arm compensation, magnetometer faults. Float and double.
#include "insole/nav/array_fusion.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>

namespace {

using namespace insole::nav;

template <typename S> class RobustFusionTest : public ::testing::Test {};
using Scalars = ::testing::Types<float, double>;
TYPED_TEST_SUITE(RobustFusionTest, Scalars);

// The insole_v1 geometry: 2 x 2 on each side, bottom ones upside down.
template <typename S> ArrayFusionConfig<S> board() {
    ArrayFusionConfig<S> cfg;
    for (int i = 0; i < kArrayImuCount; ++i) {
        if (i >= 4) cfg.mounting_bs[i] = upside_down_about_x<S>();
        cfg.position_b[i] = Vec3<S>(S((i & 1) ? 0.012 : -0.012), S((i & 2) ? 0.014 : -0.014), S(i < 4 ? -0.0008 : 0.0008));
    }
    return cfg;
}

// Deterministic small noise (a few LSB), different per IMU, axis and frame.
int jitter(int frame, int imu, int axis) {
    const std::uint32_t h = static_cast<std::uint32_t>(frame) * 73856093u ^ static_cast<std::uint32_t>(imu) * 19349663u ^
                            static_cast<std::uint32_t>(axis) * 83492791u;
    return static_cast<int>((h >> 7) % 7u) - 3;
}

// Frames of a rigid board: body rate w, angular acceleration alpha, specific force f0 at the origin.
template <typename S> struct Rig {
    ArrayFusionConfig<S> cfg = board<S>();
    ArrayFusion<S> plain{cfg};  // for its conversion matrices
    RawArrayFrame frame(int n, const Vec3<S>& f0, const Vec3<S>& w, const Vec3<S>& alpha = Vec3<S>::Zero()) const {
        RawArrayFrame r;
        r.t_us = static_cast<std::int64_t>(n) * 2500;
        r.frame = n;
        for (int i = 0; i < kArrayImuCount; ++i) {
            r.imu_status[i] = kImuAlive;
            const Vec3<S>& p = cfg.position_b[i];
            const Vec3<S> fi = f0 + w.cross(w.cross(p)) + alpha.cross(p);
            const Vec3<S> ca = plain.accel_matrix(i).inverse() * fi;
            const Vec3<S> cg = plain.gyro_matrix(i).inverse() * w;
            for (int a = 0; a < 3; ++a) {
                r.accel_lsb[i][a] = static_cast<std::int16_t>(std::lround(static_cast<double>(ca[a])) + jitter(n, i, a));
                r.gyro_lsb[i][a] = static_cast<std::int16_t>(std::lround(static_cast<double>(cg[a])) + jitter(n, i, a + 3));
            }
        }
        return r;
    }
};

template <typename S> Vec3<S> gravity() { return Vec3<S>(S(0), S(0), S(-9.80665)); }

TYPED_TEST(RobustFusionTest, NominalRotationKeepsEveryImuAndRemovesTheLeverArm) {
    using S = TypeParam;
    Rig<S> rig;
    ArrayFusion<S> fusion(rig.cfg);
    // 8 rad/s about y (a swinging foot) and 300 rad/s^2: lever-arm terms up to about 1.5 m/s^2,
    // above the accel gate (6 x 0.117 = 0.7 m/s^2) without the compensation.
    const Vec3<S> w(S(0), S(8), S(0)), alpha(S(0), S(300), S(50));
    ImuSample<S> out;
    for (int n = 0; n < 12; ++n) {  // 8 -> 16 rad/s
        const Vec3<S> wn = w + alpha * (S(n) * S(0.0025));
        ASSERT_TRUE(fusion.fuse(rig.frame(n, gravity<S>(), wn, alpha), out));
        if (n == 0) continue;  // no angular acceleration estimate yet: every IMU beyond the gate
        EXPECT_EQ(fusion.health().excluded, 0) << "frame " << n;
        EXPECT_EQ(fusion.usage().accel_mask, 0xFF) << "frame " << n;
        if (n > 0) {
            EXPECT_NEAR(static_cast<double>((out.accel - gravity<S>()).norm()), 0.0, 0.02) << "frame " << n;
        }
    }
}

TYPED_TEST(RobustFusionTest, DeadImuIsFlaggedOnItsFirstFrame) {
    using S = TypeParam;
    Rig<S> rig;
    ArrayFusion<S> fusion(rig.cfg);
    ImuSample<S> out;
    for (int n = 0; n < 20; ++n) {
        RawArrayFrame f = rig.frame(n, gravity<S>(), Vec3<S>::Zero());
        if (n >= 10) {  // answers, but every register reads 0
            for (int a = 0; a < 3; ++a) f.accel_lsb[2][a] = f.gyro_lsb[2][a] = 0;
        }
        ASSERT_TRUE(fusion.fuse(f, out));
        EXPECT_EQ((fusion.health().excluded >> 2) & 1, n >= 10 ? 1 : 0) << "frame " << n;
        if (n >= 10) {
            EXPECT_EQ(fusion.health().reason[2] & kImuHealthFaultBits, kImuHealthDead);
            EXPECT_EQ(out.imu_excluded, 0x04);
            EXPECT_NEAR(static_cast<double>(out.accel.z()), -9.80665, 0.05);
        }
    }
}

TYPED_TEST(RobustFusionTest, StuckImuIsFlaggedAfterTheStuckWindow) {
    using S = TypeParam;
    Rig<S> rig;
    RobustFusionConfig<S> rc;
    ArrayFusion<S> fusion(rig.cfg, nullptr, rc);
    RawArrayFrame held{};
    ImuSample<S> out;
    int flagged_at = -1;
    for (int n = 0; n < 30; ++n) {
        RawArrayFrame f = rig.frame(n, gravity<S>(), Vec3<S>(S(0.1), S(0), S(0)));
        if (n == 10) held = f;
        if (n >= 10)
            for (int a = 0; a < 3; ++a) {
                f.accel_lsb[5][a] = held.accel_lsb[5][a];
                f.gyro_lsb[5][a] = held.gyro_lsb[5][a];
            }
        ASSERT_TRUE(fusion.fuse(f, out));
        if (flagged_at < 0 && (fusion.health().reason[5] & kImuHealthStuck)) flagged_at = n;
        if (n < 10) {
            EXPECT_EQ(fusion.health().excluded, 0);
        }
    }
    EXPECT_EQ(flagged_at, 10 + rc.stuck_frames - 1);
}

TYPED_TEST(RobustFusionTest, SaturatedImuIsFlaggedAtOnceAndOnlyForItsSensor) {
    using S = TypeParam;
    Rig<S> rig;
    ArrayFusion<S> fusion(rig.cfg);
    RawArrayFrame f = rig.frame(0, gravity<S>(), Vec3<S>::Zero());
    f.accel_lsb[6][0] = INT16_MAX;
    ImuSample<S> out;
    ASSERT_TRUE(fusion.fuse(f, out));
    EXPECT_EQ(fusion.health().reason[6] & kImuHealthFaultBits, kImuHealthSaturated);
    EXPECT_EQ(fusion.usage().accel_mask, 0xBF);
    EXPECT_EQ(fusion.usage().gyro_mask, 0xFF);
}

TYPED_TEST(RobustFusionTest, OutlierNeedsPersistenceAndIsReadmittedWithHysteresis) {
    using S = TypeParam;
    Rig<S> rig;
    RobustFusionConfig<S> rc;
    ArrayFusion<S> fusion(rig.cfg, nullptr, rc);
    ImuSample<S> out;
    const auto offset = [&](RawArrayFrame& f, int counts) {
        for (int a = 0; a < 3; ++a) f.gyro_lsb[1][a] = static_cast<std::int16_t>(f.gyro_lsb[1][a] + counts);
    };
    // One bad frame (a spike): dropped from that frame, not excluded.
    RawArrayFrame f = rig.frame(0, gravity<S>(), Vec3<S>::Zero());
    offset(f, 600);  // 0.64 rad/s on each axis
    ASSERT_TRUE(fusion.fuse(f, out));
    EXPECT_EQ(fusion.usage().gyro_mask, 0xFD);
    EXPECT_EQ(fusion.health().excluded, 0);
    EXPECT_NEAR(static_cast<double>(out.gyro.norm()), 0.0, 0.01);
    // A lasting bias from frame 10: excluded at frame 10 + persist - 1.
    int excluded_at = -1, back_at = -1;
    for (int n = 1; n < 200; ++n) {
        f = rig.frame(n, gravity<S>(), Vec3<S>::Zero());
        if (n >= 10 && n < 60) offset(f, 600);
        ASSERT_TRUE(fusion.fuse(f, out));
        const bool ex = (fusion.health().excluded & 0x02) != 0;
        if (ex && excluded_at < 0) excluded_at = n;
        if (!ex && excluded_at >= 0 && back_at < 0) back_at = n;
        EXPECT_NEAR(static_cast<double>(out.gyro.norm()), 0.0, 0.01) << "frame " << n;
    }
    EXPECT_EQ(excluded_at, 10 + rc.persist_frames - 1);
    EXPECT_EQ(fusion.health().reason[1] & kImuHealthFaultBits, 0);
    EXPECT_EQ(back_at, 60 + rc.readmit_frames - 1);
}

TYPED_TEST(RobustFusionTest, CalibrationRemovesBiasScaleAndMisalignment) {
    using S = TypeParam;
    Rig<S> rig;
    // IMU 3's gyro reads 0.05 rad/s too high on x and 2 % too much on y: the calibration undoes it.
    ImuCalibration<S> cal[kArrayImuCount];
    cal[3].gyro.bias = Vec3<S>(S(0.05), S(0), S(0));
    cal[3].gyro.t(1, 1) = S(1) / S(1.02);
    cal[3].gyro.t(0, 1) = S(0.01);  // misalignment term
    ArrayFusion<S> fusion(rig.cfg, cal);
    const Vec3<S> w(S(0.3), S(1.0), S(-0.2));
    RawArrayFrame f = rig.frame(0, gravity<S>(), w);
    // Distort IMU 3's raw gyro by the inverse of its calibration.
    const Mat3<S> k = rig.plain.gyro_matrix(3);  // counts -> body (top mounted: sensor = body)
    const Vec3<S> sensor = cal[3].gyro.t.inverse() * w + cal[3].gyro.bias;
    const Vec3<S> c = k.inverse() * sensor;
    for (int a = 0; a < 3; ++a) f.gyro_lsb[3][a] = static_cast<std::int16_t>(std::lround(static_cast<double>(c[a])));
    ImuSample<S> out;
    ASSERT_TRUE(fusion.fuse(f, out));
    EXPECT_EQ(fusion.usage().gyro_mask, 0xFF);
    EXPECT_NEAR(static_cast<double>((out.gyro - w).norm()), 0.0, 2e-3);
}

TYPED_TEST(RobustFusionTest, MagnetometerOverflowAndAbsenceAreExcludedAMissingSampleIsNot) {
    using S = TypeParam;
    Rig<S> rig;
    RobustFusionConfig<S> rc;
    ArrayFusion<S> fusion(rig.cfg, nullptr, rc);
    ImuSample<S> out;
    for (int n = 0; n < 200; ++n) {
        RawArrayFrame f = rig.frame(n, gravity<S>(), Vec3<S>::Zero());
        const bool due = n % 4 == 0 && n != 40;  // 100 Hz, one sample missing at frame 40
        for (int i = 0; i < kArrayImuCount; ++i) {
            for (int a = 0; a < 3; ++a) f.mag_lsb[i][a] = static_cast<std::int16_t>(100 * (a + 1) + jitter(n, i, a + 6));
            f.mag_status[i] = due ? kMagFresh : 0;
        }
        if (due) f.mag_status[4] = kMagFresh | kMagOverflow;  // IMU 4: HOFL
        f.mag_status[7] = 0;                                  // IMU 7: AK8963 absent
        ASSERT_TRUE(fusion.fuse(f, out));
        EXPECT_EQ(fusion.health().excluded, 0) << "frame " << n;  // accel/gyro untouched
        const std::uint8_t mex = fusion.health().mag_excluded;
        EXPECT_EQ((mex >> 4) & 1, 1) << "frame " << n;
        const int dead_expected = (n + 1 >= rc.mag_dead_frames) ? 1 : 0;
        EXPECT_EQ((mex >> 7) & 1, dead_expected) << "frame " << n;
        EXPECT_EQ(mex & 0x6F, 0) << "frame " << n;  // the missing 100 Hz sample is not a fault
        if (due) {
            EXPECT_TRUE(out.mag_valid);
            EXPECT_EQ(fusion.usage().mag_mask, 0x6F);
        }
    }
}

TYPED_TEST(RobustFusionTest, DisabledIsThePlainMean) {
    using S = TypeParam;
    Rig<S> rig;
    RobustFusionConfig<S> rc;
    rc.enabled = false;
    ArrayFusion<S> fusion(rig.cfg, nullptr, rc);
    RawArrayFrame f = rig.frame(0, gravity<S>(), Vec3<S>::Zero());
    for (int a = 0; a < 3; ++a) f.gyro_lsb[1][a] = static_cast<std::int16_t>(f.gyro_lsb[1][a] + 800);
    ImuSample<S> out;
    ASSERT_TRUE(fusion.fuse(f, out));
    EXPECT_EQ(fusion.usage().gyro_mask, 0xFF);
}

}  // namespace
