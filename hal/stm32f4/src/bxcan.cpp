#include "hal/stm32f4/bxcan.hpp"

#include "hal/stm32f4/gpio.hpp"
#include "hal/stm32f4/regs.hpp"

namespace hal::stm32f4 {
namespace {
using namespace reg;
constexpr std::uint32_t kBase = can::CAN1;
constexpr std::uint32_t kModeTimeout = 100'000;
constexpr std::uint8_t kCanAf = 9;
constexpr std::uint32_t kTqPerBit = 14;  // 1 sync + 11 (TS1) + 2 (TS2)

bool wait_inak(bool set) {
    for (std::uint32_t n = 0; n < kModeTimeout; ++n)
        if (((at(kBase + can::MSR) & can::MSR_INAK) != 0) == set) return true;
    return false;
}

std::uint32_t id_register(std::uint32_t id, bool extended, bool rtr) {
    std::uint32_t r = extended ? ((id & 0x1FFFFFFFu) << can::IR_EXID_SHIFT) | can::IR_IDE
                               : (id & 0x7FFu) << can::IR_STID_SHIFT;
    if (rtr) r |= can::IR_RTR;
    return r;
}

std::uint32_t pack(const std::uint8_t* d) {
    return static_cast<std::uint32_t>(d[0]) | (static_cast<std::uint32_t>(d[1]) << 8) |
           (static_cast<std::uint32_t>(d[2]) << 16) | (static_cast<std::uint32_t>(d[3]) << 24);
}
void unpack(std::uint32_t v, std::uint8_t* d) {
    for (int i = 0; i < 4; ++i) d[i] = static_cast<std::uint8_t>(v >> (8 * i));
}

constexpr std::uint32_t kAllRqcp = can::TSR_RQCP(0) | can::TSR_RQCP(1) | can::TSR_RQCP(2);

// The three transmit mailboxes as the queue sees them: TSR's empty flags read once per drain
// (a mailbox only empties by itself, so one that looked busy is at worst filled next time).
struct Mailboxes {
    std::uint32_t* sent;
    std::uint32_t empty = (at(kBase + can::TSR) >> 26) & 0x7u;  // TME0..2
    int empty_mailbox() const {
        for (unsigned mb = 0; mb < 3; ++mb)
            if ((empty & (1u << mb)) != 0) return static_cast<int>(mb);
        return -1;
    }
    void load(unsigned mb, const CanTxEntry& e) {
        at(kBase + can::TDTR(mb)) = e.dlc;
        at(kBase + can::TDLR(mb)) = pack(e.data);
        at(kBase + can::TDHR(mb)) = pack(e.data + 4);
        at(kBase + can::TIR(mb)) = id_register(e.id, e.extended, e.rtr) | can::IR_TXRQ;
        empty &= ~(1u << mb);
        ++*sent;
    }
};

// Interrupts off around the main loop's use of the queue (the CAN1_TX handler drains it too).
// Saves and restores PRIMASK; a few hundred cycles at most (three mailbox loads).
std::uint32_t irq_save() {
    std::uint32_t primask;
    __asm volatile("mrs %0, primask\n\tcpsid i" : "=r"(primask)::"memory");
    return primask;
}
void irq_restore(std::uint32_t primask) { __asm volatile("msr primask, %0" ::"r"(primask) : "memory"); }

BxCan1* g_tx_owner = nullptr;  // the instance the CAN1_TX interrupt serves
CanTxQueue<BxCan1::kTxQueueDepth> g_tx_queue;  // .bss
}  // namespace

Status BxCan1::init(std::uint32_t pclk1_hz, std::uint32_t bitrate) {
    ready_ = false;
    at(rcc::APB1ENR) |= rcc::APB1ENR_CAN1;
    gpio_configure(Pin{1, 8}, PinMode::Alternate, PinSpeed::VeryHigh, kCanAf);
    gpio_configure(Pin{1, 9}, PinMode::Alternate, PinSpeed::VeryHigh, kCanAf);
    if (bitrate == 0 || pclk1_hz % (bitrate * kTqPerBit) != 0) return Status::InvalidArgument;
    const std::uint32_t brp = pclk1_hz / (bitrate * kTqPerBit);
    if (brp < 1 || brp > 1024) return Status::InvalidArgument;

    at(kBase + can::MCR) = (at(kBase + can::MCR) & ~can::MCR_SLEEP) | can::MCR_INRQ;
    if (!wait_inak(true)) return Status::Timeout;
    at(kBase + can::MCR) = can::MCR_INRQ | can::MCR_TXFP | can::MCR_ABOM;
    at(kBase + can::BTR) = can::btr(brp, 11, 2, 1);
    const Status f = set_filters(nullptr, 0);
    if (f != Status::Ok) return f;
    at(kBase + can::MCR) &= ~can::MCR_INRQ;
    if (!wait_inak(false)) return Status::Timeout;  // needs 11 recessive bits on the bus
    g_tx_owner = this;
    at(kBase + can::TSR) = kAllRqcp;
    at(kBase + can::IER) = can::IER_TMEIE;
    at(nvic::ISER(can::kIrqCan1Tx)) = 1u << (can::kIrqCan1Tx % 32u);
    ready_ = true;
    return Status::Ok;
}

Status BxCan1::set_filters(const CanFilter* filters, std::size_t n) {
    if (n > can::kFilterBanks || (n > 0 && filters == nullptr)) return Status::InvalidArgument;
    at(kBase + can::FMR) |= can::FMR_FINIT;
    at(kBase + can::FA1R) = 0;
    at(kBase + can::FM1R) = 0;                       // mask mode
    at(kBase + can::FS1R) = (1u << can::kFilterBanks) - 1u;  // 32-bit scale
    at(kBase + can::FFA1R) = 0;                      // all to FIFO 0
    std::uint32_t active = 0;
    if (n == 0) {  // accept everything: one bank, mask 0
        at(kBase + can::FR1(0)) = 0;
        at(kBase + can::FR2(0)) = 0;
        active = 1;
    }
    for (std::size_t i = 0; i < n; ++i) {
        const auto bank = static_cast<unsigned>(i);
        // The IDE bit takes part in the comparison, so standard and extended never mix.
        at(kBase + can::FR1(bank)) = id_register(filters[i].id, filters[i].extended, false);
        at(kBase + can::FR2(bank)) = id_register(filters[i].mask, filters[i].extended, false) | can::IR_IDE;
        active |= 1u << bank;
    }
    at(kBase + can::FA1R) = active;
    at(kBase + can::FMR) &= ~can::FMR_FINIT;
    return Status::Ok;
}

Status BxCan1::send(const CanFrame& frame) {
    if (!ready_) return Status::NotSupported;
    if (frame.dlc > 8) return Status::InvalidArgument;
    if ((at(kBase + can::ESR) & can::ESR_BOFF) != 0) {
        ++counters_.bus_off;
        return Status::TransferError;
    }
    const std::uint32_t primask = irq_save();
    const bool queued = g_tx_queue.push(frame);
    load_mailboxes();
    irq_restore(primask);
    if (!queued) {
        ++counters_.tx_full;
        return Status::WouldBlock;
    }
    return Status::Ok;
}

__attribute__((noinline)) void BxCan1::load_mailboxes() {
    Mailboxes mb{&counters_.sent};
    g_tx_queue.drain(mb);
}

const CanTxQueueCounters& BxCan1::tx_queue() const { return g_tx_queue.counters(); }

void BxCan1::on_tx_interrupt() {
    at(kBase + can::TSR) = kAllRqcp;  // the level source of the interrupt
    load_mailboxes();
}

Status BxCan1::receive(CanFrame& frame) {
    if (!ready_) return Status::NotSupported;
    const std::uint32_t rf = at(kBase + can::RF0R);
    if ((rf & can::RF0R_FOVR) != 0) {
        ++counters_.rx_overruns;
        at(kBase + can::RF0R) = can::RF0R_FOVR;  // write 1 to clear
    }
    if ((rf & can::RF0R_FMP_MASK) == 0) return Status::WouldBlock;
    const std::uint32_t ir = at(kBase + can::RI0R);
    frame.extended = (ir & can::IR_IDE) != 0;
    frame.rtr = (ir & can::IR_RTR) != 0;
    frame.id = frame.extended ? (ir >> can::IR_EXID_SHIFT) & 0x1FFFFFFFu : (ir >> can::IR_STID_SHIFT) & 0x7FFu;
    const std::uint32_t dlc = at(kBase + can::RDT0R) & 0xFu;
    frame.dlc = static_cast<std::uint8_t>(dlc > 8 ? 8 : dlc);
    unpack(at(kBase + can::RDL0R), frame.data);
    unpack(at(kBase + can::RDH0R), frame.data + 4);
    frame.timestamp_us = 0;
    at(kBase + can::RF0R) = can::RF0R_RFOM;  // release the mailbox
    return Status::Ok;
}

}  // namespace hal::stm32f4

extern "C" void CAN1_TX_IRQHandler() {
    // Enabled only by init(), after it named the owner.
    if (hal::stm32f4::g_tx_owner != nullptr) hal::stm32f4::g_tx_owner->on_tx_interrupt();
}
