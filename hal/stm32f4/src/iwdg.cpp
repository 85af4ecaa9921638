#include "hal/stm32f4/iwdg.hpp"

#include "hal/stm32f4/regs.hpp"

namespace hal::stm32f4 {
using namespace reg;

void Iwdg::start(std::uint32_t timeout_ms) {
    // LSI ~32 kHz / 64 (PR 4) = 500 Hz: one reload count per 2 ms, 12-bit reload (max ~8 s).
    std::uint32_t reload = timeout_ms / 2u;
    if (reload < 1u) reload = 1u;
    if (reload > 0xFFFu) reload = 0xFFFu;
    at(iwdg::KR) = iwdg::KEY_UNLOCK;
    at(iwdg::PR) = 4;
    at(iwdg::RLR) = reload;
    at(iwdg::KR) = iwdg::KEY_RELOAD;
    at(iwdg::KR) = iwdg::KEY_START;
}

void Iwdg::kick() {
    at(iwdg::KR) = iwdg::KEY_RELOAD;
    ++kicks_;
}

}  // namespace hal::stm32f4
