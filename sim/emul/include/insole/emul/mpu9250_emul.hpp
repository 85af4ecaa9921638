// Register-level MPU9250 + AK8963 emulator (after Zephyr's *_emul.c): the unchanged driver talks
// to it through hal::RegisterTransport with SPI semantics (read bit 0x80, auto-increment).
// Time comes from a hal::Clock: every transfer first runs the chip up to clock.now_us() —
// sample instants (accel/gyro/temp update, I2C master slave 4 and slave 0), AK8963 measurements.
//
// Inputs are physical, in each chip's own axes: specific force [m/s^2] and rate [rad/s] in MPU
// axes, field [uT] in AK8963 axes, converted with the configured full-scale range and saturated
// at the int16 (accel/gyro) or +-32760 (AK8963 16-bit) limits.
#pragma once

#include "hal/clock.hpp"
#include "hal/register_transport.hpp"
#include "hal/spi.hpp"

#include <array>
#include <cstdint>
#include <functional>

namespace insole::emul {

struct Vec3 {
    double x = 0, y = 0, z = 0;
};
using VecSource = std::function<Vec3(std::uint64_t t_us)>;

// A clock the test moves by hand; delay_us advances it.
class ManualClock final : public hal::Clock {
public:
    std::uint64_t now_us() const override { return now_; }
    void delay_us(std::uint32_t us) override { now_ += us; }
    void advance_us(std::uint64_t us) { now_ += us; }
    void set_us(std::uint64_t t) { now_ = t; }

private:
    std::uint64_t now_ = 0;
};

struct EmulStats {
    std::uint32_t transfers = 0;        // every transfer() call
    std::uint32_t failed_transfers = 0; // injected transfer errors
    std::uint32_t garbage_transfers = 0; // reads answered with injected garbage
    std::uint64_t bytes = 0;            // send + recv bytes on the bus (address byte included)
    std::uint32_t resets = 0;           // H_RESET writes
    std::uint32_t samples = 0;          // sample instants run
    std::uint32_t slv0_reads = 0;
    std::uint32_t slv4_transactions = 0;
    std::uint32_t ak_measurements = 0;
    std::uint32_t ak_illegal_mode_changes = 0;  // mode -> mode without power-down in between
    std::uint32_t reverts = 0;                  // auto-revert upsets applied
};

class Mpu9250Emul final : public hal::RegisterTransport {
public:
    explicit Mpu9250Emul(const hal::Clock& clock);

    bool transfer(const std::uint8_t* send, std::size_t send_len, std::uint8_t* recv,
                  std::size_t recv_len) override;

    // Physical inputs: a constant or a function of time (evaluated at each sample instant).
    void set_specific_force(Vec3 f_m_s2);
    void set_specific_force(VecSource f);
    void set_rate(Vec3 w_rad_s);
    void set_rate(VecSource w);
    void set_field(Vec3 b_ut);
    void set_field(VecSource b);
    void set_temperature(double deg_c) { temp_c_ = deg_c; }
    void set_asa(std::uint8_t x, std::uint8_t y, std::uint8_t z) { asa_ = {x, y, z}; }
    // Oscillator errors (e.g. 0.002 = 0.2 % slow): the MPU9250 sample clock and the AK8963's own
    // clock run independently of each other and of the host, so their phases drift.
    void set_clock_errors(double mpu, double ak) {
        mpu_scale_ = 1.0 + mpu;
        ak_scale_ = 1.0 + ak;
    }

    // Fault injection.
    void set_who_am_i(std::uint8_t id) { who_am_i_ = id; }
    void set_ak_wia(std::uint8_t id) { ak_wia_ = id; }
    void fail_transfers(std::uint32_t n) { fail_count_ = n; }  // the next n transfers fail
    // MISO corrupted: every read returns pseudo-random bytes (seeded, deterministic) and the bus
    // reports success; writes still reach the chip.
    void set_garbage_reads(bool on, std::uint32_t seed = 0x9E3779B9u) {
        garbage_ = on;
        garbage_state_ = seed | 1u;
    }
    void set_dead(bool dead) { dead_ = dead; }      // no response: reads all 0xFF, writes lost
    void set_stuck(bool stuck) { stuck_ = stuck; }  // accel/gyro/temp and mag outputs frozen
    void set_ak_nack(bool nack) { ak_nack_ = nack; }
    void set_i2c_master_stalled(bool s) { master_stalled_ = s; }  // slave bus hung: no transactions
    void corrupt_register(std::uint8_t reg, std::uint8_t value);        // one-shot upset
    void set_write_ignored(std::uint8_t reg, bool ignored);  // a repair of reg never sticks
    // reg resets itself to value every period_us (0: off), as a register upset by EMI would.
    void set_auto_revert(std::uint8_t reg, std::uint8_t value, std::uint32_t period_us);

