// Reset and vector table of the STM32F405 (ARMv7-M: initial SP, 15 system exceptions, 82 IRQs).
// Reset_Handler enables the FPU before any compiled code can touch a float register, then
// copies .data, zeroes .bss/.ccmbss, paints the stack, runs the static constructors and main.
#include "board/stm32f405_regs.hpp"

#include <cstddef>
#include <cstdint>

extern "C" {
extern std::uint32_t _sidata, _sdata, _edata, _sbss, _ebss, _sccmbss, _eccmbss, _sstack, _estack;
extern void (*__preinit_array_start[])();
extern void (*__preinit_array_end[])();
extern void (*__init_array_start[])();
extern void (*__init_array_end[])();

int main();
void Reset_Handler();
[[noreturn]] void insole_reset_continue();
void Default_Handler();

#define INSOLE_WEAK_HANDLER(name) void name() __attribute__((weak, alias("Default_Handler")));
INSOLE_WEAK_HANDLER(NMI_Handler)
INSOLE_WEAK_HANDLER(HardFault_Handler)
INSOLE_WEAK_HANDLER(MemManage_Handler)
INSOLE_WEAK_HANDLER(BusFault_Handler)
INSOLE_WEAK_HANDLER(UsageFault_Handler)
INSOLE_WEAK_HANDLER(SVC_Handler)
INSOLE_WEAK_HANDLER(DebugMon_Handler)
INSOLE_WEAK_HANDLER(PendSV_Handler)
INSOLE_WEAK_HANDLER(SysTick_Handler)
INSOLE_WEAK_HANDLER(SPI1_IRQHandler)
INSOLE_WEAK_HANDLER(TIM2_IRQHandler)
INSOLE_WEAK_HANDLER(USART1_IRQHandler)
INSOLE_WEAK_HANDLER(CAN1_TX_IRQHandler)
INSOLE_WEAK_HANDLER(CAN1_RX0_IRQHandler)
INSOLE_WEAK_HANDLER(DMA2_Stream0_IRQHandler)
INSOLE_WEAK_HANDLER(DMA2_Stream3_IRQHandler)
#undef INSOLE_WEAK_HANDLER
}

namespace {
constexpr std::size_t kIrqCount = 82;  // STM32F405/407 position 0..81
constexpr std::uint32_t kStackPaint = 0xC5AC5AC5u;
using Handler = void (*)();

struct VectorTable {
    std::uint32_t* initial_sp;
    Handler system[15];
    Handler irq[kIrqCount];
};

constexpr VectorTable make_table() {
    VectorTable t{&_estack,
                  {Reset_Handler, NMI_Handler, HardFault_Handler, MemManage_Handler,
                   BusFault_Handler, UsageFault_Handler, nullptr, nullptr, nullptr, nullptr,
                   SVC_Handler, DebugMon_Handler, nullptr, PendSV_Handler, SysTick_Handler},
                  {}};
    for (std::size_t i = 0; i < kIrqCount; ++i) t.irq[i] = Default_Handler;
    t.irq[19] = CAN1_TX_IRQHandler;
    t.irq[20] = CAN1_RX0_IRQHandler;
    t.irq[28] = TIM2_IRQHandler;
    t.irq[37] = USART1_IRQHandler;
    t.irq[35] = SPI1_IRQHandler;
    t.irq[56] = DMA2_Stream0_IRQHandler;
    t.irq[59] = DMA2_Stream3_IRQHandler;
    return t;
}
}  // namespace

extern "C" __attribute__((section(".isr_vector"), used)) const VectorTable g_vector_table =
    make_table();

// Naked: no prologue, so nothing runs before CP10/CP11 are enabled.
extern "C" __attribute__((naked, noreturn)) void Reset_Handler() {
    __asm volatile(
        "ldr r0, =0xE000ED88\n"  // SCB->CPACR
        "ldr r1, [r0]\n"
        "orr r1, r1, #(0xF << 20)\n"
        "str r1, [r0]\n"
        "dsb\n"
        "isb\n"
        "b insole_reset_continue\n");
}

extern "C" __attribute__((used, noreturn)) void insole_reset_continue() {
    const std::uint32_t* src = &_sidata;
    for (std::uint32_t* dst = &_sdata; dst < &_edata;) *dst++ = *src++;
    for (std::uint32_t* dst = &_sbss; dst < &_ebss;) *dst++ = 0;
    for (std::uint32_t* dst = &_sccmbss; dst < &_eccmbss;) *dst++ = 0;
    // Paint the unused stack below the current frame for the high-water mark.
    std::uint32_t sp;
    __asm volatile("mov %0, sp" : "=r"(sp));
    for (volatile std::uint32_t* p = &_sstack; reinterpret_cast<std::uintptr_t>(p) + 64u < sp; ++p)
        *p = kStackPaint;

    board::reg::at(board::reg::scb::VTOR) = reinterpret_cast<std::uint32_t>(&g_vector_table);
    for (auto f = __preinit_array_start; f < __preinit_array_end; ++f) (*f)();
    for (auto f = __init_array_start; f < __init_array_end; ++f) (*f)();
    main();
    for (;;) __asm volatile("wfi");
}

extern "C" void Default_Handler() {
    for (;;) __asm volatile("bkpt 0");
}

namespace board {
std::uint32_t stack_size_bytes() {
    return static_cast<std::uint32_t>(reinterpret_cast<std::uintptr_t>(&_estack) -
                                      reinterpret_cast<std::uintptr_t>(&_sstack));
}
std::uint32_t stack_used_bytes() {
    const volatile std::uint32_t* p = &_sstack;
    while (p < &_estack && *p == kStackPaint) ++p;
    return static_cast<std::uint32_t>(reinterpret_cast<std::uintptr_t>(&_estack) -
                                      reinterpret_cast<std::uintptr_t>(p));
}
}  // namespace board

// C++ runtime without a heap: nothing here allocates. A pure virtual call or a delete through a
// virtual destructor is a bug on this target and stops the core.
extern "C" void __cxa_pure_virtual() { Default_Handler(); }
void operator delete(void*) noexcept { Default_Handler(); }
void operator delete(void*, std::size_t) noexcept { Default_Handler(); }
