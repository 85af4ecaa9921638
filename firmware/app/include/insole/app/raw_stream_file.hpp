// Input file of the QEMU streaming image (main_qemu_stream.cpp): raw 8-IMU frames plus the
// fusion constants the board would hold in flash, so the image can both stream the raw frames
// and run the board's own navigator on them (pose records).
//   32-byte FileHeader (replay_record.hpp), magic "INSRAW01", record_size = kRawPayload (185)
//   328-byte fusion block: accel LSB/g, gyro LSB/(deg/s), mag uT/LSB, g (float32), then per IMU
//     the 3x3 sensor->body mounting (row-major float32), then per IMU the 3 AK8963 ASA bytes
//   record_count raw records, each the serial link's Raw payload (serial_link.hpp, 185 bytes)
// Written by `insole_link_tool board-file` from a canonical recording.
#pragma once

#include "insole/app/replay_record.hpp"
#include "insole/nav/array_fusion.hpp"
#include "insole/protocol/serial_link.hpp"

namespace insole::app {

inline constexpr char kRawMagic[8] = {'I', 'N', 'S', 'R', 'A', 'W', '0', '1'};
inline constexpr std::size_t kFusionBlockSize = 16 + nav::kArrayImuCount * 9 * 4 + nav::kArrayImuCount * 3;

inline void encode_fusion(const nav::ArrayFusionConfig<float>& c, std::uint8_t* out) {
    wire::put_f32(out, c.accel_lsb_per_g);
    wire::put_f32(out + 4, c.gyro_lsb_per_dps);
    wire::put_f32(out + 8, c.mag_ut_per_lsb);
    wire::put_f32(out + 12, c.standard_gravity_m_s2);
    std::uint8_t* p = out + 16;
    for (int i = 0; i < nav::kArrayImuCount; ++i)
        for (int r = 0; r < 3; ++r)
            for (int k = 0; k < 3; ++k, p += 4) wire::put_f32(p, c.mounting_bs[i](r, k));
    for (int i = 0; i < nav::kArrayImuCount; ++i)
        for (int a = 0; a < 3; ++a) *p++ = c.asa[i][a];
}

inline void decode_fusion(const std::uint8_t* in, nav::ArrayFusionConfig<float>& c) {
    c.accel_lsb_per_g = wire::get_f32(in);
    c.gyro_lsb_per_dps = wire::get_f32(in + 4);
    c.mag_ut_per_lsb = wire::get_f32(in + 8);
    c.standard_gravity_m_s2 = wire::get_f32(in + 12);
    const std::uint8_t* p = in + 16;
    for (int i = 0; i < nav::kArrayImuCount; ++i)
        for (int r = 0; r < 3; ++r)
            for (int k = 0; k < 3; ++k, p += 4) c.mounting_bs[i](r, k) = wire::get_f32(p);
    for (int i = 0; i < nav::kArrayImuCount; ++i)
        for (int a = 0; a < 3; ++a) c.asa[i][a] = *p++;
}

// Serial-link raw record <-> the nav core's raw frame. t_us and frame of the record are the
// low 32 bits; the receiver unwraps them.
inline nav::RawArrayFrame to_nav_frame(const protocol::link::RawRecord& r, std::int64_t t_us, std::int64_t frame) {
    nav::RawArrayFrame f;
    f.t_us = t_us;
    f.frame = frame;
    for (int i = 0; i < nav::kArrayImuCount; ++i) {
        const protocol::link::RawImu& m = r.imu[i];
        for (int a = 0; a < 3; ++a) {
            f.accel_lsb[i][a] = m.accel[a];
            f.gyro_lsb[i][a] = m.gyro[a];
            f.mag_lsb[i][a] = m.mag[a];
        }
        f.mag_status[i] = static_cast<std::uint8_t>(((m.st1 & protocol::link::kSt1Drdy) ? nav::kMagFresh : 0) |
                                                    ((m.st2 & protocol::link::kSt2Hofl) ? nav::kMagOverflow : 0));
        f.imu_status[i] = (r.alive >> i) & 1u ? nav::kImuAlive : 0;
    }
    return f;
}

inline protocol::link::RawRecord to_link_record(const nav::RawArrayFrame& f) {
    protocol::link::RawRecord r;
    r.t_us = static_cast<std::uint32_t>(f.t_us);
    r.frame = static_cast<std::uint32_t>(f.frame);
    for (int i = 0; i < nav::kArrayImuCount; ++i) {
        protocol::link::RawImu& m = r.imu[i];
        for (int a = 0; a < 3; ++a) {
            m.accel[a] = f.accel_lsb[i][a];
            m.gyro[a] = f.gyro_lsb[i][a];
            m.mag[a] = f.mag_lsb[i][a];
        }
        m.st1 = (f.mag_status[i] & nav::kMagFresh) ? protocol::link::kSt1Drdy : 0;
        m.st2 = (f.mag_status[i] & nav::kMagOverflow) ? protocol::link::kSt2Hofl : 0;
        if (f.imu_status[i] & nav::kImuAlive) r.alive = static_cast<std::uint8_t>(r.alive | (1u << i));
    }
    return r;
}

}  // namespace insole::app
