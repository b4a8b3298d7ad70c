/* Private byte helpers: the library needs no libc at all (Debian's arm-none-eabi-gcc ships no
 * C library headers, and -ffreestanding guarantees only <stdint.h>, <stddef.h>, <stdbool.h>).
 * Note: the compiler may still emit memcpy/memset calls for large struct copies; every C runtime
 * the library is linked with (glibc, newlib, redlib of the MCUXpresso SDK) provides them. */
#ifndef STEWART_BYTES_H
#define STEWART_BYTES_H

#include <stddef.h>
#include <stdint.h>

static inline void stewart_copy_bytes(void *destination, const void *source, size_t count)
{
    uint8_t *to = (uint8_t *)destination;
    const uint8_t *from = (const uint8_t *)source;
    while (count-- > 0u) {
        *to++ = *from++;
    }
}

static inline void stewart_zero_bytes(void *destination, size_t count)
{
    uint8_t *to = (uint8_t *)destination;
    while (count-- > 0u) {
        *to++ = 0u;
    }
}

/* IEEE-754 binary32 bits of a float and back (union punning is defined in C99 TC3). */
static inline uint32_t stewart_f32_bits(float value)
{
    union {
        float f;
        uint32_t u;
    } pun;
    pun.f = value;
    return pun.u;
}

static inline float stewart_f32_from_bits(uint32_t bits)
{
    union {
        float f;
        uint32_t u;
    } pun;
    pun.u = bits;
    return pun.f;
}

#endif /* STEWART_BYTES_H */
