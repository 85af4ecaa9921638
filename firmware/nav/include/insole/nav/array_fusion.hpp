// IMU array fusion v1 (ALGORITHMS.md section 6): eight MPU9250 + AK8963 raw frames -> one fused
// ImuSample in the body frame. Pure: no heap, no exceptions, no I/O; templated on the scalar.
//
// Per IMU i: counts -> SI with the full-scale range, the AK8963 ASA adjustment and its axis
// convention (AK x = MPU y, AK y = MPU x, AK z = -MPU z), then the mounting rotation C_bs (sensor
// -> body). All of it is one constant 3x3 matrix per IMU and sensor, precomputed at construction.
// v1 fuses by plain averaging over the IMUs that are alive and not saturated on that sensor;
// a fresh, non-overflowed magnetometer sample is needed for the mag average.
#pragma once

#include "insole/nav/types.hpp"

#include <cstdint>

namespace insole::nav {

inline constexpr int kArrayImuCount = 8;

// Bits of RawArrayFrame::mag_status / imu_status (same meaning as insole.raw_frame_t).
inline constexpr std::uint8_t kMagFresh = 0x01;     // ST1.DRDY: a new sample in this frame
inline constexpr std::uint8_t kMagOverflow = 0x02;  // ST2.HOFL: magnetic sensor overflow
inline constexpr std::uint8_t kImuAlive = 0x01;     // the IMU answered in this frame

// Raw frame in the chips' own axes and counts (the nav core's copy of insole.raw_frame_t).
struct RawArrayFrame {
    std::int64_t t_us = 0;
    std::int64_t frame = 0;
    std::int16_t accel_lsb[kArrayImuCount][3] = {};
    std::int16_t gyro_lsb[kArrayImuCount][3] = {};
    std::int16_t mag_lsb[kArrayImuCount][3] = {};  // AK8963 axes, before ASA
    std::uint8_t mag_status[kArrayImuCount] = {};
    std::uint8_t imu_status[kArrayImuCount] = {};
};

// Converts the counts and rotations of the array; values are the datasheet's.
template <typename S> struct ArrayFusionConfig {
    S accel_lsb_per_g = S(2048);        // +-16 g
    S gyro_lsb_per_dps = S(16.4);       // +-2000 deg/s
    S mag_ut_per_lsb = S(0.15);         // AK8963, 16-bit output
    S standard_gravity_m_s2 = S(9.80665);
    Mat3<S> mounting_bs[kArrayImuCount];  // sensor (MPU) axes -> body axes, per IMU
    std::uint8_t asa[kArrayImuCount][3] = {};  // AK8963 fuse-ROM sensitivity adjustment, AK axes

    ArrayFusionConfig() {
        for (int i = 0; i < kArrayImuCount; ++i) {
            mounting_bs[i] = Mat3<S>::Identity();
            for (int a = 0; a < 3; ++a) asa[i][a] = 128;  // adjustment factor 1
        }
    }
};

// Sensor axes of a chip mounted upside down on the bottom side: 180 degrees about body x.
template <typename S> inline Mat3<S> upside_down_about_x() {
    return Vec3<S>(S(1), S(-1), S(-1)).asDiagonal();
}

// The AK8963 -> MPU9250 axis permutation (x and y swapped, z negated). It is its own inverse.
template <typename S> inline Mat3<S> ak8963_to_mpu() {
    Mat3<S> m;
    m << S(0), S(1), S(0),
         S(1), S(0), S(0),
         S(0), S(0), S(-1);
    return m;
}

// What the last fuse() used: bit i set = IMU i contributed.
struct FusionUsage {
    std::uint8_t accel_mask = 0;
    std::uint8_t gyro_mask = 0;
    std::uint8_t mag_mask = 0;
};

struct FusionCounters {
    std::uint32_t frames = 0;
    std::uint32_t frames_without_imu = 0;   // no usable accel or gyro: no sample produced
    std::uint32_t imu_dead[kArrayImuCount] = {};
    std::uint32_t accel_saturated[kArrayImuCount] = {};
    std::uint32_t gyro_saturated[kArrayImuCount] = {};
    std::uint32_t mag_overflow[kArrayImuCount] = {};
};

template <typename S> class ArrayFusion {
public:
    explicit ArrayFusion(const ArrayFusionConfig<S>& cfg) {
        const S deg = S(3.14159265358979323846) / S(180);
        const Mat3<S> ak = ak8963_to_mpu<S>();
        for (int i = 0; i < kArrayImuCount; ++i) {
            accel_[i] = cfg.mounting_bs[i] * (cfg.standard_gravity_m_s2 / cfg.accel_lsb_per_g);
            gyro_[i] = cfg.mounting_bs[i] * (deg / cfg.gyro_lsb_per_dps);
            Vec3<S> adj;
            for (int a = 0; a < 3; ++a)
                adj[a] = (static_cast<S>(cfg.asa[i][a]) - S(128)) / S(256) + S(1);
            mag_[i] = cfg.mounting_bs[i] * ak * (adj * cfg.mag_ut_per_lsb).asDiagonal();
        }
    }

    // Fuses one frame. Returns false (and produces nothing) when no IMU has a usable accelerometer
    // and gyroscope; mag_valid is set when at least one fresh, non-overflowed mag sample arrived.
    bool fuse(const RawArrayFrame& in, ImuSample<S>& out) {
        ++counters_.frames;
        usage_ = FusionUsage{};
        Vec3<S> f = Vec3<S>::Zero(), w = Vec3<S>::Zero(), m = Vec3<S>::Zero();
        int nf = 0, nw = 0, nm = 0;
        for (int i = 0; i < kArrayImuCount; ++i) {
            if ((in.imu_status[i] & kImuAlive) == 0) {
                ++counters_.imu_dead[i];
                continue;
            }
            const auto bit = static_cast<std::uint8_t>(1u << i);
            if (saturated(in.accel_lsb[i])) {
                ++counters_.accel_saturated[i];
            } else {
                f += accel_[i] * counts(in.accel_lsb[i]);
                usage_.accel_mask = static_cast<std::uint8_t>(usage_.accel_mask | bit);
                ++nf;
            }
            if (saturated(in.gyro_lsb[i])) {
                ++counters_.gyro_saturated[i];
            } else {
                w += gyro_[i] * counts(in.gyro_lsb[i]);
                usage_.gyro_mask = static_cast<std::uint8_t>(usage_.gyro_mask | bit);
                ++nw;
            }
            if ((in.mag_status[i] & kMagFresh) == 0) continue;
            if ((in.mag_status[i] & kMagOverflow) != 0) {
                ++counters_.mag_overflow[i];
                continue;
            }
            m += mag_[i] * counts(in.mag_lsb[i]);
            usage_.mag_mask = static_cast<std::uint8_t>(usage_.mag_mask | bit);
            ++nm;
        }
        if (nf == 0 || nw == 0) {
            ++counters_.frames_without_imu;
            return false;
        }
        out.t_us = in.t_us;
        out.accel = f / static_cast<S>(nf);
        out.gyro = w / static_cast<S>(nw);
        out.mag_valid = nm > 0;
        out.mag = nm > 0 ? Vec3<S>(m / static_cast<S>(nm)) : Vec3<S>::Zero();
        return true;
    }

    const FusionUsage& usage() const { return usage_; }
    const FusionCounters& counters() const { return counters_; }

    // The per-IMU conversion matrices (counts -> SI in body axes), for tests and diagnostics.
    const Mat3<S>& accel_matrix(int i) const { return accel_[i]; }
    const Mat3<S>& gyro_matrix(int i) const { return gyro_[i]; }
    const Mat3<S>& mag_matrix(int i) const { return mag_[i]; }

private:
    // A register at either end of the int16 range: the axis clipped, the reading is unusable.
    static bool saturated(const std::int16_t (&v)[3]) {
        for (int a = 0; a < 3; ++a)
            if (v[a] == INT16_MAX || v[a] == INT16_MIN) return true;
        return false;
    }
    static Vec3<S> counts(const std::int16_t (&v)[3]) {
        return Vec3<S>(static_cast<S>(v[0]), static_cast<S>(v[1]), static_cast<S>(v[2]));
    }

    Mat3<S> accel_[kArrayImuCount];
    Mat3<S> gyro_[kArrayImuCount];
    Mat3<S> mag_[kArrayImuCount];
    FusionUsage usage_{};
    FusionCounters counters_{};
};

}  // namespace insole::nav
