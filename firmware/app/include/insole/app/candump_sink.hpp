// A hal::CanBus that writes every sent frame as a `candump -l` line, "(S.UUUUUU) can0 ID#DATA",
// the format of firmware/protocol/host (CandumpWriter), through a byte sink: semihosting in the
// QEMU replay image. Freestanding: no heap, no printf. Receives nothing.
#pragma once

#include "hal/can.hpp"

#include <cstddef>
#include <cstdint>

namespace insole::app {

// One line (with '\n') into out, which must hold kMaxCandumpLine bytes; returns its length.
inline constexpr std::size_t kMaxCandumpLine = 64;
inline std::size_t format_candump(const hal::CanFrame& f, char* out) {
    static constexpr char hex[] = "0123456789ABCDEF";
    std::size_t n = 0;
    auto dec = [&](std::uint64_t v, int min_digits) {
        char tmp[20];
        int k = 0;
        do {
            tmp[k++] = static_cast<char>('0' + v % 10u);
            v /= 10u;
        } while (v != 0 || k < min_digits);
        while (k > 0) out[n++] = tmp[--k];
    };
    out[n++] = '(';
    dec(f.timestamp_us / 1'000'000u, 1);
    out[n++] = '.';
    dec(f.timestamp_us % 1'000'000u, 6);
    for (const char* c = ") can0 "; *c != '\0'; ++c) out[n++] = *c;
    const int id_digits = f.extended ? 8 : 3;
    for (int d = id_digits - 1; d >= 0; --d) out[n++] = hex[(f.id >> (4 * d)) & 0xFu];
    out[n++] = '#';
    const std::uint8_t dlc = f.dlc > 8 ? 8 : f.dlc;
    if (f.rtr) {
        out[n++] = 'R';
        if (dlc > 0) out[n++] = static_cast<char>('0' + dlc);
    } else {
        for (std::uint8_t i = 0; i < dlc; ++i) {
            out[n++] = hex[f.data[i] >> 4];
            out[n++] = hex[f.data[i] & 0xFu];
        }
    }
    out[n++] = '\n';
    return n;
}

class CandumpSink final : public hal::CanBus {
public:
    // write(ctx, bytes, n) returns false on a failed write (counted; the frame is lost).
    using WriteFn = bool (*)(void* ctx, const char* bytes, std::size_t n);
    CandumpSink(WriteFn write, void* ctx) : write_(write), ctx_(ctx) {}

    hal::Status send(const hal::CanFrame& frame) override {
        if (frame.dlc > 8) return hal::Status::InvalidArgument;
        if (used_ + kMaxCandumpLine > sizeof(buf_)) flush();
        used_ += format_candump(frame, buf_ + used_);
        ++frames_;
        return hal::Status::Ok;
    }
    hal::Status receive(hal::CanFrame&) override { return hal::Status::WouldBlock; }
    hal::Status set_filters(const hal::CanFilter*, std::size_t) override { return hal::Status::Ok; }

    void flush() {
        if (used_ > 0 && !write_(ctx_, buf_, used_)) ++write_errors_;
        used_ = 0;
    }
    std::uint32_t frames() const { return frames_; }
    std::uint32_t write_errors() const { return write_errors_; }

private:
    WriteFn write_;
    void* ctx_;
    char buf_[2048] = {};
    std::size_t used_ = 0;
    std::uint32_t frames_ = 0;
    std::uint32_t write_errors_ = 0;
};

}  // namespace insole::app
