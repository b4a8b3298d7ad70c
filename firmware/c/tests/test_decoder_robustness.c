/*
 * Decoder robustness (run under -fsanitize=address,undefined): random and mutated byte streams
 * never crash or overrun, the decoder always resynchronises on the next 0x00, and no single-bit
 * error in a loop frame is ever accepted as a message.
 */
#include "check.h"
#include "stewart_protocol.h"

#include <stdlib.h>

/* xorshift32: deterministic, seedable. */
static uint32_t rng_state = 0x12345678u;
static uint32_t next_random(void)
{
    rng_state ^= rng_state << 13;
    rng_state ^= rng_state >> 17;
    rng_state ^= rng_state << 5;
    return rng_state;
}

static stewart_message sample_message(uint16_t sequence)
{
    stewart_message m;
    size_t i;
    memset(&m, 0, sizeof m);
    m.type = STEWART_MSG_PLANT_SAMPLE;
    m.body.plant_sample.sequence = sequence;
    m.body.plant_sample.time_us = 6667u * sequence;
    for (i = 0; i < STEWART_LEG_COUNT; i++) {
        m.body.plant_sample.measured_leg_um[i] = 250000 + (int32_t)(i * 1234u) - sequence;
        m.body.plant_sample.reference_leg_um[i] = 250000 - (int32_t)i;
    }
    return m;
}

static stewart_message command_message(void)
{
    stewart_message m;
    memset(&m, 0, sizeof m);
    m.type = STEWART_MSG_COMMAND;
    m.body.command.sequence = 7;
    m.body.command.voltage_mv[0] = 1000;
    m.body.command.voltage_mv[3] = -12000;
    m.body.command.compute_time_us = 42;
    return m;
}

static size_t encode(const stewart_message *m, uint8_t *frame)
{
    size_t len = 0;
    CHECK_INT(stewart_encode_frame(m, frame, STEWART_MAX_FRAME_BYTES, &len), STEWART_ENCODE_OK);
    return len;
}

/* Feeds `len` bytes; counts messages and errors; checks the decoder's invariants per byte. */
static void feed_all(stewart_decoder *decoder, const uint8_t *bytes, size_t len, int *messages,
                     int *errors, stewart_message *last)
{
    size_t i;
    for (i = 0; i < len; i++) {
        stewart_decode_error error;
        const stewart_feed_result result = stewart_decoder_feed(decoder, bytes[i], last, &error);
        if (decoder->len > sizeof decoder->buffer) {
            check_failures++;
            fprintf(stderr, "decoder length %zu beyond its buffer\n", decoder->len);
            return;
        }
        if (result == STEWART_FEED_MESSAGE) {
            (*messages)++;
        } else if (result == STEWART_FEED_ERROR) {
            (*errors)++;
            if (error.status < STEWART_DECODE_OVERSIZED || error.status > STEWART_DECODE_CONFIG) {
                check_failures++;
                fprintf(stderr, "undefined decode status %d\n", (int)error.status);
            }
        }
    }
}

/* Random bytes, with and without 0x00 delimiters, then one valid frame that must decode. */
static void test_random_streams_then_resync(void)
{
    int round;
    uint8_t frame[STEWART_MAX_FRAME_BYTES];
    const stewart_message expected = sample_message(42);
    const size_t frame_len = encode(&expected, frame);
    for (round = 0; round < 2000; round++) {
        stewart_decoder decoder;
        stewart_message last;
        const size_t len = next_random() % 2000u;
        uint8_t *stream = malloc(len + 1u);
        int messages = 0;
        int errors = 0;
        size_t i;
        const uint32_t zero_odds = 1u + next_random() % 64u;
        for (i = 0; i < len; i++) {
            stream[i] = (next_random() % zero_odds == 0u) ? 0u : (uint8_t)next_random();
        }
        stewart_decoder_init(&decoder);
        feed_all(&decoder, stream, len, &messages, &errors, &last);
        /* a delimiter, then a clean frame: it must come through intact */
        messages = 0;
        feed_all(&decoder, (const uint8_t *)"\0", 1, &messages, &errors, &last);
        messages = 0;
        feed_all(&decoder, frame, frame_len, &messages, &errors, &last);
        CHECK_INT(messages, 1);
        CHECK_INT(last.body.plant_sample.sequence, 42);
        CHECK_INT(last.body.plant_sample.time_us, expected.body.plant_sample.time_us);
        CHECK(memcmp(last.body.plant_sample.measured_leg_um,
                     expected.body.plant_sample.measured_leg_um,
                     sizeof expected.body.plant_sample.measured_leg_um) == 0);
        free(stream);
    }
}

