// One erasable sector of NOR flash kept for the board's configuration (firmware/app
// config_store.hpp). NOR rules: erase sets every byte to 0xFF; programming can only clear bits
// (a byte programmed twice holds the AND of both values). Blocking: a sector erase takes 1-2 s on
// the STM32F405, so it is only done on a host command, never in the frame loop.
#pragma once

#include "hal/status.hpp"

#include <cstddef>
#include <cstdint>

namespace hal {

class FlashSector {
public:
    virtual std::size_t size() const = 0;
    // Reads n bytes at offset (InvalidArgument past the end).
    virtual Status read(std::size_t offset, std::uint8_t* out, std::size_t n) = 0;
    virtual Status erase() = 0;
    // Programs n bytes at offset (offset and n multiples of 4 on the STM32F405 with PSIZE x32).
    virtual Status program(std::size_t offset, const std::uint8_t* data, std::size_t n) = 0;

protected:
    ~FlashSector() = default;
};

// Host fake (tests, the emulated board of insole_link_tool): a RAM sector with the NOR rules and
// faults on request. Starts erased.
template <std::size_t N> class FakeFlashSector final : public FlashSector {
public:
    FakeFlashSector() { fill(0xFF); }
    std::size_t size() const override { return N; }
    Status read(std::size_t offset, std::uint8_t* out, std::size_t n) override {
        if (offset > N || n > N - offset) return Status::InvalidArgument;
        for (std::size_t i = 0; i < n; ++i) out[i] = bytes_[offset + i];
        return Status::Ok;
    }
    Status erase() override {
        ++erases_;
        if (fail_erase_) return Status::Timeout;
        fill(0xFF);
        return Status::Ok;
    }
    Status program(std::size_t offset, const std::uint8_t* data, std::size_t n) override {
        if (offset > N || n > N - offset || offset % 4 != 0 || n % 4 != 0) return Status::InvalidArgument;
        if (ignore_program_) return Status::Ok;  // like QEMU's flash: the write does not land
        for (std::size_t i = 0; i < n; ++i) {
            if (program_budget_ == 0) return Status::TransferError;  // power lost mid-write
            --program_budget_;
            bytes_[offset + i] = static_cast<std::uint8_t>(bytes_[offset + i] & data[i]);
        }
        return Status::Ok;
    }

    std::uint8_t* bytes() { return bytes_; }
    void fill(std::uint8_t v) {
        for (auto& b : bytes_) b = v;
    }
    void set_fail_erase(bool f) { fail_erase_ = f; }
    void set_ignore_program(bool f) { ignore_program_ = f; }
    // Only the next `n` bytes programmed land; the write then fails (a power cut).
    void set_program_budget(std::size_t n) { program_budget_ = n; }
    std::uint32_t erases() const { return erases_; }

private:
    std::uint8_t bytes_[N];
    bool fail_erase_ = false, ignore_program_ = false;
    std::size_t program_budget_ = static_cast<std::size_t>(-1);
    std::uint32_t erases_ = 0;
};

}  // namespace hal
