/* Shared helpers of the control laws: finiteness test and configuration-error text. */
#include "stewart_control.h"

#include "stewart_bytes.h"

bool stewart_is_finite_f32(float value)
{
    const uint32_t bits = stewart_f32_bits(value);
    return (bits & 0x7F800000u) != 0x7F800000u;
}

/* Appends `text` to out[*len..capacity), cutting at the capacity. */
static void append_text(uint8_t *out, size_t capacity, size_t *len, const char *text)
{
    while (*text != '\0' && *len < capacity) {
        out[(*len)++] = (uint8_t)*text++;
    }
}

static void append_unsigned(uint8_t *out, size_t capacity, size_t *len, unsigned value)
{
    char digits[12];
    size_t count = 0;
    do {
        digits[count++] = (char)('0' + value % 10u);
        value /= 10u;
    } while (value != 0u && count < sizeof digits);
    while (count > 0u && *len < capacity) {
        out[(*len)++] = (uint8_t)digits[--count];
    }
}

size_t stewart_config_error_format(const stewart_config_error *error, uint8_t *out,
                                   size_t capacity)
{
    size_t len = 0;
    append_text(out, capacity, &len, "`");
    append_text(out, capacity, &len, error->field != NULL ? error->field : "?");
    append_text(out, capacity, &len, "`");
    if (error->index >= 0) {
        append_text(out, capacity, &len, " (entry ");
        append_unsigned(out, capacity, &len, (unsigned)error->index);
        append_text(out, capacity, &len, ")");
    }
    append_text(out, capacity, &len, ": ");
    append_text(out, capacity, &len, error->requirement != NULL ? error->requirement : "invalid");
    return len;
}
