// Cortex-M4 image (qemu-system-arm -M netduinoplus2): the fixed-point SHOE and GLRT replayed on
// the vectors of `insole_fixed_agree --export` (tests/qemu/fixed_vectors.hpp). Checks that its
// fixed-point decisions are bit-identical with the host's and agree with the host float ones on
// >= 99.9 % of samples (SHOE) and ready steps (GLRT); runs the float detectors on the M4 too, for
// the instruction counts. Prints "fixed: PASS" or "fixed: FAIL" and exits 0 / 1.
//
//   qemu-system-arm -M netduinoplus2 -nographic -icount shift=0
//     -semihosting-config enable=on,target=native,arg=fw,arg=VECTORS.bin -kernel insole_fw_qemu_fixed.elf
#include "board/board.hpp"
#include "board/semihosting.hpp"
#include "fixed_vectors.hpp"
#include "insole/nav/fixed_detectors.hpp"
#include "insole/nav/qsf_detector.hpp"
#include "insole/nav/shoe.hpp"

namespace {
namespace sh = board::semihost;
namespace fx = insole::nav::fx;
namespace fxv = insole::fxv;

constexpr std::size_t kChunk = 64;
std::uint8_t g_buf[kChunk * fxv::kRecordSize];

// A tiny line builder (no printf on the board).
struct Line {
    char b[160];
    std::size_t n = 0;
    Line& s(const char* t) {
        while (*t && n + 1 < sizeof b) b[n++] = *t++;
        b[n] = '\0';
        return *this;
    }
    Line& u(std::uint64_t v) {
        char d[21];
        int k = 0;
        do {
            d[k++] = static_cast<char>('0' + v % 10u);
            v /= 10u;
        } while (v != 0 && k < 20);
        while (k > 0 && n + 1 < sizeof b) b[n++] = d[--k];
        b[n] = '\0';
        return *this;
    }
    // parts per million as a percentage with four decimals
    Line& pct(std::uint64_t num, std::uint64_t den) {
        const std::uint64_t ppm = den ? (num * 1000000u) / den : 1000000u;
        u(ppm / 10000u).s(".");
        const std::uint64_t f = ppm % 10000u;
        if (f < 1000u) s("0");
        if (f < 100u) s("0");
        if (f < 10u) s("0");
        return u(f).s(" %");
    }
    void say() {
        s("\n");
        sh::write0(b);
    }
};

struct Timer {
    std::uint64_t sum = 0, n = 0;
    std::uint64_t mean() const { return n ? sum / n : 0; }
};

[[noreturn]] void fail(const char* what) {
    Line().s("fixed: ").s(what).say();
    sh::exit(2);
}

void parse_arg(char* cmd, const char*& in) {
    char* p = cmd;
    int n = 0;
    while (*p != '\0') {
        while (*p == ' ') *p++ = '\0';
        if (*p == '\0') break;
        if (n++ == 1) in = p;
        while (*p != '\0' && *p != ' ') ++p;
    }
}

bool read_records(int h, std::size_t n) { return sh::read(h, g_buf, n * fxv::kRecordSize) == n * fxv::kRecordSize; }

insole::nav::ShoeDetector<float> g_shoe_f;
insole::nav::QsfDetector<float> g_qsf_f;
fx::ShoeDetectorFx g_shoe_x;
fx::QsfDetectorFx g_qsf_x;
}  // namespace

extern "C" void HardFault_Handler() { fail("hard fault"); }

