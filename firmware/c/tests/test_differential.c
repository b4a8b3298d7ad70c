/*
 * Differential test against the Rust reference: feeds `input.bin` (a random plant → controller
 * stream written by tests/differential, the Rust generator) through the C decoder and session and
 * compares every reply with the Rust ControllerSession's, in `expected.txt`: HandshakeAcks and
 * Commands exactly (voltages bit for bit after quantisation), Errors by code and detail.
 *
 *   test_differential <dir containing input.bin and expected.txt>
 */
#include "check.h"
#include "stewart_session.h"

#include <stdlib.h>

static char *read_all(const char *path, size_t *len)
{
    FILE *file = fopen(path, "rb");
    char *data;
    long size;
    if (file == NULL) {
        return NULL;
    }
    fseek(file, 0, SEEK_END);
    size = ftell(file);
    fseek(file, 0, SEEK_SET);
    data = malloc((size_t)size + 1u);
    if (data == NULL || fread(data, 1, (size_t)size, file) != (size_t)size) {
        fclose(file);
        free(data);
        return NULL;
    }
    data[size] = '\0';
    *len = (size_t)size;
    fclose(file);
    return data;
}

/* The reply as one line, in the generator's format. */
static void describe(const stewart_message *reply, char *line, size_t capacity)
{
    const stewart_command *c = &reply->body.command;
    switch (reply->type) {
    case STEWART_MSG_HANDSHAKE_ACK:
        snprintf(line, capacity, "ack %u", reply->body.handshake_ack.controller_kind);
        break;
    case STEWART_MSG_COMMAND:
        snprintf(line, capacity, "cmd %u %d %d %d %d %d %d %u", c->sequence, c->voltage_mv[0],
                 c->voltage_mv[1], c->voltage_mv[2], c->voltage_mv[3], c->voltage_mv[4],
                 c->voltage_mv[5], c->compute_time_us);
        break;
    case STEWART_MSG_ERROR:
        snprintf(line, capacity, "err %u %lu", reply->body.error.code,
                 (unsigned long)reply->body.error.detail);
        break;
    default:
        snprintf(line, capacity, "other type %u", reply->type);
        break;
    }
}

int main(int argc, char **argv)
{
    char path[4096];
    size_t input_len = 0;
    size_t expected_len = 0;
    char *input;
    char *expected;
    char *cursor;
    size_t i;
    size_t replies = 0;
    size_t commands = 0;
    size_t mismatches = 0;
    static stewart_session session;
    static stewart_decoder decoder;
    if (argc != 2) {
        fprintf(stderr, "usage: test_differential <dir>\n");
        return 2;
    }
    snprintf(path, sizeof path, "%s/input.bin", argv[1]);
    input = read_all(path, &input_len);
    snprintf(path, sizeof path, "%s/expected.txt", argv[1]);
    expected = read_all(path, &expected_len);
    if (input == NULL || expected == NULL) {
        fprintf(stderr, "test_differential: cannot read input.bin / expected.txt in %s\n", argv[1]);
        return 2;
    }
    stewart_session_init(&session);
    stewart_decoder_init(&decoder);
    cursor = expected;
    for (i = 0; i < input_len; i++) {
        stewart_message message;
        stewart_message reply;
        stewart_decode_error error;
        bool answered = false;
        switch (stewart_decoder_feed(&decoder, (uint8_t)input[i], &message, &error)) {
        case STEWART_FEED_MESSAGE:
            answered = stewart_session_handle(&session, &message, NULL, NULL, &reply);
            break;
        case STEWART_FEED_ERROR:
            answered = stewart_session_handle_decode_error(&session, &error, &reply);
            break;
        default:
            break;
        }
        if (answered) {
            char line[160];
            char *end = strchr(cursor, '\n');
            size_t expected_line_len = end != NULL ? (size_t)(end - cursor) : strlen(cursor);
            describe(&reply, line, sizeof line);
            replies++;
            commands += reply.type == STEWART_MSG_COMMAND;
            if (strlen(line) != expected_line_len || strncmp(line, cursor, expected_line_len) != 0) {
                mismatches++;
                if (mismatches <= 5) {
                    fprintf(stderr, "reply %zu (input byte %zu): C \"%s\", Rust \"%.*s\"\n",
                            replies, i, line, (int)expected_line_len, cursor);
                }
            }
            cursor = end != NULL ? end + 1 : cursor + expected_line_len;
        }
    }
    CHECK_INT(mismatches, 0);
    CHECK(*cursor == '\0'); /* the Rust side gave no reply the C side did not */
    CHECK(commands > 0u);
    printf("test_differential: %zu replies (%zu commands) compared with the Rust session\n",
           replies, commands);
    free(input);
    free(expected);
    return check_report("test_differential");
}
