/* Stack high-water mark of the Cortex-M4F image: start-up paints the stack with a pattern,
 * this reads how much of it was ever used. C and C++; implemented in startup.c. */
#ifndef HHV_PORT_CORTEX_M4F_STACK_USAGE_H
#define HHV_PORT_CORTEX_M4F_STACK_USAGE_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Bytes of the stack written since reset (its high-water mark), from the top of the stack
 * down to the lowest word that no longer holds the paint pattern. Costs one scan of the
 * unused part of the stack (at most HHV_STACK_BYTES / 4 word reads). */
uint32_t hhv_stack_used_bytes(void);

/* Size of the stack in bytes (HHV_STACK_BYTES of the linker script). Costs O(1). */
uint32_t hhv_stack_size_bytes(void);

#ifdef __cplusplus
}
#endif

#endif /* HHV_PORT_CORTEX_M4F_STACK_USAGE_H */
