/*
 * Bare-metal link check for the Cortex-M33 build: links libstewart.a with libgcc only (no C
 * library: -nostdlib), which proves the library needs nothing beyond the compiler's runtime and
 * memcpy (emitted by GCC for struct copies; provided here as any C runtime does). Not run — the
 * QEMU/board firmwares run the code; this only resolves every symbol.
 */
#include "stewart_session.h"

void *memcpy(void *destination, const void *source, size_t count);
void *memcpy(void *destination, const void *source, size_t count)
{
    uint8_t *to = (uint8_t *)destination;
    const uint8_t *from = (const uint8_t *)source;
    while (count-- > 0u) {
        *to++ = *from++;
    }
    return destination;
}

void *memset(void *destination, int value, size_t count);
void *memset(void *destination, int value, size_t count)
{
    uint8_t *to = (uint8_t *)destination;
    while (count-- > 0u) {
        *to++ = (uint8_t)value;
    }
    return destination;
}

static stewart_session session;
static stewart_decoder decoder;
static stewart_message message;
static stewart_message reply;
volatile uint8_t uart_data;
volatile size_t sent;

void _start(void);
void _start(void)
{
    stewart_session_init(&session);
    stewart_decoder_init(&decoder);
    for (;;) {
        stewart_decode_error error;
        bool answer = false;
        switch (stewart_decoder_feed(&decoder, uart_data, &message, &error)) {
        case STEWART_FEED_MESSAGE:
            answer = stewart_session_handle(&session, &message, NULL, NULL, &reply);
            break;
        case STEWART_FEED_ERROR:
            answer = stewart_session_handle_decode_error(&session, &error, &reply);
            break;
        default:
            break;
        }
        if (answer) {
            uint8_t frame[STEWART_MAX_FRAME_BYTES];
            size_t len = 0;
            if (stewart_encode_frame(&reply, frame, sizeof frame, &len) == STEWART_ENCODE_OK) {
                sent = len;
            }
        }
    }
}
