// QEMU replay variant (qemu-system-arm -M netduinoplus2): the board's startup, clock tree and
// SysTick, with the sensors replaced by a semihosted recording. Reads IMU records, runs the
// same Navigator<float> as the board, writes pose records and the board's CAN output (as a
// candump log, through the same CanEmitter as the heel image), prints the per-frame cost, exits.
// Built twice: insole_fw_qemu_replay, and insole_fw_qemu_bench with INSOLE_NAV_PROFILE=1, which
// also prints the per-stage instruction breakdown, the array fusion's cost and the dense predict.
//
//   qemu-system-arm -M netduinoplus2 -nographic -icount shift=0
//     -semihosting-config enable=on,target=native,arg=fw,arg=IN.bin,arg=OUT.bin,arg=OUT.candump
//     -kernel fw.elf
#include "board/board.hpp"
#include "board/semihosting.hpp"
#include "insole/app/candump_sink.hpp"
#include "insole/app/replay_emit.hpp"
#include "insole/app/replay_step.hpp"
#include "insole/app/text.hpp"
#include "insole/nav/profile.hpp"
#if INSOLE_NAV_PROFILE
#include "insole/nav/array_fusion.hpp"
#endif

#include <new>

namespace {
namespace sh = board::semihost;
using insole::app::Text;

constexpr std::size_t kChunk = 64;  // records per semihosting call
std::uint8_t g_in[kChunk * insole::app::kRecordSize];
std::uint8_t g_out[kChunk * insole::app::kRecordSize];
alignas(insole::nav::Navigator<float>) unsigned char g_nav_storage[sizeof(insole::nav::Navigator<float>)];
insole::nav::NavOutput<float> g_out_state;

void say(const Text& t) { sh::write0(t.c_str()); }

bool sh_write(void* ctx, const char* bytes, std::size_t n) {
    return sh::write(*static_cast<int*>(ctx), bytes, n) == n;
}

#if INSOLE_NAV_PROFILE
// Stage timing: SysTick ticks per stage within the current frame, folded into mean/max per frame.
constexpr std::size_t kStages = static_cast<std::size_t>(insole::nav::profile::Stage::Count);
std::uint64_t g_stage_t0[kStages];
std::uint64_t g_stage_frame[kStages];
std::uint64_t g_stage_sum[kStages];
std::uint64_t g_stage_max[kStages];
const char* const kStageName[kStages] = {"fusion", "detectors", "mechanization", "predict", "zupt_update"};

void fold_stages() {
    for (std::size_t i = 0; i < kStages; ++i) {
        g_stage_sum[i] += g_stage_frame[i];
        if (g_stage_frame[i] > g_stage_max[i]) g_stage_max[i] = g_stage_frame[i];
        g_stage_frame[i] = 0;
    }
}

// A raw 8-IMU frame that fuses back to the record's sample (all IMUs alive, identity mounting):
// the fusion stage is timed on it; the navigator still takes the record's own floats.
std::int16_t to_lsb(float v) {
    const float r = v >= 0.0f ? v + 0.5f : v - 0.5f;
    if (r >= 32767.0f) return 32767;
    if (r <= -32768.0f) return -32768;
    return static_cast<std::int16_t>(r);
}
void to_raw(const insole::app::ImuRecord& r, const insole::nav::ArrayFusionConfig<float>& c,
            insole::nav::RawArrayFrame& f) {
    const float a_scale = c.accel_lsb_per_g / c.standard_gravity_m_s2;
    const float g_scale = c.gyro_lsb_per_dps * (180.0f / 3.14159265358979f);
    const float m_scale = 1.0f / c.mag_ut_per_lsb;
    f.t_us = r.t_us;
    ++f.frame;
    for (int i = 0; i < insole::nav::kArrayImuCount; ++i) {
        // MPU axes; the AK8963's x/y are swapped and z negated (array_fusion.hpp).
        for (int k = 0; k < 3; ++k) {
            f.accel_lsb[i][k] = to_lsb(r.accel[k] * a_scale);
            f.gyro_lsb[i][k] = to_lsb(r.gyro[k] * g_scale);
        }
        f.mag_lsb[i][0] = to_lsb(r.mag[1] * m_scale);
        f.mag_lsb[i][1] = to_lsb(r.mag[0] * m_scale);
        f.mag_lsb[i][2] = to_lsb(-r.mag[2] * m_scale);
        f.imu_status[i] = insole::nav::kImuAlive;
        f.mag_status[i] = (r.flags & insole::app::kImuMagValid) != 0 ? insole::nav::kMagFresh : 0;
    }
}
insole::nav::RawArrayFrame g_raw;
insole::nav::ImuSample<float> g_fused;
alignas(insole::nav::ArrayFusion<float>) unsigned char g_fusion_storage[sizeof(insole::nav::ArrayFusion<float>)];
#endif
// The dense-vs-structured predict is compiled into both images (run only in the benchmark), so
// both link the same copy of ErrorStateEkf<float>::predict and count the same instructions.
volatile bool g_measure_predict = INSOLE_NAV_PROFILE != 0;
insole::nav::ErrorStateEkf<float> g_ekf_copy;

[[noreturn]] void fail(const char* what, int code) {
    Text t;
    t.str("replay: ").str(what).str("\n");
    say(t);
    sh::exit(code);
}

// argv[1], argv[2] of the semihosting command line (argv[0] is the image name).
void parse_args(char* cmd, const char*& in, const char*& out, const char*& candump) {
    const char* tok[5] = {};
    int n = 0;
    char* p = cmd;
    while (*p != '\0' && n < 5) {
        while (*p == ' ') *p++ = '\0';
        if (*p == '\0') break;
        tok[n++] = p;
        while (*p != '\0' && *p != ' ') ++p;
    }
    if (n >= 3) {
        in = tok[1];
        out = tok[2];
    }
    if (n >= 4) candump = tok[3];
}
}  // namespace

