// Heel board main loop (STM32F405, 8x MPU9250 on SPI1): 400 Hz frame tick from TIM2, one
// driver step per IMU, array fusion, Navigator<float>, CAN output over bxCAN (pose 50 Hz, steps,
// health + board loop health + heartbeat 1 Hz), overrun counter, watchdog kick every frame.
#include "board/board.hpp"
#include "hal/mpu9250/imu_array.hpp"
#include "hal/stm32f4/bxcan.hpp"
#include "hal/stm32f4/iwdg.hpp"
#include "hal/stm32f4/spi.hpp"
#include "hal/stm32f4/timer.hpp"
#include "insole/app/can_emit.hpp"
#include "insole/nav/array_fusion.hpp"
#include "insole/nav/navigator.hpp"

#include <new>

namespace {
constexpr std::uint32_t kFrameHz = 400;
constexpr std::uint32_t kWatchdogMs = 50;  // 20 frames

hal::stm32f4::Spi1 g_spi;
hal::stm32f4::FrameTimer g_clock;
hal::stm32f4::Iwdg g_watchdog;
hal::stm32f4::BxCan1 g_can;
insole::app::CanEmitter g_emit(g_can);

// Constructed in main (their constructors need the clock and the config), never destroyed.
template <typename T> struct Slot {
    alignas(T) unsigned char bytes[sizeof(T)];
    template <typename... A> T& make(A&&... a) { return *new (bytes) T(static_cast<A&&>(a)...); }
};
Slot<hal::SpiDevice> g_dev[hal::mpu9250::kArraySize];
Slot<hal::mpu9250::Mpu9250> g_imu[hal::mpu9250::kArraySize];
Slot<hal::mpu9250::ImuArray> g_array;
Slot<insole::nav::ArrayFusion<float>> g_fusion;
Slot<insole::nav::Navigator<float>> g_nav;

hal::mpu9250::ImuFrame g_frame;
insole::nav::RawArrayFrame g_raw;
insole::nav::ImuSample<float> g_sample;
insole::nav::NavOutput<float> g_out;

insole::app::LoopHealth g_health;

void to_raw(const hal::mpu9250::ImuFrame& f, insole::nav::RawArrayFrame& r) {
    r.t_us = static_cast<std::int64_t>(f.t_us);
    r.frame = f.frame;
    for (std::size_t i = 0; i < hal::mpu9250::kArraySize; ++i) {
        for (int a = 0; a < 3; ++a) {
            r.accel_lsb[i][a] = f.accel_lsb[i][a];
            r.gyro_lsb[i][a] = f.gyro_lsb[i][a];
            r.mag_lsb[i][a] = f.mag_lsb[i][a];
        }
        r.mag_status[i] = f.mag_status[i];
        r.imu_status[i] = f.imu_status[i];
    }
}
}  // namespace

int main() {
    const board::ClockStatus clk = board::clock_init();
    board::cycle_counter_enable();
    // APB2 = HCLK / 2, APB1 = HCLK / 4 (timers on APB1 run at 2 x APB1).
    g_spi.init(clk.sysclk_hz / 2u);
    g_clock.start(clk.sysclk_hz / 2u, kFrameHz);
    const hal::Status can_status = g_can.init(clk.sysclk_hz / 4u);  // a dead bus never blocks the loop
    (void)can_status;

    hal::mpu9250::Mpu9250* imus[hal::mpu9250::kArraySize];
    for (std::size_t i = 0; i < hal::mpu9250::kArraySize; ++i) {
        hal::SpiDevice& dev = g_dev[i].make(g_spi, static_cast<std::uint8_t>(i));
        imus[i] = &g_imu[i].make(dev, g_clock);
    }
    hal::mpu9250::ImuArray& array = g_array.make(imus, g_clock);
    insole::nav::ArrayFusionConfig<float> fcfg;  // mounting: identity until the board rev is fixed
    insole::nav::ArrayFusion<float>& fusion = g_fusion.make(fcfg);
    const insole::nav::NavConfig cfg{};
    insole::nav::Navigator<float>& nav = g_nav.make(cfg, static_cast<double>(kFrameHz));

    array.start();
    g_watchdog.start(kWatchdogMs);

    const std::uint32_t cycles_per_us = clk.sysclk_hz / 1'000'000u;
    std::uint32_t done_ticks = g_clock.frames();
    for (;;) {
        while (g_clock.frames() == done_ticks) board::wait_for_interrupt();
        const std::uint32_t now = g_clock.frames();
        if (now - done_ticks > 1u) g_health.overruns += now - done_ticks - 1u;
        done_ticks = now;

        const std::uint32_t c0 = board::cycle_counter();
        array.poll(g_frame);
        to_raw(g_frame, g_raw);
        if (fusion.fuse(g_raw, g_sample)) {
            if (!nav.process(g_sample, g_out)) ++g_health.nav_dropped;
        } else {
            ++g_health.fusion_empty;
            // No sample: the 1 Hz health and heartbeat still go out on the frame clock (the
            // pose frames repeat the last pose, flagged by the health's imu_alive = 0).
            g_out.t_us = static_cast<std::int64_t>(g_clock.now_us());
            g_out.step_event = false;
        }
        std::uint8_t alive = 0;
        for (std::size_t i = 0; i < hal::mpu9250::kArraySize; ++i)
            if ((g_frame.imu_status[i] & hal::mpu9250::kImuAlive) != 0) alive = static_cast<std::uint8_t>(alive | (1u << i));
        const std::uint8_t used = fusion.usage().accel_mask & fusion.usage().gyro_mask;
        g_health.spi_errors = g_spi.errors();
        g_emit.emit(g_out, nav.health(), alive, static_cast<std::uint8_t>(alive & ~used), g_health);
        g_emit.poll_commands();  // stream mask and ack; reset/zero are not acted on yet
        ++g_health.frames;
        const std::uint32_t us = (board::cycle_counter() - c0) / cycles_per_us;
        if (us > g_health.max_frame_us) g_health.max_frame_us = us;
        g_watchdog.kick();
    }
}