    // Introspection.
    std::uint8_t reg(std::uint8_t r) const { return regs_[r & 0x7F]; }
    std::uint8_t ak_reg(std::uint8_t r) const { return ak_[r % ak_.size()]; }
    std::uint8_t ak_mode() const { return ak_mode_; }
    const EmulStats& stats() const { return stats_; }
    void clear_stats() { stats_ = EmulStats{}; }
    std::uint32_t sample_period_us() const;
    std::uint32_t reset_time_us = 1'000;  // registers unreadable (0x00) after H_RESET

private:
    void sync();
    double scaled_sample_period_us() const;
    void power_on_reset();
    void ak_reset();
    void run_sample(std::uint64_t t);
    void run_i2c_master();
    void ak_measure(std::uint64_t t);
    void schedule_mag(double from);
    std::uint8_t read_reg(std::uint8_t r);
    void write_reg(std::uint8_t r, std::uint8_t v);
    std::uint8_t ak_read(std::uint8_t r);
    void ak_write(std::uint8_t r, std::uint8_t v);

    const hal::Clock& clock_;
    std::array<std::uint8_t, 128> regs_{};
    std::array<bool, 128> write_ignored_{};
    std::array<std::uint8_t, 0x13> ak_{};
    std::uint8_t ak_mode_ = 0;
    bool ak_protected_ = false;        // data read started, ST2 not yet read
    bool ak_pending_valid_ = false;    // a measurement finished while protected
    std::array<std::uint8_t, 8> ak_pending_{};  // ST1..ST2 image of that measurement
    std::array<std::uint8_t, 3> asa_{0xB0, 0xB4, 0xA8};

    VecSource force_, rate_, field_;
    double temp_c_ = 25.0;

    std::uint8_t who_am_i_ = 0x71;
    std::uint8_t ak_wia_ = 0x48;
    std::uint32_t fail_count_ = 0;
    bool garbage_ = false;
    std::uint32_t garbage_state_ = 1;  // xorshift32
    bool dead_ = false, stuck_ = false, ak_nack_ = false, master_stalled_ = false;

    std::uint64_t now_ = 0;
    double next_sample_us_ = 0;
    double next_mag_us_ = 0;  // 0: none scheduled
    double mpu_scale_ = 1.0, ak_scale_ = 1.0;
    std::uint64_t reset_until_us_ = 0;
    std::uint32_t sample_count_ = 0;
    std::uint8_t revert_reg_ = 0, revert_value_ = 0;
    std::uint32_t revert_period_us_ = 0;
    std::uint64_t next_revert_us_ = 0;
    EmulStats stats_{};
};

// Eight (or any number of) emulated chips on one SPI bus, selected by chip-select index.
class EmulSpiBus final : public hal::SpiBus {
public:
    static constexpr std::size_t kMaxChips = 8;
    void attach(std::uint8_t cs, Mpu9250Emul& chip) { chips_[cs] = &chip; }
    bool transfer(std::uint8_t cs, std::uint32_t clock_hz, const std::uint8_t* send, std::size_t send_len,
                  std::uint8_t* recv, std::size_t recv_len) override;
    std::uint32_t last_clock_hz(std::uint8_t cs) const { return last_hz_[cs]; }
    // Transfers at > 1 MHz that touched registers outside the sensor/interrupt block (0x3A..0x60).
    std::uint32_t fast_config_accesses() const { return fast_config_; }

private:
    std::array<Mpu9250Emul*, kMaxChips> chips_{};
    std::array<std::uint32_t, kMaxChips> last_hz_{};
    std::uint32_t fast_config_ = 0;
};

}  // namespace insole::emul
