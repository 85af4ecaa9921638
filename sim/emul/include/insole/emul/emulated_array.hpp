// The heel board's sensor front end on the host: eight register-level emulators on one emulated
// SPI bus, read by the unchanged hal/mpu9250 driver (eight Mpu9250 over hal::SpiDevice and one
// ImuArray) at 400 Hz. Used by `insole sim --through-emulator`: the simulator's per-IMU counts
// are held as the chips' physical inputs, so the driver decodes the same accel/gyro counts and the
// AK8963 samples at its own 100 Hz phase behind the MPU9250's I2C master.
//
// Plain types only in this header (the driver and emulator objects live behind a pointer, built
// without RTTI like the firmware).
#pragma once

#include "hal/mpu9250/imu_array.hpp"
#include "hal/mpu9250/mpu9250.hpp"

#include <array>
#include <cstdint>
#include <memory>

namespace insole::emul {

// What the simulator computed for one frame, in each chip's own axes (accel/gyro: MPU axes at the
// driver's +-16 g / +-2000 deg/s; mag: AK8963 axes, 16-bit counts before ASA, the last sample).
struct ArrayCounts {
    std::int16_t accel[hal::mpu9250::kArraySize][3] = {};
    std::int16_t gyro[hal::mpu9250::kArraySize][3] = {};
    std::int16_t mag[hal::mpu9250::kArraySize][3] = {};
};

// Per IMU, cumulative since construction (the driver's own counters plus the bus cost).
struct ImuBusHealth {
    hal::mpu9250::Counters driver{};
    hal::mpu9250::State state = hal::mpu9250::State::Uninitialized;
    std::uint32_t transfers = 0;                // bus transfers the driver made
    std::uint32_t injected_errors = 0;          // transfers failed or garbled by an injected SPI burst
    std::uint32_t max_transfers_per_frame = 0;  // most transfers in one frame (bounded poll)
};

class EmulatedArray {
public:
    // asa: each AK8963's fuse ROM (ASAX, ASAY, ASAZ); oscillator_errors: give the eight chips the
    // test rig's independent MPU (+-0.2 %) and AK8963 (+-1 %) clock errors.
    EmulatedArray(const std::array<std::array<std::uint8_t, 3>, hal::mpu9250::kArraySize>& asa,
                  bool oscillator_errors = true);
    ~EmulatedArray();
    EmulatedArray(const EmulatedArray&) = delete;
    EmulatedArray& operator=(const EmulatedArray&) = delete;

    // Runs the drivers' init sequence (reset, WHO_AM_I, config table, AK8963 WIA/ASA/mode, slave
    // 0) at 400 Hz on the held `first` counts until all eight run. Frames it took, -1 when not all
    // eight ran within max_frames.
    int start(const ArrayCounts& first, int max_frames = 2000);

    // One 400 Hz frame: the counts become the chips' inputs, the clock advances 2.5 ms, the
    // driver polls every IMU once. Returns the number of IMUs with a fresh sample.
    std::size_t frame(const ArrayCounts& in, hal::mpu9250::ImuFrame& out);

    // Fault injection in the transport. SPI errors: every transfer to chip `imu` fails (the bus
    // reports an error) while on. I2C: the AK8963 behind chip `imu`'s I2C master NACKs (slave 0 and 4).
    void set_spi_errors(std::size_t imu, bool on);
    // SPI garbage: every read of chip `imu` returns pseudo-random bytes, the bus reports success.
    void set_spi_garbage(std::size_t imu, bool on);
    void set_ak_nack(std::size_t imu, bool on);

    ImuBusHealth health(std::size_t imu) const;
    std::uint64_t now_us() const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
    std::array<bool, hal::mpu9250::kArraySize> garbage_on_{};
};

}  // namespace insole::emul