/* Valid frames mutated (bit flips, insertions, deletions, cuts, merges): never a crash, and the
 * frame after the next delimiter decodes. */
static void test_mutated_frames(void)
{
    int round;
    for (round = 0; round < 20000; round++) {
        uint8_t stream[4 * STEWART_MAX_FRAME_BYTES];
        uint8_t frame[STEWART_MAX_FRAME_BYTES];
        stewart_message m = (round % 3 == 0) ? command_message() : sample_message((uint16_t)round);
        size_t len = encode(&m, frame);
        size_t stream_len;
        int mutations = 1 + (int)(next_random() % 4u);
        stewart_decoder decoder;
        stewart_message last;
        int messages = 0;
        int errors = 0;
        memcpy(stream, frame, len);
        stream_len = len;
        while (mutations-- > 0 && stream_len > 1u) {
            const size_t at = next_random() % stream_len;
            switch (next_random() % 5u) {
            case 0: /* bit flip */
                stream[at] ^= (uint8_t)(1u << (next_random() % 8u));
                break;
            case 1: /* insertion */
                if (stream_len < sizeof stream - 1u) {
                    memmove(stream + at + 1, stream + at, stream_len - at);
                    stream[at] = (uint8_t)next_random();
                    stream_len++;
                }
                break;
            case 2: /* deletion */
                memmove(stream + at, stream + at + 1, stream_len - at - 1u);
                stream_len--;
                break;
            case 3: /* cut */
                stream_len = at + 1u;
                break;
            default: /* merge with the head of another frame (delimiter dropped) */
                if (stream_len + len < sizeof stream) {
                    memcpy(stream + stream_len - 1u, frame, len);
                    stream_len += len - 1u;
                }
                break;
            }
        }
        stewart_decoder_init(&decoder);
        feed_all(&decoder, stream, stream_len, &messages, &errors, &last);
        messages = 0;
        feed_all(&decoder, (const uint8_t *)"\0", 1, &messages, &errors, &last);
        messages = 0;
        feed_all(&decoder, frame, len, &messages, &errors, &last);
        CHECK_INT(messages, 1);
        CHECK_INT(last.type, m.type);
    }
}

/* Every single-bit error in a PlantSample or Command frame is rejected (CRC-16 has Hamming
 * distance ≥ 4 at these lengths; a flip in a COBS code byte or one that creates 0x00 breaks the
 * structure). Exhaustive over every bit of both frames. */
static void test_single_bit_errors_never_accepted(void)
{
    stewart_message messages_under_test[2];
    int which;
    messages_under_test[0] = sample_message(1);
    messages_under_test[1] = command_message();
    for (which = 0; which < 2; which++) {
        uint8_t frame[STEWART_MAX_FRAME_BYTES];
        const size_t len = encode(&messages_under_test[which], frame);
        size_t byte;
        int accepted = 0;
        int flips = 0;
        for (byte = 0; byte + 1u < len; byte++) { /* every byte except the delimiter */
            int bit;
            for (bit = 0; bit < 8; bit++) {
                uint8_t corrupted[STEWART_MAX_FRAME_BYTES];
                stewart_decoder decoder;
                stewart_message last;
                int messages = 0;
                int errors = 0;
                memcpy(corrupted, frame, len);
                corrupted[byte] ^= (uint8_t)(1u << bit);
                stewart_decoder_init(&decoder);
                feed_all(&decoder, corrupted, len, &messages, &errors, &last);
                accepted += messages;
                flips++;
                CHECK(errors >= 1);
            }
        }
        CHECK_INT(accepted, 0);
        CHECK_INT(flips, (int)(len - 1u) * 8);
    }
}

