// USART (RM0090 section 30) and its GPIO alternate function (section 8).
#include "board/usart.hpp"

#include "board/board.hpp"
#include "board/stm32f405_regs.hpp"
#include "hal/stm32f4/gpio.hpp"

namespace {
namespace usart = hal::stm32f4::reg::usart;
namespace nvic = hal::stm32f4::reg::nvic;
}  // namespace

namespace board {
namespace {
using namespace reg;

// A USART pin in its alternate function (the GPIO helper enables the port clock).
void pin_af(std::uint8_t port, std::uint8_t pin, std::uint8_t af) {
    hal::stm32f4::gpio_configure(hal::stm32f4::Pin{port, pin}, hal::stm32f4::PinMode::Alternate,
                                 hal::stm32f4::PinSpeed::VeryHigh, af);
}

// RX ring of USART1, written by the interrupt, read by the main loop (single producer, single
// consumer: head only written here, tail only in get_buffered).
constexpr std::uint32_t kRxRing = 256;
volatile std::uint8_t g_rx_ring[kRxRing];
volatile std::uint32_t g_rx_head = 0, g_rx_tail = 0, g_rx_overflows = 0, g_rx_irq_errors = 0;
}  // namespace

std::uint32_t apb2_hz() { return sysclk_hz() == kSysclkHz ? kSysclkHz / 2 : sysclk_hz(); }
std::uint32_t apb1_hz() { return sysclk_hz() == kSysclkHz ? kSysclkHz / 4 : sysclk_hz(); }

void Usart::init(UsartPort port, std::uint32_t baud, std::uint32_t pclk_hz) {
    if (port == UsartPort::Usart1) {
        base_ = usart::USART1;
        at(rcc::APB2ENR) |= usart::APB2ENR_USART1;
        pin_af(0, 9, usart::kAf7);
        pin_af(0, 10, usart::kAf7);
    } else {
        base_ = usart::USART2;
        at(rcc::APB1ENR) |= usart::APB1ENR_USART2;
        pin_af(0, 2, usart::kAf7);
        pin_af(0, 3, usart::kAf7);
    }
    // Oversampling by 16: BRR = f_pclk / baud (mantissa in [15:4], fraction in [3:0]), rounded.
    const std::uint32_t brr = (pclk_hz + baud / 2) / baud;
    actual_baud_ = brr ? pclk_hz / brr : 0;
    at(base_ + usart::CR1) = 0;
    at(base_ + usart::BRR) = brr;
    at(base_ + usart::CR2) = 0;  // 1 stop bit
    at(base_ + usart::CR3) = 0;  // no flow control, no DMA
    at(base_ + usart::CR1) = usart::CR1_UE | usart::CR1_TE | usart::CR1_RE;  // 8 data bits, no parity
}

void Usart::enable_rx_interrupt() {
    if (base_ != usart::USART1) return;
    at(base_ + usart::CR1) |= usart::CR1_RXNEIE;
    at(nvic::ISER(usart::kIrqUsart1)) = 1u << (usart::kIrqUsart1 % 32u);
}

bool Usart::get_buffered(std::uint8_t& b) {
    const std::uint32_t tail = g_rx_tail;
    if (tail == g_rx_head) return false;
    b = g_rx_ring[tail % kRxRing];
    g_rx_tail = tail + 1u;
    return true;
}

std::uint32_t Usart::rx_ring_overflows() const { return g_rx_overflows; }
std::uint32_t Usart::rx_errors() const { return rx_errors_ + g_rx_irq_errors; }

bool Usart::tx_ready() const { return (at(base_ + usart::SR) & usart::SR_TXE) != 0; }

void Usart::put(std::uint8_t b) { at(base_ + usart::DR) = b; }

bool Usart::get(std::uint8_t& b) {
    const std::uint32_t sr = at(base_ + usart::SR);
    if (sr & (usart::SR_ORE | usart::SR_FE | usart::SR_NF | usart::SR_PE)) ++rx_errors_;  // cleared by the DR read
    if (!(sr & usart::SR_RXNE)) {
        if (sr & usart::SR_ORE) {
            const std::uint32_t discard = at(base_ + usart::DR);  // SR then DR read clears ORE
            (void)discard;
        }
        return false;
    }
    b = static_cast<std::uint8_t>(at(base_ + usart::DR));
    return true;
}

}  // namespace board

extern "C" void USART1_IRQHandler() {
    using namespace board::reg;
    const std::uint32_t base = usart::USART1;
    const std::uint32_t sr = at(base + usart::SR);
    if (sr & (usart::SR_ORE | usart::SR_FE | usart::SR_NF | usart::SR_PE)) board::g_rx_irq_errors = board::g_rx_irq_errors + 1u;
    // The DR read after the SR read clears RXNE and ORE alike.
    const auto b = static_cast<std::uint8_t>(at(base + usart::DR));
    if (!(sr & usart::SR_RXNE)) return;
    const std::uint32_t head = board::g_rx_head;
    if (head - board::g_rx_tail >= board::kRxRing) {
        board::g_rx_overflows = board::g_rx_overflows + 1u;
        return;
    }
    board::g_rx_ring[head % board::kRxRing] = b;
    board::g_rx_head = head + 1u;
}
