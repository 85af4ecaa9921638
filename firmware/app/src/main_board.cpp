// Heel board main loop (STM32F405, 8x MPU9250 on SPI1): 400 Hz frame tick from TIM2, one
// driver step per IMU, array fusion, Navigator<float>, CAN output over bxCAN (pose 50 Hz, steps,
// health + board loop health + heartbeat 1 Hz), overrun counter, watchdog kick every frame.
// Serial link on USART1 (921600 baud, docs/protocol.md#heel-stream): the frame queues the
// records the host asked for (raw every frame, pose 50 Hz, steps, health + loop counters 1 Hz) in
// the BoardLink ring; between frames the main loop drains it by polling TXE, at most one frame's
// worth of line time per frame, so the frame never waits on the UART. Commands arrive by RXNE
// interrupt and are acknowledged on the link.
#include "board/board.hpp"
#include "board/usart.hpp"
#include "hal/mpu9250/imu_array.hpp"
#include "hal/stm32f4/bxcan.hpp"
#include "hal/stm32f4/flash.hpp"
#include "hal/stm32f4/iwdg.hpp"
#include "hal/stm32f4/spi.hpp"
#include "hal/stm32f4/timer.hpp"
#include "insole/app/can_emit.hpp"
#include "insole/app/config_store.hpp"
#include "insole/nav/array_fusion.hpp"
#include "insole/nav/navigator.hpp"
#include "insole/protocol/board_link.hpp"

#include <new>

namespace {
constexpr std::uint32_t kFrameHz = 400;
constexpr std::uint32_t kWatchdogMs = 50;  // 20 frames
constexpr std::uint32_t kBaud = 921600;
constexpr std::uint32_t kTxBudget = kBaud / 10u / kFrameHz;  // 230 bytes: one frame of 8N1 line time
constexpr std::uint32_t kPoseEvery = 8;                      // 400 Hz / 8 = 50 Hz
constexpr std::uint32_t kHealthEvery = kFrameHz;             // 1 Hz
namespace sl = insole::protocol::link;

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

board::Usart g_usart;
sl::BoardLink g_link;  // starts Off: silent until the host asks for a stream
hal::stm32f4::ConfigFlashSector g_config_flash;   // sector 11: the wearer identity
insole::app::ConfigStore g_config(g_config_flash);
std::uint32_t g_tx_budget = 0, g_tx_bytes = 0, g_tx_budget_frames = 0;

// Until the next frame tick: host command bytes in, queued bytes out while this frame's budget
// lasts; WFI when nothing can be sent (the TIM2 tick and the RXNE interrupt wake the core).
void serve_link(hal::stm32f4::FrameTimer& clock, std::uint32_t done_ticks) {
    for (;;) {
        std::uint8_t b;
        while (g_usart.get_buffered(b)) g_link.on_rx(b);
        if (clock.frames() != done_ticks) return;
        if (g_link.pending() > 0 && g_tx_budget > 0) {
            if (g_usart.tx_ready()) {
                g_usart.put(g_link.pop());
                --g_tx_budget;
                ++g_tx_bytes;
            }
            continue;
        }
        board::wait_for_interrupt();
    }
}

sl::RawRecord raw_record(const hal::mpu9250::ImuFrame& f) {
    sl::RawRecord r;
    r.t_us = static_cast<std::uint32_t>(f.t_us);
    r.frame = f.frame;
    for (std::size_t i = 0; i < hal::mpu9250::kArraySize; ++i) {
        sl::RawImu& m = r.imu[i];
        for (int a = 0; a < 3; ++a) {
            m.accel[a] = f.accel_lsb[i][a];
            m.gyro[a] = f.gyro_lsb[i][a];
            m.mag[a] = f.mag_lsb[i][a];
        }
        m.temp = f.temp_lsb[i];
        const std::uint8_t ms = f.mag_status[i];
        m.st1 = static_cast<std::uint8_t>(((ms & hal::mpu9250::kMagFresh) ? sl::kSt1Drdy : 0) |
                                          ((ms & hal::mpu9250::kMagOverrun) ? 0x02 : 0));
        m.st2 = (ms & hal::mpu9250::kMagOverflow) ? sl::kSt2Hofl : 0;
        if ((f.imu_status[i] & hal::mpu9250::kImuAlive) != 0) r.alive = static_cast<std::uint8_t>(r.alive | (1u << i));
    }
    return r;
}

sl::LoopRecord loop_record(hal::mpu9250::ImuArray& array, std::uint32_t t_us) {
    sl::LoopRecord l;
    l.t_us = t_us;
    l.frames = g_health.frames;
    l.overruns = g_health.overruns;
    l.max_frame_us = g_health.max_frame_us;
    l.fusion_empty = g_health.fusion_empty;
    l.nav_dropped = g_health.nav_dropped;
    l.spi_errors = g_health.spi_errors;
    for (std::size_t i = 0; i < hal::mpu9250::kArraySize; ++i) {
        const hal::mpu9250::Counters& c = array.imu(i).counters();
        l.who_am_i_failures += c.who_am_i_failures;
        l.mag_id_failures += c.mag_id_failures;
        l.imu_reinits += c.reinits;
        l.imu_frames += c.frames;
    }
    l.tx_bytes = g_tx_bytes;
    l.tx_budget_frames = g_tx_budget_frames;
    l.rx_errors = g_usart.rx_errors() + g_usart.rx_ring_overflows();
    return l;
}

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
    g_usart.init(board::UsartPort::Usart1, kBaud, board::apb2_hz());
    g_usart.enable_rx_interrupt();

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

