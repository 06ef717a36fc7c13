/* Self-test image of the port (startup.c, mps2_an386.ld): checks what start-up promises — .data,
 * .bss, constructors, the FPU, exit status, fault exits, stack overflow — one case per run. */
#include <stdint.h>
#include <string.h>

#include "semihosting.h"
#include "stack_usage.h"

static volatile uint32_t initialised_word = 0x12345678u; /* .data */
static volatile uint32_t zeroed_words[16];               /* .bss */
static volatile int constructor_ran = 0;

__attribute__((constructor)) static void note_constructor(void) { constructor_ran = 1; }

/* Reads a decimal argument; returns -1 when it is not one. */
static int parse_count(const char* text) {
  int value = 0;
  if (text == NULL || *text == '\0') return -1;
  for (; *text != '\0'; ++text) {
    if (*text < '0' || *text > '9' || value > 100000) return -1;
    value = value * 10 + (*text - '0');
  }
  return value;
}

/* Recursion with 512-byte frames; returns the sum 0 + 1 + ... + n. */
static int __attribute__((noinline)) deep(int n) {
  volatile char frame[512];
  frame[0] = (char)n;
  frame[511] = (char)n;
  return n == 0 ? 0 : deep(n - 1) + n + (frame[0] - frame[511]);
}

/* Cases: init | float | exit N | recurse N | udf | stack. Returns the case's status. */
int main(int argc, char** argv) {
  const char* what = argc > 1 ? argv[1] : "";
  const int count = argc > 2 ? parse_count(argv[2]) : -1;
  if (strcmp(what, "init") == 0) {  /* 0 when .data, .bss and constructors are right */
    int bad = initialised_word != 0x12345678u;
    for (int i = 0; i < 16; ++i) bad |= zeroed_words[i] != 0u;
    return bad | (constructor_ran ? 0 : 2);
  }
  if (strcmp(what, "float") == 0) {  /* faults (131) unless start-up enabled the FPU */
    volatile float x = 1.5f;
    volatile float y = x * x + 0.75f;
    return y == 3.0f ? 0 : 1;
  }
  if (strcmp(what, "exit") == 0 && count >= 0) return count;
  if (strcmp(what, "recurse") == 0 && count >= 0) return deep(count) & 0xFF;
  if (strcmp(what, "udf") == 0) {
    __asm__ volatile("udf #0");
    return 1;
  }
  if (strcmp(what, "stack") == 0) {  /* prints the high-water mark; 0 if it is plausible */
    const uint32_t used = hhv_stack_used_bytes();
    return used > 0u && used < hhv_stack_size_bytes() ? 0 : 1;
  }
  hhv_semihosting_write0("usage: port_selftest init|float|exit N|recurse N|udf|stack\n");
  return 2;
}
