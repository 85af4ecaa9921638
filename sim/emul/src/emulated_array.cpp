#include "insole/emul/emulated_array.hpp"

#include "hal/mpu9250/ak8963_regs.hpp"
#include "hal/mpu9250/decode.hpp"
#include "hal/spi.hpp"
#include "insole/emul/mpu9250_emul.hpp"

#include <limits>

namespace insole::emul {

namespace hm = hal::mpu9250;

namespace {
constexpr std::uint32_t kFrameUs = 2500;  // 400 Hz
constexpr std::size_t kN = hm::kArraySize;
// The driver's full-scale settings (Mpu9250::kAccelFsSel, kGyroFsSel) as the emulator converts.
const double kAccelLsbPerMs2 = hm::accel_lsb_per_g(hm::Mpu9250::kAccelFsSel) / hm::kStandardGravity;
const double kGyroLsbPerRadS = hm::gyro_lsb_per_dps(hm::Mpu9250::kGyroFsSel) * 180.0 / hm::kPi;
}  // namespace

struct EmulatedArray::Impl {
    ManualClock clock;
    EmulSpiBus bus;
    std::array<std::unique_ptr<Mpu9250Emul>, kN> chip;
    std::array<std::unique_ptr<hal::SpiDevice>, kN> dev;
    std::array<std::unique_ptr<hm::Mpu9250>, kN> imu;
    std::unique_ptr<hm::ImuArray> array;
    // The held inputs in physical units, read by the chips at their own sample instants.
    std::array<Vec3, kN> force{}, rate{}, field{};
    std::array<std::array<double, 3>, kN> ut_per_count{};  // per AK axis: 0.15 uT x ASA factor
    std::array<std::uint32_t, kN> max_per_frame{};

    void hold(const ArrayCounts& in) {
        for (std::size_t i = 0; i < kN; ++i) {
            // counts / scale: the emulator's round(x * scale) gives the same counts back.
            force[i] = {in.accel[i][0] / kAccelLsbPerMs2, in.accel[i][1] / kAccelLsbPerMs2, in.accel[i][2] / kAccelLsbPerMs2};
            rate[i] = {in.gyro[i][0] / kGyroLsbPerRadS, in.gyro[i][1] / kGyroLsbPerRadS, in.gyro[i][2] / kGyroLsbPerRadS};
            field[i] = {in.mag[i][0] * ut_per_count[i][0], in.mag[i][1] * ut_per_count[i][1], in.mag[i][2] * ut_per_count[i][2]};
        }
    }

    std::size_t poll(hm::ImuFrame& out) {
        std::array<std::uint32_t, kN> before{};
        for (std::size_t i = 0; i < kN; ++i) before[i] = chip[i]->stats().transfers;
        clock.advance_us(kFrameUs);
        const std::size_t alive = array->poll(out);
        for (std::size_t i = 0; i < kN; ++i) {
            const std::uint32_t n = chip[i]->stats().transfers - before[i];
            if (n > max_per_frame[i]) max_per_frame[i] = n;
        }
        return alive;
    }
};

EmulatedArray::EmulatedArray(const std::array<std::array<std::uint8_t, 3>, kN>& asa, bool oscillator_errors)
    : impl_(std::make_unique<Impl>()) {
    Impl& m = *impl_;
    hm::Mpu9250* ptrs[kN];
    for (std::size_t i = 0; i < kN; ++i) {
        m.chip[i] = std::make_unique<Mpu9250Emul>(m.clock);
        Mpu9250Emul& c = *m.chip[i];
        c.set_asa(asa[i][0], asa[i][1], asa[i][2]);
        if (oscillator_errors) {
            const double k = static_cast<double>(i) - 3.5;
            c.set_clock_errors(0.002 * k / 3.5, -0.01 * k / 3.5);
        }
        // Field in uT per count of each AK axis: the chip divides by 0.15 uT x ASA factor again.
        for (std::size_t a = 0; a < 3; ++a) m.ut_per_count[i][a] = hal::ak8963::kUtPerLsb16 * hal::ak8963::asa_factor(asa[i][a]);
        c.set_field([&m, i](std::uint64_t) { return m.field[i]; });
        c.set_specific_force([&m, i](std::uint64_t) { return m.force[i]; });
        c.set_rate([&m, i](std::uint64_t) { return m.rate[i]; });
        m.bus.attach(static_cast<std::uint8_t>(i), c);
        m.dev[i] = std::make_unique<hal::SpiDevice>(m.bus, static_cast<std::uint8_t>(i));
        m.imu[i] = std::make_unique<hm::Mpu9250>(*m.dev[i], m.clock);
        ptrs[i] = m.imu[i].get();
    }
    m.array = std::make_unique<hm::ImuArray>(ptrs, m.clock);
}

EmulatedArray::~EmulatedArray() = default;

int EmulatedArray::start(const ArrayCounts& first, int max_frames) {
    Impl& m = *impl_;
    m.hold(first);
    m.array->start();
    hm::ImuFrame f;
    for (int n = 1; n <= max_frames; ++n) {
        m.poll(f);
        bool all = true;
        for (const auto& d : m.imu) all = all && d->state() == hm::State::Running;
        if (all) return n;
    }
    return -1;
}

std::size_t EmulatedArray::frame(const ArrayCounts& in, hm::ImuFrame& out) {
    impl_->hold(in);
    return impl_->poll(out);
}

void EmulatedArray::set_spi_errors(std::size_t imu, bool on) {
    impl_->chip[imu]->fail_transfers(on ? std::numeric_limits<std::uint32_t>::max() : 0u);
}

void EmulatedArray::set_spi_garbage(std::size_t imu, bool on) {
    Mpu9250Emul& c = *impl_->chip[imu];
    if (on != garbage_on_[imu]) c.set_garbage_reads(on, 0x9E3779B9u + static_cast<std::uint32_t>(imu));
    garbage_on_[imu] = on;
}

void EmulatedArray::set_ak_nack(std::size_t imu, bool on) { impl_->chip[imu]->set_ak_nack(on); }

ImuBusHealth EmulatedArray::health(std::size_t imu) const {
    const Impl& m = *impl_;
    ImuBusHealth h;
    h.driver = m.imu[imu]->counters();
    h.state = m.imu[imu]->state();
    h.transfers = m.chip[imu]->stats().transfers;
    h.injected_errors = m.chip[imu]->stats().failed_transfers + m.chip[imu]->stats().garbage_transfers;
    h.max_transfers_per_frame = m.max_per_frame[imu];
    return h;
}

std::uint64_t EmulatedArray::now_us() const { return impl_->clock.now_us(); }

}  // namespace insole::emul
