/* What the S2 loop needs from its target: print a line, count instructions, exit. */
#ifndef AHPF_EXAMPLE_PLATFORM_H
#define AHPF_EXAMPLE_PLATFORM_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Prints a NUL-terminated string as is. */
void platform_print(const char *s);
/* A counter of executed instructions (0 where the target has none). */
uint64_t platform_instructions(void);
/* Whether platform_instructions counts. */
int platform_counts_instructions(void);

#ifdef __cplusplus
}
#endif

#endif