int main() {
    board::clock_init();
    board::systick_start_free_running();
    static char cmd[256];
    const char* path = "fixed_vectors.bin";
    if (sh::command_line(cmd, sizeof cmd)) parse_arg(cmd, path);

    const std::uint64_t c0 = board::systick_cycles();
    {
        std::uint32_t n = 1'000'000;
        __asm volatile("1: subs %0, %0, #1\n bne 1b\n" : "+r"(n) : : "cc");
    }
    const std::uint64_t calib = board::systick_cycles() - c0;

    const int h = sh::open(path, sh::Mode::ReadBinary);
    if (h < 0) fail("cannot open the vectors");
    std::uint8_t hb[fxv::kHeaderSize];
    fxv::Header hdr;
    if (sh::read(h, hb, sizeof hb) != sizeof hb || !fxv::decode(hb, hdr)) fail("bad vectors header");
    g_shoe_x.configure(hdr.shoe, hdr.rate_hz, hdr.gravity);
    g_shoe_f.configure(hdr.shoe, hdr.rate_hz, static_cast<float>(hdr.gravity));
    g_qsf_x.configure(hdr.mag);
    g_qsf_f.configure(hdr.mag);

    Timer t_shoe_x, t_shoe_f, t_qsf_x, t_qsf_f;
    std::uint64_t same_host_fixed = 0, agree_float = 0, m4_float_agree = 0;
    std::uint32_t left = hdr.samples;
    while (left > 0) {
        const std::size_t n = left < kChunk ? left : kChunk;
        if (!read_records(h, n)) fail("truncated samples");
        for (std::size_t i = 0; i < n; ++i) {
            fxv::SampleRec r;
            fxv::decode(g_buf + i * fxv::kRecordSize, r);
            std::uint64_t a = board::systick_cycles();
            const bool sx = g_shoe_x.update(r.accel, r.gyro, r.dt_us);
            std::uint64_t b = board::systick_cycles();
            t_shoe_x.sum += b - a;
            ++t_shoe_x.n;
            const insole::nav::Vec3<float> f(static_cast<float>(r.accel[0]) * 0x1p-20f, static_cast<float>(r.accel[1]) * 0x1p-20f,
                                              static_cast<float>(r.accel[2]) * 0x1p-20f);
            const insole::nav::Vec3<float> w(static_cast<float>(r.gyro[0]) * 0x1p-24f, static_cast<float>(r.gyro[1]) * 0x1p-24f,
                                              static_cast<float>(r.gyro[2]) * 0x1p-24f);
            a = board::systick_cycles();
            const bool sf = g_shoe_f.update(f, w, static_cast<float>(r.dt_us) * 1e-6f);
            b = board::systick_cycles();
            t_shoe_f.sum += b - a;
            ++t_shoe_f.n;
            const bool host_float = (r.flags & 1u) != 0, host_fixed = (r.flags & 2u) != 0;
            same_host_fixed += sx == host_fixed ? 1u : 0u;
            agree_float += sx == host_float ? 1u : 0u;
            m4_float_agree += sf == host_float ? 1u : 0u;
        }
        left -= static_cast<std::uint32_t>(n);
    }

    std::uint64_t st_same = 0, st_ready = 0, st_agree = 0, st_m4f = 0;
    left = hdr.steps;
    while (left > 0) {
        const std::size_t n = left < kChunk ? left : kChunk;
        if (!read_records(h, n)) fail("truncated steps");
        for (std::size_t i = 0; i < n; ++i) {
            fxv::StepRec r;
            fxv::decode(g_buf + i * fxv::kRecordSize, r);
            if (r.flags & 1u) {
                g_qsf_x.reset();
                g_qsf_f.reset();
            }
            std::uint64_t a = board::systick_cycles();
            const fx::QsfDecisionFx dx = g_qsf_x.push(r.psi_mag, r.psi_g, r.incl, r.mag, r.spread, r.spread_valid);
            std::uint64_t b = board::systick_cycles();
            t_qsf_x.sum += b - a;
            ++t_qsf_x.n;
            const float to_rad = 6.283185307f * 0x1p-32f;
            a = board::systick_cycles();
            const insole::nav::QsfDecision<float> df =
                g_qsf_f.push(static_cast<float>(r.psi_mag) * to_rad, static_cast<float>(r.psi_g) * to_rad,
                             static_cast<float>(r.incl) * to_rad, static_cast<float>(r.mag) * 0x1p-16f,
                             static_cast<float>(r.spread) * 0x1p-16f, r.spread_valid);
            b = board::systick_cycles();
            t_qsf_f.sum += b - a;
            ++t_qsf_f.n;
            const bool host_ready = (r.flags & 2u) != 0, host_float = (r.flags & 4u) != 0;
            const bool same = dx.glrt_q16 == r.glrt_q16 && dx.proposed == ((r.flags & 32u) != 0) &&
                              dx.qsf == ((r.flags & 64u) != 0) && dx.iqsf == ((r.flags & 128u) != 0);
            st_same += same ? 1u : 0u;
            if (host_ready) {
                ++st_ready;
                st_agree += dx.proposed == host_float ? 1u : 0u;
                st_m4f += df.proposed == host_float ? 1u : 0u;
            }
        }
        left -= static_cast<std::uint32_t>(n);
    }
    sh::close(h);

    Line().s("fixed: calib_ticks_per_2M_instructions ").u(calib).say();
    Line().s("fixed: samples ").u(hdr.samples).s(" identical to the host fixed point ").u(same_host_fixed)
        .s(", SHOE agreement with the host float ").pct(agree_float, hdr.samples).s(" (M4 float: ")
        .pct(m4_float_agree, hdr.samples).s(")").say();
    Line().s("fixed: steps ").u(hdr.steps).s(" identical to the host fixed point ").u(st_same).s(", ready ").u(st_ready)
        .s(", GLRT agreement with the host float ").pct(st_agree, st_ready).s(" (M4 float: ").pct(st_m4f, st_ready)
        .s(")").say();
    Line().s("fixed: ticks_per_call shoe_fixed mean ").u(t_shoe_x.mean()).say();
    Line().s("fixed: ticks_per_call shoe_float mean ").u(t_shoe_f.mean()).say();
    Line().s("fixed: ticks_per_call glrt_fixed mean ").u(t_qsf_x.mean()).say();
    Line().s("fixed: ticks_per_call glrt_float mean ").u(t_qsf_f.mean()).say();
    // >= 99.9 % as integers: 1000 * agree >= 999 * n.
    const bool pass = hdr.samples > 0 && st_ready > 0 && same_host_fixed == hdr.samples && st_same == hdr.steps &&
                      1000u * agree_float >= 999u * hdr.samples && 1000u * st_agree >= 999u * st_ready;
    Line().s(pass ? "fixed: PASS" : "fixed: FAIL").say();
    sh::exit(pass ? 0 : 1);
}
