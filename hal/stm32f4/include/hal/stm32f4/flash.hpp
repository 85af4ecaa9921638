// The STM32F405's last flash sector (sector 11, 128 KB at 0x080E_0000, RM0090 section 3) as the
// board's config sector. The linker script keeps the image out of it (memory.ld: FLASH 896K).
// Erase and program by the flash interface registers (RM0090 3.9), 32-bit parallelism (needs
// VDD 2.7-3.6 V), blocking with a bounded wait on BSY.
#pragma once

#include "hal/flash.hpp"

namespace hal::stm32f4 {

class ConfigFlashSector final : public FlashSector {
public:
    static constexpr std::uint32_t kBase = 0x080E0000u;
    static constexpr std::size_t kSize = 128u * 1024u;
    static constexpr std::uint32_t kSectorNumber = 11;

    std::size_t size() const override { return kSize; }
    Status read(std::size_t offset, std::uint8_t* out, std::size_t n) override;
    Status erase() override;
    Status program(std::size_t offset, const std::uint8_t* data, std::size_t n) override;
    // Last FLASH_SR error bits seen (PGSERR, PGPERR, PGAERR, WRPERR), 0 when none.
    std::uint32_t last_error() const { return last_error_; }

private:
    bool unlock();
    void lock();
    Status wait_idle(std::uint32_t spins);

    std::uint32_t last_error_ = 0;
};

}  // namespace hal::stm32f4