extern "C" void HardFault_Handler() { fail("hard fault", 4); }

#if INSOLE_NAV_PROFILE
extern "C" void insole_nav_stage_begin(std::uint8_t stage) { g_stage_t0[stage] = board::systick_cycles(); }
extern "C" void insole_nav_stage_end(std::uint8_t stage) {
    g_stage_frame[stage] += board::systick_cycles() - g_stage_t0[stage];
}
#endif

int main() {
    const board::ClockStatus clk = board::clock_init();
    board::systick_start_free_running();

    static char cmd[256];
    const char* in_path = "replay_in.bin";
    const char* out_path = "replay_out.bin";
    const char* candump_path = nullptr;
    if (sh::command_line(cmd, sizeof(cmd))) parse_args(cmd, in_path, out_path, candump_path);

    // Scale of SysTick ticks against instructions: a loop of exactly 2 x 1'000'000 instructions
    // (under -icount every instruction takes the same virtual time).
    const std::uint64_t c0 = board::systick_cycles();
    {
        std::uint32_t n = 1'000'000;
        __asm volatile("1: subs %0, %0, #1\n bne 1b\n" : "+r"(n) : : "cc");
    }
    const std::uint64_t calib = board::systick_cycles() - c0;

    const int in = sh::open(in_path, sh::Mode::ReadBinary);
    if (in < 0) fail("cannot open input", 2);
    std::uint8_t hb[insole::app::kHeaderSize];
    insole::app::FileHeader h;
    if (sh::read(in, hb, sizeof(hb)) != sizeof(hb) || !insole::app::decode(hb, insole::app::kImuMagic, h))
        fail("bad input header", 3);
    const int out = sh::open(out_path, sh::Mode::WriteBinary);
    if (out < 0) fail("cannot open output", 2);

    insole::app::FileHeader oh = h;
    for (int i = 0; i < 8; ++i) oh.magic[i] = insole::app::kPoseMagic[i];
    insole::app::encode(oh, hb);
    sh::write(out, hb, sizeof(hb));

    const insole::nav::NavConfig cfg{};
    auto* nav = new (g_nav_storage)
        insole::nav::Navigator<float>(cfg, static_cast<double>(h.rate_mhz) * 1e-3);

    static int can_handle = -1;
    if (candump_path != nullptr) {
        can_handle = sh::open(candump_path, sh::Mode::WriteBinary);
        if (can_handle < 0) fail("cannot open candump output", 2);
    }
    static insole::app::CandumpSink sink(sh_write, &can_handle);
    static insole::app::CanEmitter emitter(sink);
    insole::app::LoopHealth loop;
#if INSOLE_NAV_PROFILE
    const insole::nav::ArrayFusionConfig<float> fcfg;
    auto* fusion = new (g_fusion_storage) insole::nav::ArrayFusion<float>(fcfg);
#endif
    std::uint64_t dense_n = 0, dense_sum = 0, dense_max = 0, struct_sum = 0, struct_max = 0;
    const insole::nav::Vec3<float> g_n(0.0f, 0.0f, static_cast<float>(cfg.gravity_m_s2));

    std::uint64_t frames = 0, sum = 0, max = 0, min = ~0ull;
    std::uint32_t left = h.record_count;
    while (left > 0) {
        const std::size_t n = left < kChunk ? left : kChunk;
        if (sh::read(in, g_in, n * insole::app::kRecordSize) != n * insole::app::kRecordSize)
            fail("truncated input", 3);
        for (std::size_t i = 0; i < n; ++i) {
            insole::app::ImuRecord r;
            insole::app::decode(g_in + i * insole::app::kRecordSize, r);
#if INSOLE_NAV_PROFILE
            to_raw(r, fcfg, g_raw);
            insole_nav_stage_begin(static_cast<std::uint8_t>(insole::nav::profile::Stage::Fusion));
            fusion->fuse(g_raw, g_fused);
            insole_nav_stage_end(static_cast<std::uint8_t>(insole::nav::profile::Stage::Fusion));
#endif
            const std::uint64_t t0 = board::systick_cycles();
            const insole::app::PoseRecord p = insole::app::replay_step(*nav, r, g_out_state);
            const std::uint64_t dt = board::systick_cycles() - t0;
            sum += dt;
            if (dt > max) max = dt;
            if (dt < min) min = dt;
            insole::app::encode(p, g_out + i * insole::app::kRecordSize);
            insole::app::replay_emit(emitter, *nav, g_out_state, p, loop);
#if INSOLE_NAV_PROFILE
            fold_stages();
#endif
            // Dense against structured predict on a copy of the live filter, every 8th frame.
            if (g_measure_predict && g_out_state.mode == insole::nav::NavMode::Navigating && (frames + i) % 8u == 0) {
                const insole::nav::Mat3<float> C = nav->state().C;
                const insole::nav::Vec3<float> acc(r.accel[0], r.accel[1], r.accel[2]);
                const insole::nav::Vec3<float> a_n = C * acc + g_n;
                const float dts = 0.0025f;
                g_ekf_copy = nav->filter();
                std::uint64_t s0 = board::systick_cycles();
                g_ekf_copy.predict(C, a_n, dts);
                const std::uint64_t ds = board::systick_cycles() - s0;
                g_ekf_copy = nav->filter();
                s0 = board::systick_cycles();
                g_ekf_copy.predict_dense(C, a_n, dts);
                const std::uint64_t dd = board::systick_cycles() - s0;
                ++dense_n;
                struct_sum += ds;
                dense_sum += dd;
                if (ds > struct_max) struct_max = ds;
                if (dd > dense_max) dense_max = dd;
            }
        }
        if (sh::write(out, g_out, n * insole::app::kRecordSize) != n * insole::app::kRecordSize)
            fail("write failed", 3);
        frames += n;
        left -= static_cast<std::uint32_t>(n);
    }
    sink.flush();
    if (can_handle >= 0) sh::close(can_handle);
    sh::close(out);
    sh::close(in);

    // SysTick ticks of the core clock per navigator step (instructions under -icount: see
    // tests/qemu/run_replay.sh for the tick -> instruction scale).
    Text t;
    t.str("replay: calib_ticks_per_2M_instructions ").u64(calib).str("\n");
    say(t);
    t.clear();
    t.str("replay: frames ").u64(frames).str(" clock ").str(clk.on_pll ? "pll" : "hsi-fallback").str("\n");
    say(t);
    t.clear();
    t.str("replay: systick_per_frame mean ").u64(frames ? sum / frames : 0).str(" min ").u64(min).str(" max ").u64(max).str("\n");
    say(t);
    t.clear();
    const insole::nav::HealthCounters& hc = nav->health();
    t.str("replay: zupt ").u64(hc.zupt_updates).str(" rejected ").u64(hc.updates_rejected_negative_variance)
        .str(" dropped ").u64(hc.nonfinite_inputs_dropped + hc.time_reversals).str("\n");
    say(t);
    t.clear();
    t.str("replay: can_frames ").u64(sink.frames()).str(" write_errors ").u64(sink.write_errors())
        .str(" dropped ").u64(emitter.dropped()).str("\n");
    say(t);
    t.clear();
#if INSOLE_NAV_PROFILE
    for (std::size_t k = 0; k < kStages; ++k) {
        t.str("replay: stage ").str(kStageName[k]).str(" mean_x1000 ").u64(frames ? g_stage_sum[k] * 1000u / frames : 0)
            .str(" max ").u64(g_stage_max[k]).str("\n");
        say(t);
        t.clear();
    }
#endif
    t.str("replay: predict_dense n ").u64(dense_n).str(" structured_mean_x1000 ").u64(dense_n ? struct_sum * 1000u / dense_n : 0)
        .str(" structured_max ").u64(struct_max).str(" dense_mean_x1000 ").u64(dense_n ? dense_sum * 1000u / dense_n : 0)
        .str(" dense_max ").u64(dense_max).str("\n");
    say(t);
    t.clear();
    t.str("replay: stack_used_bytes ").u64(board::stack_used_bytes()).str(" of ").u64(board::stack_size_bytes())
        .str(" nav_bytes ").u64(sizeof(insole::nav::Navigator<float>)).str("\n");
    say(t);
    sh::exit(0);
}