    // The identity from the config sector (blank or corrupt: the unknown wearer, reported in
    // every Identity record and INSOLE_IDENTITY frame); a host's SetIdentity rewrites it. The
    // sector erase blocks for 1-2 s: it happens before the watchdog starts or, on a command,
    // with the frame loop stalled (counted as overruns), never silently.
    {
        sl::BoardIdentity id;
        const sl::ConfigSource src = g_config.load(id);
        g_link.set_identity(id, src);
        g_link.set_store(&g_config);
        g_emit.set_identity(id, src);
    }
    std::uint32_t identity_gen = g_link.identity_generation();

    array.start();
    g_watchdog.start(kWatchdogMs);

    const std::uint32_t cycles_per_us = clk.sysclk_hz / 1'000'000u;
    std::uint32_t done_ticks = g_clock.frames();
    std::uint32_t outputs = 0;
    for (;;) {
        serve_link(g_clock, done_ticks);
        if (g_link.pending() > 0 && g_tx_budget == 0) ++g_tx_budget_frames;  // the line is the limit
        g_tx_budget = kTxBudget;  // unused line time is not carried over
        const std::uint32_t now = g_clock.frames();
        if (now - done_ticks > 1u) g_health.overruns += now - done_ticks - 1u;
        done_ticks = now;

        const std::uint32_t c0 = board::cycle_counter();
        array.poll(g_frame);
        to_raw(g_frame, g_raw);
        g_link.send_raw(raw_record(g_frame));  // only when the host asked for raw frames
        if (fusion.fuse(g_raw, g_sample)) {
            if (!nav.process(g_sample, g_out)) {
                ++g_health.nav_dropped;
            } else {
                if (g_out.step_event) g_link.send_step(sl::step_record(g_out));
                if (++outputs % kPoseEvery == 0) g_link.send_pose_floor(sl::pose_floor_record(g_out));
            }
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
        if (g_health.frames % kHealthEvery == 0) {
            const auto t_us = static_cast<std::uint32_t>(g_clock.now_us());
            sl::HealthRecord hr;
            hr.t_us = t_us;
            hr.nav_zupts = nav.health().zupt_updates;
            hr.nav_dropped = nav.health().nonfinite_inputs_dropped + nav.health().time_reversals;
            hr.imu_alive = alive;
            g_link.send_health(hr);
            g_link.send_loop(loop_record(array, t_us));
            g_link.send_identity();
        }
        if (g_link.identity_generation() != identity_gen) {  // set over the link this frame
            identity_gen = g_link.identity_generation();
            g_emit.set_identity(g_link.identity(), g_link.config_source());
        }
        const std::uint32_t us = (board::cycle_counter() - c0) / cycles_per_us;
        if (us > g_health.max_frame_us) g_health.max_frame_us = us;
        g_watchdog.kick();
    }
}
