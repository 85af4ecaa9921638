// Array fusion v1 against hand-computed numbers (datasheet scale factors, ASA formula, AK8963
// axis convention, upside-down mounting), not against the simulator.
#include "insole/nav/array_fusion.hpp"

#include <gtest/gtest.h>

namespace {

using namespace insole::nav;

template <typename S> class ArrayFusionTest : public ::testing::Test {};
using Scalars = ::testing::Types<float, double>;
TYPED_TEST_SUITE(ArrayFusionTest, Scalars);

template <typename S> ArrayFusionConfig<S> board_4top_4bottom() {
    ArrayFusionConfig<S> cfg;
    for (int i = 4; i < kArrayImuCount; ++i) cfg.mounting_bs[i] = upside_down_about_x<S>();
    return cfg;
}

RawArrayFrame all_alive() {
    RawArrayFrame f;
    for (int i = 0; i < kArrayImuCount; ++i) f.imu_status[i] = kImuAlive;
    return f;
}

void set3(std::int16_t (&v)[3], int x, int y, int z) {
    v[0] = static_cast<std::int16_t>(x);
    v[1] = static_cast<std::int16_t>(y);
    v[2] = static_cast<std::int16_t>(z);
}

template <typename S> double tol() { return sizeof(S) == 4 ? 2e-5 : 1e-12; }

TYPED_TEST(ArrayFusionTest, FlatAtRestGivesMinusGOnZ) {
    using S = TypeParam;
    ArrayFusion<S> fusion(board_4top_4bottom<S>());
    RawArrayFrame f = all_alive();
    // Top chips see -1 g on their z (2048 LSB/g), bottom chips (z flipped) see +1 g.
    for (int i = 0; i < 4; ++i) set3(f.accel_lsb[i], 0, 0, -2048);
    for (int i = 4; i < 8; ++i) set3(f.accel_lsb[i], 0, 0, 2048);
    ImuSample<S> out;
    ASSERT_TRUE(fusion.fuse(f, out));
    EXPECT_NEAR(static_cast<double>(out.accel.x()), 0.0, tol<S>());
    EXPECT_NEAR(static_cast<double>(out.accel.y()), 0.0, tol<S>());
    EXPECT_NEAR(static_cast<double>(out.accel.z()), -9.80665, 10 * tol<S>());
    EXPECT_EQ(fusion.usage().accel_mask, 0xFF);
    EXPECT_FALSE(out.mag_valid);
}

TYPED_TEST(ArrayFusionTest, GyroScaleAndBottomMountingSigns) {
    using S = TypeParam;
    ArrayFusionConfig<S> cfg = board_4top_4bottom<S>();
    ArrayFusion<S> fusion(cfg);
    // IMU 0 (top): 164 LSB on x = 10 deg/s = 0.17453292519943295 rad/s about body x.
    // IMU 4 (bottom): 164 LSB on y = 10 deg/s about chip y = -10 deg/s about body y.
    const double ten_dps = 0.17453292519943295;
    EXPECT_NEAR(static_cast<double>(fusion.gyro_matrix(0)(0, 0)) * 164, ten_dps, tol<S>());
    EXPECT_NEAR(static_cast<double>(fusion.gyro_matrix(4)(1, 1)) * 164, -ten_dps, tol<S>());
    EXPECT_NEAR(static_cast<double>(fusion.gyro_matrix(4)(2, 2)) * 164, -ten_dps, tol<S>());
    // Whole array turning at +10 deg/s about body z: top chips read +164, bottom chips -164.
    RawArrayFrame f = all_alive();
    for (int i = 0; i < 4; ++i) set3(f.gyro_lsb[i], 0, 0, 164);
    for (int i = 4; i < 8; ++i) set3(f.gyro_lsb[i], 0, 0, -164);
    ImuSample<S> out;
    ASSERT_TRUE(fusion.fuse(f, out));
    EXPECT_NEAR(static_cast<double>(out.gyro.z()), ten_dps, tol<S>());
    EXPECT_NEAR(static_cast<double>(out.gyro.x()), 0.0, tol<S>());
}

TYPED_TEST(ArrayFusionTest, MagnetometerAsaAndAxisConvention) {
    using S = TypeParam;
    ArrayFusionConfig<S> cfg = board_4top_4bottom<S>();
    // ASA 128 -> x1, 192 -> x1.25, 64 -> x0.75.
    for (int i = 0; i < kArrayImuCount; ++i) {
        cfg.asa[i][0] = 128;
        cfg.asa[i][1] = 192;
        cfg.asa[i][2] = 64;
    }
    ArrayFusion<S> fusion(cfg);
    RawArrayFrame f = all_alive();
    for (int i = 0; i < kArrayImuCount; ++i) set3(f.accel_lsb[i], 0, 0, i < 4 ? -2048 : 2048);  // alive, not all-zero
    // AK counts [100, 200, 300] -> AK uT [15, 37.5, 33.75] -> MPU axes [37.5, 15, -33.75].
    set3(f.mag_lsb[0], 100, 200, 300);
    f.mag_status[0] = kMagFresh;
    ImuSample<S> out;
    ASSERT_TRUE(fusion.fuse(f, out));
    ASSERT_TRUE(out.mag_valid);
    EXPECT_EQ(fusion.usage().mag_mask, 0x01);
    EXPECT_NEAR(static_cast<double>(out.mag.x()), 37.5, 10 * tol<S>());
    EXPECT_NEAR(static_cast<double>(out.mag.y()), 15.0, 10 * tol<S>());
    EXPECT_NEAR(static_cast<double>(out.mag.z()), -33.75, 10 * tol<S>());
    // The same counts on a bottom chip: body = [37.5, -15, 33.75]; averaged with IMU 0.
    set3(f.mag_lsb[5], 100, 200, 300);
    f.mag_status[5] = kMagFresh;
    ASSERT_TRUE(fusion.fuse(f, out));
    EXPECT_NEAR(static_cast<double>(out.mag.x()), 37.5, 10 * tol<S>());
    EXPECT_NEAR(static_cast<double>(out.mag.y()), 0.0, 10 * tol<S>());
    EXPECT_NEAR(static_cast<double>(out.mag.z()), 0.0, 10 * tol<S>());
}

TYPED_TEST(ArrayFusionTest, StaleOverflowedDeadAndSaturatedAreExcluded) {
    using S = TypeParam;
    ArrayFusion<S> fusion(board_4top_4bottom<S>());
    RawArrayFrame f = all_alive();
    for (int i = 0; i < 4; ++i) set3(f.accel_lsb[i], 0, 0, -2048);
    for (int i = 4; i < 8; ++i) set3(f.accel_lsb[i], 0, 0, 2048);
    set3(f.accel_lsb[1], 32767, 0, -2048);  // saturated x: IMU 1's accel dropped
    f.imu_status[2] = 0;                     // dead
    set3(f.accel_lsb[2], 999, 999, 999);
    set3(f.gyro_lsb[3], -32768, 0, 0);       // saturated gyro: IMU 3's gyro dropped
    set3(f.mag_lsb[6], 10, 10, 10);
    f.mag_status[6] = kMagFresh | kMagOverflow;
    set3(f.mag_lsb[7], 10, 10, 10);
    f.mag_status[7] = 0;                     // not fresh
    ImuSample<S> out;
    ASSERT_TRUE(fusion.fuse(f, out));
    EXPECT_EQ(fusion.usage().accel_mask, 0xF9);  // all but 1, 2
    EXPECT_EQ(fusion.usage().gyro_mask, 0xF3);   // all but 2, 3
    EXPECT_EQ(fusion.usage().mag_mask, 0x00);
    EXPECT_FALSE(out.mag_valid);
    EXPECT_NEAR(static_cast<double>(out.accel.z()), -9.80665, 10 * tol<S>());
    EXPECT_NEAR(static_cast<double>(out.accel.x()), 0.0, tol<S>());
    EXPECT_EQ(fusion.counters().imu_dead[2], 1u);
    EXPECT_EQ(fusion.counters().accel_saturated[1], 1u);
    EXPECT_EQ(fusion.counters().gyro_saturated[3], 1u);
    EXPECT_EQ(fusion.counters().mag_overflow[6], 1u);
}

TYPED_TEST(ArrayFusionTest, NoLiveImuGivesNoSample) {
    using S = TypeParam;
    ArrayFusion<S> fusion(board_4top_4bottom<S>());
    RawArrayFrame f;  // every imu_status 0
    ImuSample<S> out;
    out.t_us = 77;
    EXPECT_FALSE(fusion.fuse(f, out));
    EXPECT_EQ(out.t_us, 77);
    EXPECT_EQ(fusion.counters().frames_without_imu, 1u);
}

}  // namespace
