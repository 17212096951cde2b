/* Minimal Cortex-M4F start-up for the PIL firmware (not part of the exported library): the vector
   table, and a reset handler that enables the FPU (CPACR: CP10, CP11 full access), copies .data
   from flash, clears .bss, opens newlib's semihosting stdio (librdimon) and calls main. newlib's
   own rdimon crt0 is not used: it hangs on QEMU's netduinoplus2. */
#include <stdint.h>
#include <stdlib.h>

extern int main(void);
extern void initialise_monitor_handles(void);
extern uint32_t _sidata, _sdata, _edata, _sbss, _ebss, _estack;

void Reset_Handler(void);
void Default_Handler(void);

#define CPACR (*(volatile uint32_t *)0xE000ED88u)

__attribute__((section(".isr_vector"), used)) static void (*const vectors[16])(void) = {
    (void (*)(void))(&_estack), Reset_Handler, Default_Handler, Default_Handler, Default_Handler,
    Default_Handler, Default_Handler, 0, 0, 0, 0, Default_Handler, Default_Handler, 0, Default_Handler,
    Default_Handler,
};

void Reset_Handler(void)
{
    uint32_t *src = &_sidata;
    uint32_t *dst = &_sdata;
    CPACR |= (0xFu << 20);
    __asm volatile("dsb\n\tisb" ::: "memory");
    while (dst < &_edata) {
        *dst++ = *src++;
    }
    for (dst = &_sbss; dst < &_ebss; ++dst) {
        *dst = 0u;
    }
    initialise_monitor_handles();
    exit(main());
}

void Default_Handler(void)
{
    exit(3);  /* a fault: leave QEMU with a code the host reads */
}

void _init(void) {}
void _fini(void) {}
