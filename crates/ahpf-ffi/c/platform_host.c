/* The host platform: stdout, no instruction counter (use callgrind on the host). */
#include <stdio.h>

#include "platform.h"

void platform_print(const char *s) { fputs(s, stdout); }
uint64_t platform_instructions(void) { return 0; }
int platform_counts_instructions(void) { return 0; }
