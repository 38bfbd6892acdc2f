/* kc_memory.h -- the allocator the model's storage comes from: the FMI callbacks allocateMemory and
 * freeMemory that fmi2Instantiate receives (a test passes calloc and free). */
#ifndef KC_MEMORY_H
#define KC_MEMORY_H

#include <stddef.h>

typedef struct KcMemory {
    void *(*alloc)(size_t nobj, size_t size); /* nobj * size bytes, zeroed (calloc), or null when out of memory */
    void (*release)(void *obj);
} KcMemory;

#endif
