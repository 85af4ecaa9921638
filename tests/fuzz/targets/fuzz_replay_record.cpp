// The firmware replay file (firmware/app/include/insole/app/replay_record.hpp): header and
// record decode, the exact byte round trip of encode(decode(x)), and the replay step the QEMU
// image runs on each record (main_qemu_replay.cpp: the navigator's rate comes from the header).
// The navigator steps only the first kNavRecords records of an input: a step costs ~100x a
// record decode under the sanitizers, and a low header rate (few samples of alignment) lets the
// fuzzer reach navigation within them; the decode round trip covers every record.
#include "fuzz_util.hpp"

#include "insole/app/replay_record.hpp"
#include "insole/app/replay_step.hpp"

#include <cstring>
#include <memory>

namespace {
constexpr std::size_t kNavRecords = 8;
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace insole;
    if (size < app::kHeaderSize) return 0;
    app::FileHeader h;
    const bool imu = app::decode(data, app::kImuMagic, h);
    std::uint8_t back[app::kHeaderSize];
    app::encode(h, back);
    if (std::memcmp(back, data, app::kHeaderSize) != 0) fuzz::violated("header round trip");
    app::FileHeader ph;
    (void)app::decode(data, app::kPoseMagic, ph);

    const std::size_t n = (size - app::kHeaderSize) / app::kRecordSize;
    std::unique_ptr<nav::Navigator<float>> navigator;
    if (imu) {
        const nav::NavConfig cfg{};
        navigator = std::make_unique<nav::Navigator<float>>(cfg, static_cast<double>(h.rate_mhz) * 1e-3);
    }
    nav::NavOutput<float> out;
    for (std::size_t i = 0; i < n; ++i) {
        const std::uint8_t* p = data + app::kHeaderSize + i * app::kRecordSize;
        std::uint8_t rb[app::kRecordSize];
        app::ImuRecord r;
        app::decode(p, r);
        app::encode(r, rb);
        if (std::memcmp(rb, p, app::kRecordSize) != 0) fuzz::violated("imu record round trip");
        app::PoseRecord pr;
        app::decode(p, pr);
        app::encode(pr, rb);
        if (std::memcmp(rb, p, app::kRecordSize) != 0) fuzz::violated("pose record round trip");
        if (navigator && i < kNavRecords) {
            const app::PoseRecord o = app::replay_step(*navigator, r, out);
            app::encode(o, rb);
        }
    }
    return 0;
}
