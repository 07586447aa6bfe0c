/* Bare-metal start-up for the MPS2 boards: vector table, FPU on, .data and .bss set up,
 * main(), exit through semihosting SYS_EXIT_EXTENDED (QEMU's exit status is main's). A
 * fault exits with status 101. */
#include <stdint.h>
#include <string.h>

int main(void);
void platform_exit(int code);

extern uint32_t __data_start, __data_end, __data_load, __bss_start, __bss_end, __stack_top;

void reset_handler(void);
static void fault_handler(void) { platform_exit(101); }

__attribute__((section(".vector_table"), used)) static void (*const vector_table[16])(void) = {
    (void (*)(void))(&__stack_top),
    reset_handler,
    fault_handler, /* NMI */
    fault_handler, /* HardFault */
    fault_handler, /* MemManage */
    fault_handler, /* BusFault */
    fault_handler, /* UsageFault */
    0, 0, 0, 0,
    fault_handler, /* SVCall */
    fault_handler, /* DebugMonitor */
    0,
    fault_handler, /* PendSV */
    fault_handler, /* SysTick */
};

void reset_handler(void) {
  volatile uint32_t *cpacr = (volatile uint32_t *)0xE000ED88u;
  /* CP10 and CP11 full access: the FPU, before any floating-point instruction. */
  *cpacr |= 0xFu << 20;
  __asm__ volatile("dsb\n\tisb" ::: "memory");
  memcpy(&__data_start, &__data_load, (size_t)((char *)&__data_end - (char *)&__data_start));
  memset(&__bss_start, 0, (size_t)((char *)&__bss_end - (char *)&__bss_start));
  platform_exit(main());
}
