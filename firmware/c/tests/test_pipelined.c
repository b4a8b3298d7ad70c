/*
 * The pipelined mode (PROTOCOL.md §13) against the vectors the Rust reference generates
 * (firmware/protocol/test-vectors/pipelined.json): every named frame decodes and re-encodes to
 * the same bytes, every malformed frame gives its decode error, and the C session fed the
 * session's frames answers with exactly the expected frames (a lost, a corrupted, a repeated and
 * a stale sample included).
 *
 *   test_pipelined <path/to/pipelined.json>
 */
#include "check.h"
#include "json_mini.h"
#include "stewart_protocol.h"
#include "stewart_session.h"

#include <stdlib.h>

static size_t from_hex(const char *hex, uint8_t *out, size_t capacity)
{
    size_t n = 0;
    while (hex[0] != '\0' && hex[1] != '\0' && n < capacity) {
        unsigned value;
        if (sscanf(hex, "%2x", &value) != 1) {
            break;
        }
        out[n++] = (uint8_t)value;
        hex += 2;
    }
    return n;
}

/* Feeds `bytes` to `decoder`; returns the number of results, the last one in `message` and `error`. */
static int feed_all(stewart_decoder *decoder, const uint8_t *bytes, size_t len,
                    stewart_message *message, stewart_decode_error *error, int *errors)
{
    size_t i;
    int results = 0;
    *errors = 0;
    for (i = 0; i < len; i++) {
        stewart_feed_result r = stewart_decoder_feed(decoder, bytes[i], message, error);
        if (r != STEWART_FEED_PENDING) {
            results++;
            if (r == STEWART_FEED_ERROR) {
                (*errors)++;
            }
        }
    }
    return results;
}

static void check_vectors(const json_value *root)
{
    const json_value *vectors = json_get(root, "vectors");
    size_t v;
    CHECK(vectors != NULL && vectors->count == 6);
    for (v = 0; vectors != NULL && v < vectors->count; v++) {
        const char *name = json_get(vectors->items[v], "name")->string;
        uint8_t frame[STEWART_MAX_FRAME_BYTES];
        uint8_t again[STEWART_MAX_FRAME_BYTES];
        size_t len = from_hex(json_get(vectors->items[v], "frame_hex")->string, frame,
                              sizeof frame);
        size_t written = 0;
        stewart_decoder decoder;
        stewart_message message;
        stewart_decode_error error;
        int errors;
        stewart_decoder_init(&decoder);
        CHECK_INT(feed_all(&decoder, frame, len, &message, &error, &errors), 1);
        CHECK_INT(errors, 0);
        CHECK_INT(stewart_encode_frame(&message, again, sizeof again, &written),
                  STEWART_ENCODE_OK);
        if (written != len || memcmp(again, frame, len) != 0) {
            fprintf(stderr, "vector %s: re-encoded frame differs\n", name);
            check_failures++;
        }
    }
}

static void check_decode_errors(const json_value *root)
{
    const json_value *cases = json_get(root, "decode_errors");
    size_t c;
    CHECK(cases != NULL && cases->count >= 6);
    for (c = 0; cases != NULL && c < cases->count; c++) {
        uint8_t frame[STEWART_MAX_FRAME_BYTES];
        size_t len = from_hex(json_get(cases->items[c], "frame_hex")->string, frame,
                              sizeof frame);
        stewart_decoder decoder;
        stewart_message message;
        stewart_decode_error error;
        int errors;
        stewart_decoder_init(&decoder);
        CHECK_INT(feed_all(&decoder, frame, len, &message, &error, &errors), 1);
        CHECK_INT(errors, 1);
        if ((int)error.status != (int)json_get(cases->items[c], "decode_error")->number) {
            fprintf(stderr, "decode error %s: got %d\n",
                    json_get(cases->items[c], "name")->string, (int)error.status);
            check_failures++;
        }
    }
}

static void check_session(const json_value *root)
{
    const json_value *steps = json_get(root, "session");
    stewart_session session;
    stewart_decoder decoder;
    size_t s;
    stewart_session_init(&session);
    stewart_decoder_init(&decoder);
    CHECK(steps != NULL && steps->count > 30);
    for (s = 0; steps != NULL && s < steps->count; s++) {
        const json_value *step = steps->items[s];
        const json_value *expect = json_get(step, "expect_hex");
        uint8_t bytes[STEWART_MAX_FRAME_BYTES];
        size_t len = from_hex(json_get(step, "send_hex")->string, bytes, sizeof bytes);
        size_t i;
        size_t replies = 0;
        for (i = 0; i < len; i++) {
            stewart_message message;
            stewart_message reply;
            stewart_decode_error error;
            bool send = false;
            switch (stewart_decoder_feed(&decoder, bytes[i], &message, &error)) {
            case STEWART_FEED_MESSAGE:
                send = stewart_session_handle(&session, &message, NULL, NULL, &reply);
                break;
            case STEWART_FEED_ERROR:
                send = stewart_session_handle_decode_error(&session, &error, &reply);
                break;
            default:
                break;
            }
            if (send) {
                uint8_t got[STEWART_MAX_FRAME_BYTES];
                uint8_t want[STEWART_MAX_FRAME_BYTES];
                size_t got_len = 0;
                size_t want_len = 0;
                CHECK_INT(stewart_encode_frame(&reply, got, sizeof got, &got_len),
                          STEWART_ENCODE_OK);
                if (replies < expect->count) {
                    want_len = from_hex(expect->items[replies]->string, want, sizeof want);
                }
                if (reply.type == STEWART_MSG_ERROR) {
                    /* An Error's text is implementation-defined (§7): code and detail count. */
                    stewart_decoder expect_decoder;
                    stewart_message expected;
                    stewart_decode_error unused;
                    int errors;
                    stewart_decoder_init(&expect_decoder);
                    CHECK_INT(feed_all(&expect_decoder, want, want_len, &expected, &unused,
                                       &errors), 1);
                    CHECK_INT(expected.type, STEWART_MSG_ERROR);
                    CHECK_INT(reply.body.error.code, expected.body.error.code);
                    CHECK_INT(reply.body.error.detail, expected.body.error.detail);
                } else if (got_len != want_len || memcmp(got, want, got_len) != 0) {
                    fprintf(stderr, "session step `%s`: reply %zu differs\n",
                            json_get(step, "what")->string, replies);
                    check_failures++;
                }
                replies++;
            }
        }
        CHECK_INT(replies, expect->count);
    }
}

int main(int argc, char **argv)
{
    char *text;
    json_value *root;
    size_t offset = 0;
    if (argc != 2) {
        fprintf(stderr, "usage: %s <pipelined.json>\n", argv[0]);
        return 2;
    }
    text = json_read_file(argv[1]);
    if (text == NULL) {
        fprintf(stderr, "%s: cannot read\n", argv[1]);
        return 2;
    }
    root = json_parse(text, &offset);
    if (root == NULL) {
        fprintf(stderr, "%s: JSON syntax error at byte %zu\n", argv[1], offset);
        return 2;
    }
    check_vectors(root);
    check_decode_errors(root);
    check_session(root);
    json_free(root);
    free(text);
    return check_report("test_pipelined");
}
