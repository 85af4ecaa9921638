#include "hal/stm32f4/flash.hpp"

#include "hal/stm32f4/regs.hpp"

namespace hal::stm32f4 {
using namespace reg;

namespace {
// A sector erase is 1-2 s (RM0090 / datasheet tERASE128KB up to 4 s at x32): the bound is loose
// on purpose; a word program is 16 us.
constexpr std::uint32_t kEraseSpins = 400'000'000u;
constexpr std::uint32_t kProgramSpins = 100'000u;
}  // namespace

bool ConfigFlashSector::unlock() {
    if ((at(flash::CR) & flash::CR_LOCK) != 0) {
        at(flash::KEYR) = flash::KEY1;
        at(flash::KEYR) = flash::KEY2;
    }
    return (at(flash::CR) & flash::CR_LOCK) == 0;
}

void ConfigFlashSector::lock() { at(flash::CR) = flash::CR_LOCK; }

Status ConfigFlashSector::wait_idle(std::uint32_t spins) {
    while ((at(flash::SR) & flash::SR_BSY) != 0)
        if (spins-- == 0) return Status::Timeout;
    const std::uint32_t err = at(flash::SR) & flash::SR_ERRORS;
    if (err != 0) {
        last_error_ = err;
        at(flash::SR) = err | flash::SR_EOP;  // write 1 to clear
        return Status::TransferError;
    }
    return Status::Ok;
}

Status ConfigFlashSector::read(std::size_t offset, std::uint8_t* out, std::size_t n) {
    if (offset > kSize || n > kSize - offset) return Status::InvalidArgument;
    const auto* p = reinterpret_cast<const volatile std::uint8_t*>(static_cast<std::uintptr_t>(kBase + offset));
    for (std::size_t i = 0; i < n; ++i) out[i] = p[i];
    return Status::Ok;
}

Status ConfigFlashSector::erase() {
    if (!unlock()) return Status::NotSupported;
    Status st = wait_idle(kProgramSpins);
    if (st == Status::Ok) {
        at(flash::CR) = flash::CR_SER | flash::CR_SNB(kSectorNumber) | flash::CR_PSIZE_X32;
        at(flash::CR) = flash::CR_SER | flash::CR_SNB(kSectorNumber) | flash::CR_PSIZE_X32 | flash::CR_STRT;
        st = wait_idle(kEraseSpins);
    }
    lock();
    return st;
}

Status ConfigFlashSector::program(std::size_t offset, const std::uint8_t* data, std::size_t n) {
    if (offset > kSize || n > kSize - offset || offset % 4 != 0 || n % 4 != 0) return Status::InvalidArgument;
    if (!unlock()) return Status::NotSupported;
    Status st = wait_idle(kProgramSpins);
    at(flash::CR) = flash::CR_PG | flash::CR_PSIZE_X32;
    for (std::size_t i = 0; i < n && st == Status::Ok; i += 4) {
        const std::uint32_t w = static_cast<std::uint32_t>(data[i]) | (static_cast<std::uint32_t>(data[i + 1]) << 8) |
                                (static_cast<std::uint32_t>(data[i + 2]) << 16) |
                                (static_cast<std::uint32_t>(data[i + 3]) << 24);
        at(kBase + static_cast<std::uint32_t>(offset + i)) = w;
        st = wait_idle(kProgramSpins);
    }
    lock();
    return st;
}

}  // namespace hal::stm32f4
