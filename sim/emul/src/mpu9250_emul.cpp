#include "insole/emul/mpu9250_emul.hpp"

#include "hal/mpu9250/ak8963_regs.hpp"
#include "hal/mpu9250/decode.hpp"
#include "hal/mpu9250/mpu9250_regs.hpp"

#include <algorithm>
#include <cmath>

namespace insole::emul {

namespace mr = hal::mpu9250::reg;
namespace mb = hal::mpu9250::bits;
namespace ar = hal::ak8963::reg;
namespace ab = hal::ak8963::bits;

namespace {

std::int16_t saturate16(double v, double lim_lo = -32768.0, double lim_hi = 32767.0) {
    const double r = std::nearbyint(v);
    return static_cast<std::int16_t>(std::clamp(r, lim_lo, lim_hi));
}

void put_be(std::uint8_t* p, std::int16_t v) {
    const auto u = static_cast<std::uint16_t>(v);
    p[0] = static_cast<std::uint8_t>(u >> 8);
    p[1] = static_cast<std::uint8_t>(u & 0xFF);
}

void put_le(std::uint8_t* p, std::int16_t v) {
    const auto u = static_cast<std::uint16_t>(v);
    p[0] = static_cast<std::uint8_t>(u & 0xFF);
    p[1] = static_cast<std::uint8_t>(u >> 8);
}

VecSource constant(Vec3 v) {
    return [v](std::uint64_t) { return v; };
}

// Registers the host cannot write.
bool read_only(std::uint8_t r) {
    return (r >= mr::I2C_SLV4_DI && r <= mr::I2C_MST_STATUS) || (r >= mr::INT_STATUS && r <= mr::EXT_SENS_DATA_23) ||
           r == 0x72 || r == 0x73 || r == mr::WHO_AM_I;
}

}  // namespace

Mpu9250Emul::Mpu9250Emul(const hal::Clock& clock)
    : hal::RegisterTransport(hal::mpu9250::kSpiReadFlag), clock_(clock), force_(constant({0, 0, 9.80665})),
      rate_(constant({})), field_(constant({20, 0, -40})) {
    now_ = clock_.now_us();
    power_on_reset();
    reset_until_us_ = 0;
    stats_.resets = 0;
    ak_reset();
}

void Mpu9250Emul::set_specific_force(Vec3 f) { force_ = constant(f); }
void Mpu9250Emul::set_specific_force(VecSource f) { force_ = std::move(f); }
void Mpu9250Emul::set_rate(Vec3 w) { rate_ = constant(w); }
void Mpu9250Emul::set_rate(VecSource w) { rate_ = std::move(w); }
void Mpu9250Emul::set_field(Vec3 b) { field_ = constant(b); }
void Mpu9250Emul::set_field(VecSource b) { field_ = std::move(b); }

void Mpu9250Emul::corrupt_register(std::uint8_t r, std::uint8_t value) {
    sync();
    regs_[r & 0x7F] = value;
}

void Mpu9250Emul::set_auto_revert(std::uint8_t r, std::uint8_t value, std::uint32_t period_us) {
    sync();
    revert_reg_ = r & 0x7F;
    revert_value_ = value;
    revert_period_us_ = period_us;
    next_revert_us_ = now_ + period_us;
}

void Mpu9250Emul::set_write_ignored(std::uint8_t r, bool ignored) { write_ignored_[r & 0x7F] = ignored; }

void Mpu9250Emul::power_on_reset() {
    regs_.fill(0);
    regs_[mr::PWR_MGMT_1] = mb::CLKSEL_AUTO_PLL;
    regs_[mr::WHO_AM_I] = hal::mpu9250::kWhoAmI;
    ++stats_.resets;
    reset_until_us_ = now_ + reset_time_us;
    next_sample_us_ = static_cast<double>(now_) + scaled_sample_period_us();
    sample_count_ = 0;
}

void Mpu9250Emul::ak_reset() {
    ak_.fill(0);
    ak_mode_ = hal::ak8963::mode::POWER_DOWN;
    ak_protected_ = false;
    ak_pending_valid_ = false;
    next_mag_us_ = 0;
}

std::uint32_t Mpu9250Emul::sample_period_us() const {
    const std::uint8_t dlpf = regs_[mr::CONFIG] & mb::CONFIG_DLPF_CFG_MASK;
    const bool fchoice_ok = (regs_[mr::GYRO_CONFIG] & mb::GYRO_FCHOICE_B_MASK) == 0;
    if (fchoice_ok && dlpf > 0 && dlpf < 7) return hal::mpu9250::sample_period_us(regs_[mr::SMPLRT_DIV]);
    return 125;  // 8 kHz: the divider does not apply
}

void Mpu9250Emul::schedule_mag(double from) {
    double period = 0;
    switch (ak_mode_) {
    case hal::ak8963::mode::CONTINUOUS_2: period = hal::ak8963::kContinuous2PeriodUs; break;
    case hal::ak8963::mode::CONTINUOUS_1: period = hal::ak8963::kContinuous1PeriodUs; break;
    case hal::ak8963::mode::SINGLE: period = 7'200; break;  // max measurement time
    default: break;
    }
    next_mag_us_ = period == 0 ? 0 : from + period * ak_scale_;
}

double Mpu9250Emul::scaled_sample_period_us() const { return sample_period_us() * mpu_scale_; }

void Mpu9250Emul::sync() {
    const std::uint64_t target_us = clock_.now_us();
    if (target_us <= now_) return;
    const double target = static_cast<double>(target_us);
    // A long idle gap: skip the sample instants nobody could observe.
    const double period = scaled_sample_period_us();
    if (target > next_sample_us_ + 1000 * period) next_sample_us_ += (std::floor((target - next_sample_us_) / period) - 4) * period;
    if (next_mag_us_ != 0 && target > next_mag_us_ + 100'000) {
        const double p = (ak_mode_ == hal::ak8963::mode::CONTINUOUS_1 ? hal::ak8963::kContinuous1PeriodUs
                                                                      : hal::ak8963::kContinuous2PeriodUs) * ak_scale_;
        next_mag_us_ += (std::floor((target - next_mag_us_) / p) - 2) * p;
    }
    for (;;) {
        const bool mag_due = next_mag_us_ != 0 && next_mag_us_ <= target;
        const bool sample_due = next_sample_us_ <= target;
        if (!mag_due && !sample_due) break;
        if (mag_due && (!sample_due || next_mag_us_ <= next_sample_us_)) {
            now_ = static_cast<std::uint64_t>(next_mag_us_);
            const double t = next_mag_us_;
            ak_measure(now_);
            if (ak_mode_ == hal::ak8963::mode::SINGLE) {
                ak_mode_ = hal::ak8963::mode::POWER_DOWN;
                next_mag_us_ = 0;
            } else {
                schedule_mag(t);
            }
        } else {
            now_ = static_cast<std::uint64_t>(next_sample_us_);
            run_sample(now_);
            next_sample_us_ += scaled_sample_period_us();
        }
    }
    now_ = target_us;
}

void Mpu9250Emul::run_sample(std::uint64_t t) {
    ++stats_.samples;
    ++sample_count_;
    if (revert_period_us_ != 0 && t >= next_revert_us_) {
        regs_[revert_reg_] = revert_value_;
        ++stats_.reverts;
        next_revert_us_ += revert_period_us_;
    }
    if (now_ < reset_until_us_ || (regs_[mr::PWR_MGMT_1] & mb::SLEEP)) return;
    if (!stuck_) {
        const std::uint8_t afs = (regs_[mr::ACCEL_CONFIG] >> mb::ACCEL_FS_SEL_SHIFT) & 3;
        const std::uint8_t gfs = (regs_[mr::GYRO_CONFIG] >> mb::GYRO_FS_SEL_SHIFT) & 3;
        const double a_scale = hal::mpu9250::accel_lsb_per_g(afs) / hal::mpu9250::kStandardGravity;
        const double g_scale = hal::mpu9250::gyro_lsb_per_dps(gfs) * 180.0 / hal::mpu9250::kPi;
        const Vec3 f = force_(t);
        const Vec3 w = rate_(t);
        const double fa[3] = {f.x, f.y, f.z};
        const double wa[3] = {w.x, w.y, w.z};
        for (std::size_t i = 0; i < 3; ++i) {
            put_be(&regs_[mr::ACCEL_XOUT_H + 2 * i], saturate16(fa[i] * a_scale));
            put_be(&regs_[mr::GYRO_XOUT_H + 2 * i], saturate16(wa[i] * g_scale));
        }
        put_be(&regs_[mr::TEMP_OUT_H],
               saturate16((temp_c_ - hal::mpu9250::kTempOffsetDegC) * hal::mpu9250::kTempLsbPerDegC));
    }
    regs_[mr::INT_STATUS] |= mb::RAW_DATA_RDY_INT;
    if ((regs_[mr::USER_CTRL] & mb::I2C_MST_EN) && !master_stalled_) run_i2c_master();
}

void Mpu9250Emul::run_i2c_master() {
    const std::uint8_t dly = regs_[mr::I2C_SLV4_CTRL] & mb::I2C_MST_DLY_MASK;
    const std::uint8_t dctl = regs_[mr::I2C_MST_DELAY_CTRL];
    const bool delayed_turn = (sample_count_ % (1u + dly)) == 0;
    // Slave 0 (periodic read into EXT_SENS_DATA_00...).
    const std::uint8_t c0 = regs_[mr::I2C_SLV0_CTRL];
    if ((c0 & mb::I2C_SLV_EN) && (!(dctl & mb::I2C_SLV0_DLY_EN) || delayed_turn)) {
        const std::uint8_t a0 = regs_[mr::I2C_SLV0_ADDR];
        const std::uint8_t len = c0 & mb::I2C_SLV_LENG_MASK;
        if ((a0 & 0x7F) != hal::ak8963::kI2cAddress || ak_nack_) {
            regs_[mr::I2C_MST_STATUS] |= mb::I2C_SLV0_NACK;
        } else if (a0 & mb::I2C_SLV_RNW) {
            ++stats_.slv0_reads;
            for (std::uint8_t i = 0; i < len; ++i)
                regs_[mr::EXT_SENS_DATA_00 + i] = ak_read(static_cast<std::uint8_t>(regs_[mr::I2C_SLV0_REG] + i));
        } else {
            ak_write(regs_[mr::I2C_SLV0_REG], regs_[mr::I2C_SLV0_DO]);
        }
    }
    // Slave 4 (single transaction, EN self-clears).
    const std::uint8_t c4 = regs_[mr::I2C_SLV4_CTRL];
    if ((c4 & mb::I2C_SLV4_EN) && (!(dctl & mb::I2C_SLV4_DLY_EN) || delayed_turn)) {
        ++stats_.slv4_transactions;
        const std::uint8_t a4 = regs_[mr::I2C_SLV4_ADDR];
        if ((a4 & 0x7F) != hal::ak8963::kI2cAddress || ak_nack_) {
            regs_[mr::I2C_MST_STATUS] |= mb::I2C_SLV4_NACK | mb::I2C_SLV4_DONE;
        } else {
            if (a4 & mb::I2C_SLV_RNW) regs_[mr::I2C_SLV4_DI] = ak_read(regs_[mr::I2C_SLV4_REG]);
            else ak_write(regs_[mr::I2C_SLV4_REG], regs_[mr::I2C_SLV4_DO]);
            regs_[mr::I2C_MST_STATUS] |= mb::I2C_SLV4_DONE;
        }
        regs_[mr::I2C_SLV4_CTRL] = static_cast<std::uint8_t>(c4 & ~mb::I2C_SLV4_EN);
    }
}

void Mpu9250Emul::ak_measure(std::uint64_t t) {
    if (stuck_) return;
    ++stats_.ak_measurements;
    const bool b16 = (ak_[ar::CNTL1] & ab::CNTL1_BIT_16) != 0;
    const double ut_per_lsb = b16 ? hal::ak8963::kUtPerLsb16 : hal::ak8963::kUtPerLsb14;
    const double lim = b16 ? hal::ak8963::kMax16 : hal::ak8963::kMax14;
    const Vec3 b = field_(t);
    const double ba[3] = {b.x, b.y, b.z};
    std::array<std::uint8_t, 8> img{};
    const bool hofl = std::fabs(b.x) + std::fabs(b.y) + std::fabs(b.z) >= hal::ak8963::kOverflowSumUt;
    for (int i = 0; i < 3; ++i) {
        // The chip reports H; the host's H * asa_factor is the field.
        const double raw = ba[i] / (ut_per_lsb * hal::ak8963::asa_factor(asa_[static_cast<std::size_t>(i)]));
        put_le(&img[1 + 2 * static_cast<std::size_t>(i)], saturate16(raw, -lim, lim));
    }
    img[7] = static_cast<std::uint8_t>((hofl ? ab::ST2_HOFL : 0) | (b16 ? ab::ST2_BITM : 0));
    if (ak_protected_) {  // data reading in progress: the new sample waits for the ST2 read
        ak_pending_ = img;
        ak_pending_valid_ = true;
        return;
    }
    const bool overrun = (ak_[ar::ST1] & ab::ST1_DRDY) != 0;
    std::copy(img.begin() + 1, img.end(), ak_.begin() + ar::HXL);
    ak_[ar::ST1] = static_cast<std::uint8_t>(ab::ST1_DRDY | (overrun ? ab::ST1_DOR : 0));
}

std::uint8_t Mpu9250Emul::ak_read(std::uint8_t r) {
    if (r >= ak_.size()) return 0;
    switch (r) {
    case ar::WIA: return ak_wia_;
    case ar::ASAX:
    case ar::ASAY:
    case ar::ASAZ: return ak_mode_ == hal::ak8963::mode::FUSE_ROM ? asa_[r - ar::ASAX] : 0;
    case ar::ST1: return ak_[r];
    default: break;
    }
    const std::uint8_t v = ak_[r];
    if (r >= ar::HXL && r <= ar::ST2) {
        ak_[ar::ST1] = 0;  // reading data or ST2 clears DRDY and DOR
        ak_protected_ = r != ar::ST2;
        if (r == ar::ST2 && ak_pending_valid_) {
            std::copy(ak_pending_.begin() + 1, ak_pending_.end(), ak_.begin() + ar::HXL);
            ak_[ar::ST1] = ab::ST1_DRDY;
            ak_pending_valid_ = false;
        }
    }
    return v;
}

void Mpu9250Emul::ak_write(std::uint8_t r, std::uint8_t v) {
    if (r == ar::CNTL1) {
        const std::uint8_t m = v & ab::CNTL1_MODE_MASK;
        if (ak_mode_ != hal::ak8963::mode::POWER_DOWN && m != hal::ak8963::mode::POWER_DOWN && m != ak_mode_) {
            ++stats_.ak_illegal_mode_changes;  // the chip needs power-down in between
            return;
        }
        ak_[ar::CNTL1] = v;
        ak_mode_ = m;
        schedule_mag(static_cast<double>(now_));
    } else if (r == ar::CNTL2) {
        if (v & ab::CNTL2_SRST) ak_reset();
    } else if (r == ar::ASTC || r == ar::I2CDIS) {
        ak_[r] = v;
    }
}

std::uint8_t Mpu9250Emul::read_reg(std::uint8_t r) {
    r &= 0x7F;
    if (now_ < reset_until_us_) return 0;
    if (r == mr::WHO_AM_I) return who_am_i_;
    const std::uint8_t v = regs_[r];
    if (r == mr::I2C_MST_STATUS) regs_[r] = static_cast<std::uint8_t>(v & 0x80);  // clear on read
    if (r == mr::INT_STATUS) regs_[r] = 0;
    return v;
}

void Mpu9250Emul::write_reg(std::uint8_t r, std::uint8_t v) {
    r &= 0x7F;
    if (now_ < reset_until_us_ || write_ignored_[r] || read_only(r)) return;
    if (r == mr::PWR_MGMT_1 && (v & mb::H_RESET)) {
        power_on_reset();
        return;
    }
    if (r == mr::USER_CTRL) {
        v = static_cast<std::uint8_t>(v & ~(mb::FIFO_RST | mb::I2C_MST_RST | mb::SIG_COND_RST));
    }
    regs_[r] = v;
}

bool Mpu9250Emul::transfer(const std::uint8_t* send, std::size_t send_len, std::uint8_t* recv,
                           std::size_t recv_len) {
    sync();
    ++stats_.transfers;
    stats_.bytes += send_len + recv_len;
    if (fail_count_ > 0) {
        --fail_count_;
        ++stats_.failed_transfers;
        return false;
    }
    if (dead_) {
        for (std::size_t i = 0; i < recv_len; ++i) recv[i] = 0xFF;
        return true;
    }
    if (garbage_ && recv_len > 0 && send_len > 0 && (send[0] & hal::mpu9250::kSpiReadFlag)) {
        ++stats_.garbage_transfers;
        for (std::size_t i = 0; i < recv_len; ++i) {
            garbage_state_ ^= garbage_state_ << 13;
            garbage_state_ ^= garbage_state_ >> 17;
            garbage_state_ ^= garbage_state_ << 5;
            recv[i] = static_cast<std::uint8_t>(garbage_state_ >> 24);
        }
        return true;
    }
    if (send_len == 0) return false;
    std::uint8_t r = send[0] & 0x7F;
    if (send[0] & hal::mpu9250::kSpiReadFlag) {
        for (std::size_t i = 0; i < recv_len; ++i, r = static_cast<std::uint8_t>((r + 1) & 0x7F)) recv[i] = read_reg(r);
        return true;
    }
    for (std::size_t i = 1; i < send_len; ++i, r = static_cast<std::uint8_t>((r + 1) & 0x7F)) write_reg(r, send[i]);
    for (std::size_t i = 0; i < recv_len; ++i) recv[i] = 0;
    return true;
}

bool EmulSpiBus::transfer(std::uint8_t cs, std::uint32_t clock_hz, const std::uint8_t* send, std::size_t send_len,
                          std::uint8_t* recv, std::size_t recv_len) {
    if (cs >= kMaxChips || chips_[cs] == nullptr) return false;
    last_hz_[cs] = clock_hz;
    if (clock_hz > 1'000'000 && send_len > 0) {
        const std::uint8_t first = send[0] & 0x7F;
        const std::size_t n = (send[0] & 0x80) ? recv_len : send_len - 1;
        if (first < mr::INT_STATUS || first + n - 1 > mr::EXT_SENS_DATA_23) ++fast_config_;
    }
    return chips_[cs]->transfer(send, send_len, recv, recv_len);
}

}  // namespace insole::emul