/* Oversized input: dropped without overrun, one OVERSIZED error, then decoding resumes. */
static void test_oversized(void)
{
    stewart_decoder decoder;
    stewart_message last;
    stewart_decode_error error;
    uint8_t frame[STEWART_MAX_FRAME_BYTES];
    const stewart_message expected = sample_message(3);
    const size_t len = encode(&expected, frame);
    int i;
    int messages = 0;
    int errors = 0;
    stewart_decoder_init(&decoder);
    for (i = 0; i < 5000; i++) {
        CHECK(stewart_decoder_feed(&decoder, 0x55u, &last, &error) == STEWART_FEED_PENDING);
    }
    CHECK(stewart_decoder_feed(&decoder, 0u, &last, &error) == STEWART_FEED_ERROR);
    CHECK_INT(error.status, STEWART_DECODE_OVERSIZED);
    feed_all(&decoder, frame, len, &messages, &errors, &last);
    CHECK_INT(messages, 1);
    CHECK_INT(errors, 0);
    /* exactly the largest encoded length is accepted structurally (no OVERSIZED) */
    stewart_decoder_init(&decoder);
    for (i = 0; i < (int)STEWART_MAX_ENCODED_BYTES; i++) {
        stewart_decoder_feed(&decoder, 0x01u, &last, &error);
    }
    CHECK(stewart_decoder_feed(&decoder, 0u, &last, &error) == STEWART_FEED_ERROR);
    CHECK(error.status != STEWART_DECODE_OVERSIZED);
}

/* decode_payload on exactly-sized heap buffers of every length: ASan catches any over-read.
 * Payloads get a valid CRC so that parsing reaches the field readers. */
static void test_payload_lengths_with_valid_crc(void)
{
    static const uint8_t types[] = {0x01, 0x02, 0x10, 0x11, 0x20, 0x7E, 0x7F, 0x00, 0x55};
    size_t t;
    for (t = 0; t < sizeof types; t++) {
        size_t len;
        for (len = 0; len <= STEWART_MAX_PAYLOAD_BYTES + 8u; len++) {
            int round;
            for (round = 0; round < 8; round++) {
                uint8_t *payload = malloc(len == 0u ? 1u : len);
                stewart_message message;
                stewart_decode_error error;
                size_t i;
                stewart_decode_status status;
                for (i = 0; i < len; i++) {
                    payload[i] = (uint8_t)next_random();
                }
                if (len >= 1u) {
                    payload[0] = types[t];
                }
                if (len >= 2u && types[t] <= 0x02u && round < 4) {
                    payload[1] = 1; /* the right version, to reach the body */
                }
                if (len >= 9u && types[t] == 0x01u && round < 4) {
                    payload[2] = (uint8_t)(round & 1);
                    payload[3] = 0;
                    payload[8] = (uint8_t)(1 + (round & 1)); /* pid or open_loop */
                    if (len >= 10u && payload[8] == 2u) {
                        payload[9] = (uint8_t)(next_random() % 3u);
                    }
                }
                if (len >= 3u) {
                    const uint16_t crc = stewart_crc16(payload, len - 2u);
                    payload[len - 2u] = (uint8_t)(crc & 0xFFu);
                    payload[len - 1u] = (uint8_t)(crc >> 8);
                }
                status = stewart_decode_payload(payload, len, &message, &error);
                CHECK(status == error.status || status == STEWART_DECODE_OK);
                if (status == STEWART_DECODE_OK) {
                    /* whatever decodes re-encodes to the very same payload */
                    uint8_t again[STEWART_MAX_PAYLOAD_BYTES];
                    size_t again_len = 0;
                    CHECK_INT(stewart_encode_payload(&message, again, sizeof again, &again_len),
                              STEWART_ENCODE_OK);
                    if (message.type == STEWART_MSG_HANDSHAKE &&
                        message.body.handshake.controller.kind == STEWART_CONTROLLER_PID &&
                        message.body.handshake.controller.config.pid.anti_windup !=
                            STEWART_ANTI_WINDUP_BACK_CALCULATION) {
                        /* the gain bytes are ignored unless back-calculation: re-encoded as 0 */
                        CHECK_INT(again_len, len);
                    } else {
                        CHECK(again_len == len && memcmp(again, payload, len) == 0);
                    }
                }
                free(payload);
            }
        }
    }
}

