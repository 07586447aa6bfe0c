/* The Cortex-M platform under QEMU: semihosting output and exit, instructions from SysTick.
 *
 * QEMU has no timing model; with -icount shift=0 every guest instruction advances virtual
 * time by 1 ns, and the 25 MHz SysTick of the MPS2 boards ticks once per 40 instructions
 * (as mcu/ measures the Rust loop). */
#include <stdint.h>

#include "../platform.h"

#define SYS_WRITE0 0x04u
#define SYS_EXIT_EXTENDED 0x20u
#define ADP_STOPPED_APPLICATION_EXIT 0x20026u
#define INSTRUCTIONS_PER_TICK 40u

#define SYST_CSR (*(volatile uint32_t *)0xE000E010u)
#define SYST_RVR (*(volatile uint32_t *)0xE000E014u)
#define SYST_CVR (*(volatile uint32_t *)0xE000E018u)

static uint32_t semihost(uint32_t op, const void *arg) {
  register uint32_t r0 __asm__("r0") = op;
  register const void *r1 __asm__("r1") = arg;
  __asm__ volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
  return r0;
}

void platform_print(const char *s) { (void)semihost(SYS_WRITE0, s); }

void platform_exit(int code) {
  uint32_t block[2] = {ADP_STOPPED_APPLICATION_EXIT, (uint32_t)code};
  (void)semihost(SYS_EXIT_EXTENDED, block);
  for (;;) {
  }
}

static uint64_t ticks;
static uint32_t last;
static int started;

/* SysTick counts down from its 24-bit reload; the elapsed ticks are accumulated between
 * reads (reads are far less than one wrap, 671 M instructions, apart). */
uint64_t platform_instructions(void) {
  uint32_t now;
  if (!started) {
    SYST_RVR = 0x00FFFFFFu;
    SYST_CVR = 0;
    SYST_CSR = 5u; /* enable, core clock, no interrupt */
    started = 1;
    last = SYST_CVR;
  }
  now = SYST_CVR;
  ticks += (uint64_t)((last - now) & 0x00FFFFFFu);
  last = now;
  return ticks * INSTRUCTIONS_PER_TICK;
}

int platform_counts_instructions(void) { return 1; }