/* COBS round trip for lengths around the 254-byte block boundary (canonical encoding). */
static void test_cobs_round_trip(void)
{
    size_t len;
    for (len = 0; len <= 600; len++) {
        uint8_t *plain = malloc(len + 1u);
        uint8_t *encoded = malloc(len + len / 254u + 1u);
        size_t encoded_len;
        size_t decoded_len = 0;
        size_t i;
        for (i = 0; i < len; i++) {
            plain[i] = (len % 3u == 0u) ? (uint8_t)(1u + i % 255u) : (uint8_t)next_random();
        }
        encoded_len = stewart_cobs_encode(plain, len, encoded, len + len / 254u + 1u);
        CHECK(encoded_len >= len + 1u && encoded_len <= len + len / 254u + 1u);
        for (i = 0; i < encoded_len; i++) {
            if (encoded[i] == 0u) {
                check_failures++;
                fprintf(stderr, "COBS output holds a zero at %zu (len %zu)\n", i, len);
                break;
            }
        }
        CHECK(stewart_cobs_decode_in_place(encoded, encoded_len, &decoded_len));
        CHECK(decoded_len == len && memcmp(encoded, plain, len) == 0);
        /* one byte too small an output buffer is refused, never overrun */
        if (encoded_len > 1u) {
            uint8_t *small = malloc(encoded_len - 1u);
            CHECK_INT(stewart_cobs_encode(plain, len, small, encoded_len - 1u), 0);
            free(small);
        }
        free(plain);
        free(encoded);
    }
    {
        /* 254 non-zero bytes: one full block, no trailing 0x01 block (canonical) */
        uint8_t plain[254];
        uint8_t encoded[256];
        size_t i;
        for (i = 0; i < sizeof plain; i++) {
            plain[i] = (uint8_t)(1u + i);
        }
        CHECK_INT(stewart_cobs_encode(plain, sizeof plain, encoded, sizeof encoded), 255);
        CHECK_INT(encoded[0], 0xFF);
    }
}

/* The table-driven CRC equals the bitwise definition of PROTOCOL.md §2.2 on random data, and
 * the catalogue's check value. */
static uint16_t crc16_bitwise(const uint8_t *data, size_t n)
{
    uint16_t crc = 0xFFFF;
    size_t i;
    int b;
    for (i = 0; i < n; i++) {
        crc ^= (uint16_t)(data[i] << 8);
        for (b = 0; b < 8; b++) {
            crc = (crc & 0x8000) ? (uint16_t)((crc << 1) ^ 0x1021) : (uint16_t)(crc << 1);
        }
    }
    return crc;
}

static void test_crc_table_matches_bitwise_definition(void)
{
    uint8_t data[512];
    size_t n;
    int mismatches = 0;
    CHECK_INT(stewart_crc16((const uint8_t *)"123456789", 9), 0x29B1);
    for (n = 0; n <= sizeof data; n++) {
        size_t i;
        for (i = 0; i < n; i++) {
            data[i] = (uint8_t)next_random();
        }
        mismatches += stewart_crc16(data, n) != crc16_bitwise(data, n);
    }
    CHECK_INT(mismatches, 0);
}

int main(int argc, char **argv)
{
    if (argc > 1) {
        rng_state = (uint32_t)strtoul(argv[1], NULL, 0);
    }
    test_crc_table_matches_bitwise_definition();
    test_random_streams_then_resync();
    test_mutated_frames();
    test_single_bit_errors_never_accepted();
    test_oversized();
    test_payload_lengths_with_valid_crc();
    test_cobs_round_trip();
    return check_report("test_decoder_robustness");
}
