/*
 * Shared test vectors (firmware/protocol/test-vectors/frames.json, written by an independent
 * Python implementation, PROTOCOL.md §12): the C encoder must produce exactly `frame_hex` from
 * `message`, and the C streaming decoder must decode `frame_hex` back to the same fields; every
 * malformed frame of `decode_errors` must give its decode error (the check order of §2.5); and
 * the C session fed each `sessions` stream must give the expected replies (§5.2, the PID and
 * open-loop voltages of §6.1–6.2 to the millivolt, the Error-3 texts of §6.6).
 *
 *   test_vectors <path/to/frames.json>
 */
#include "check.h"
#include "json_mini.h"
#include "stewart_protocol.h"
#include "stewart_session.h"

#include <stdlib.h>

/* Field access that reports what is missing instead of crashing. */
static const char *current_vector = "?";

static const json_value *need(const json_value *object, const char *key, json_kind kind)
{
    const json_value *value = json_get(object, key);
    if (value == NULL || value->kind != kind) {
        fprintf(stderr, "vector %s: field `%s` missing or of the wrong JSON type\n",
                current_vector, key);
        check_failures++;
        return NULL;
    }
    return value;
}

static double number(const json_value *object, const char *key)
{
    const json_value *value = need(object, key, JSON_NUMBER);
    return value != NULL ? value->number : 0.0;
}

static const char *string(const json_value *object, const char *key)
{
    const json_value *value = need(object, key, JSON_STRING);
    return value != NULL ? value->string : "";
}

static int enum_of(const char *text, const char *const names[], int count, const char *field)
{
    int i;
    for (i = 0; i < count; i++) {
        if (strcmp(text, names[i]) == 0) {
            return i;
        }
    }
    fprintf(stderr, "vector %s: `%s` has unknown value \"%s\"\n", current_vector, field, text);
    check_failures++;
    return 0;
}

static void int_array(const json_value *object, const char *key, int32_t *out, size_t count)
{
    const json_value *array = need(object, key, JSON_ARRAY);
    size_t i;
    if (array == NULL || array->count != count) {
        fprintf(stderr, "vector %s: `%s` must hold %zu numbers\n", current_vector, key, count);
        check_failures++;
        return;
    }
    for (i = 0; i < count; i++) {
        out[i] = (int32_t)array->items[i]->number;
    }
}

/* Six voltages: a list of six or one number for all legs (as make_vectors.py allows). */
static void six_f32(const json_value *object, const char *key, float out[STEWART_LEG_COUNT])
{
    const json_value *value = json_get(object, key);
    size_t i;
    if (value != NULL && value->kind == JSON_NUMBER) {
        for (i = 0; i < STEWART_LEG_COUNT; i++) {
            out[i] = (float)value->number;
        }
        return;
    }
    value = need(object, key, JSON_ARRAY);
    if (value == NULL || value->count != STEWART_LEG_COUNT) {
        check_failures++;
        return;
    }
    for (i = 0; i < STEWART_LEG_COUNT; i++) {
        out[i] = (float)value->items[i]->number;
    }
}

static void pid_from_json(const json_value *c, stewart_pid_config *pid)
{
    static const char *const forms[] = {"eq21", "algorithm1"};
    static const char *const derivatives[] = {"error", "measurement"};
    static const char *const windups[] = {"off", "clamp"};
    const json_value *anti_windup = json_get(c, "anti_windup");
    pid->kp = (float)number(c, "kp");
    pid->ki = (float)number(c, "ki");
    pid->kd = (float)number(c, "kd");
    pid->period_s = (float)number(c, "period_s");
    pid->output_limit_v = (float)number(c, "output_limit_v");
    pid->derivative_filter_tau_s = (float)number(c, "derivative_filter_tau_s");
    pid->form = (stewart_pid_form)enum_of(string(c, "form"), forms, 2, "form");
    pid->derivative =
        (stewart_pid_derivative)enum_of(string(c, "derivative"), derivatives, 2, "derivative");
    pid->back_calculation_gain = 0.0f;
    if (anti_windup != NULL && anti_windup->kind == JSON_OBJECT) {
        const json_value *back = need(anti_windup, "back_calculation", JSON_OBJECT);
        pid->anti_windup = STEWART_ANTI_WINDUP_BACK_CALCULATION;
        pid->back_calculation_gain = back != NULL ? (float)number(back, "gain") : 0.0f;
    } else {
        pid->anti_windup =
            (stewart_anti_windup)enum_of(string(c, "anti_windup"), windups, 2, "anti_windup");
    }
}

static void open_loop_from_json(const json_value *c, stewart_open_loop_config *ol)
{
    static const char *const sources[] = {"constant", "step", "schedule"};
    static const char *const interpolations[] = {"hold", "linear"};
    memset(ol, 0, sizeof *ol);
    ol->source = (stewart_open_loop_source)enum_of(string(c, "source"), sources, 3, "source");
    if (ol->source == STEWART_OPEN_LOOP_CONSTANT) {
        six_f32(c, "voltage_v", ol->voltage_v);
    } else if (ol->source == STEWART_OPEN_LOOP_STEP) {
        ol->time_s = (float)number(c, "time_s");
        six_f32(c, "before_v", ol->before_v);
        six_f32(c, "after_v", ol->after_v);
    } else {
        const json_value *legs = need(c, "legs", JSON_ARRAY);
        size_t leg;
        size_t j;
        ol->interpolation = json_get(c, "interpolation") != NULL
                                ? (stewart_interpolation)enum_of(string(c, "interpolation"),
                                                                 interpolations, 2,
                                                                 "interpolation")
                                : STEWART_INTERPOLATION_HOLD;
        if (legs == NULL || legs->count != STEWART_LEG_COUNT) {
            check_failures++;
            return;
        }
        for (leg = 0; leg < STEWART_LEG_COUNT; leg++) {
            const json_value *points = legs->items[leg];
            CHECK(points->kind == JSON_ARRAY && points->count <= 8);
            ol->legs[leg].count = (uint8_t)points->count;
            for (j = 0; j < points->count && j < 8; j++) {
                ol->legs[leg].points[j].t_s = (float)number(points->items[j], "t_s");
                ol->legs[leg].points[j].voltage_v = (float)number(points->items[j], "voltage_v");
            }
        }
    }
}

static void message_from_json(const json_value *m, stewart_message *message)
{
    const char *type = string(m, "type");
    static const char *const kinds[] = {"?", "pid", "open_loop"};
    memset(message, 0, sizeof *message);
    if (strcmp(type, "handshake") == 0) {
        static const char *const pacings[] = {"lockstep", "real_time"};
        stewart_handshake *h = &message->body.handshake;
        const json_value *controller = need(m, "controller", JSON_OBJECT);
        const json_value *pose = need(m, "pose_stream", JSON_BOOL);
        message->type = STEWART_MSG_HANDSHAKE;
        h->period_us = (uint32_t)number(m, "period_us");
        h->pacing = (stewart_pacing)enum_of(string(m, "pacing"), pacings, 2, "pacing");
        h->pose_stream = pose != NULL && pose->number != 0.0;
        if (controller == NULL) {
            return;
        }
        h->controller.kind = (uint8_t)enum_of(string(controller, "kind"), kinds, 3, "kind");
        if (h->controller.kind == STEWART_CONTROLLER_PID) {
            pid_from_json(controller, &h->controller.config.pid);
        } else {
            open_loop_from_json(controller, &h->controller.config.open_loop);
        }
    } else if (strcmp(type, "handshake_ack") == 0) {
        message->type = STEWART_MSG_HANDSHAKE_ACK;
        message->body.handshake_ack.controller_kind =
            (uint8_t)enum_of(string(m, "controller_kind"), kinds, 3, "controller_kind");
    } else if (strcmp(type, "plant_sample") == 0) {
        stewart_plant_sample *s = &message->body.plant_sample;
        message->type = STEWART_MSG_PLANT_SAMPLE;
        s->sequence = (uint16_t)number(m, "sequence");
        s->time_us = (uint32_t)number(m, "time_us");
        int_array(m, "measured_leg_um", s->measured_leg_um, STEWART_LEG_COUNT);
        int_array(m, "reference_leg_um", s->reference_leg_um, STEWART_LEG_COUNT);
    } else if (strcmp(type, "plant_pose") == 0) {
        stewart_plant_pose *p = &message->body.plant_pose;
        message->type = STEWART_MSG_PLANT_POSE;
        p->sequence = (uint16_t)number(m, "sequence");
        int_array(m, "position_um", p->position_um, 3);
        int_array(m, "orientation_urad", p->orientation_urad, 3);
    } else if (strcmp(type, "command") == 0) {
        stewart_command *c = &message->body.command;
        int32_t mv[STEWART_LEG_COUNT] = {0};
        size_t i;
        message->type = STEWART_MSG_COMMAND;
        c->sequence = (uint16_t)number(m, "sequence");
        int_array(m, "voltage_mv", mv, STEWART_LEG_COUNT);
        for (i = 0; i < STEWART_LEG_COUNT; i++) {
            c->voltage_mv[i] = (int16_t)mv[i];
        }
        c->compute_time_us = (uint16_t)number(m, "compute_time_us");
    } else if (strcmp(type, "error") == 0) {
        stewart_error_report *e = &message->body.error;
        const char *text = string(m, "text");
        message->type = STEWART_MSG_ERROR;
        e->code = (uint8_t)number(m, "code");
        e->detail = (uint32_t)number(m, "detail");
        CHECK(strlen(text) <= STEWART_ERROR_TEXT_MAX_BYTES);
        e->text_len = (uint8_t)strlen(text);
        memcpy(e->text, text, e->text_len);
    } else if (strcmp(type, "reset") == 0) {
        message->type = STEWART_MSG_RESET;
    } else {
        fprintf(stderr, "vector %s: unknown message type \"%s\"\n", current_vector, type);
        check_failures++;
    }
}

static int f32_same(float a, float b)
{
    return memcmp(&a, &b, sizeof a) == 0;
}

static int f32s_same(const float *a, const float *b, size_t n)
{
    size_t i;
    for (i = 0; i < n; i++) {
        if (!f32_same(a[i], b[i])) {
            return 0;
        }
    }
    return 1;
}

static int configs_equal(const stewart_controller_config *a, const stewart_controller_config *b)
{
    if (a->kind != b->kind) {
        return 0;
    }
    if (a->kind == STEWART_CONTROLLER_PID) {
        const stewart_pid_config *x = &a->config.pid;
        const stewart_pid_config *y = &b->config.pid;
        return f32_same(x->kp, y->kp) && f32_same(x->ki, y->ki) && f32_same(x->kd, y->kd) &&
               f32_same(x->period_s, y->period_s) &&
               f32_same(x->output_limit_v, y->output_limit_v) &&
               f32_same(x->derivative_filter_tau_s, y->derivative_filter_tau_s) &&
               x->form == y->form && x->derivative == y->derivative &&
               x->anti_windup == y->anti_windup &&
               f32_same(x->back_calculation_gain, y->back_calculation_gain);
    } else {
        const stewart_open_loop_config *x = &a->config.open_loop;
        const stewart_open_loop_config *y = &b->config.open_loop;
        size_t leg;
        size_t j;
        if (x->source != y->source) {
            return 0;
        }
        switch (x->source) {
        case STEWART_OPEN_LOOP_CONSTANT:
            return f32s_same(x->voltage_v, y->voltage_v, STEWART_LEG_COUNT);
        case STEWART_OPEN_LOOP_STEP:
            return f32_same(x->time_s, y->time_s) &&
                   f32s_same(x->before_v, y->before_v, STEWART_LEG_COUNT) &&
                   f32s_same(x->after_v, y->after_v, STEWART_LEG_COUNT);
        default:
            if (x->interpolation != y->interpolation) {
                return 0;
            }
            for (leg = 0; leg < STEWART_LEG_COUNT; leg++) {
                if (x->legs[leg].count != y->legs[leg].count) {
                    return 0;
                }
                for (j = 0; j < x->legs[leg].count; j++) {
                    if (!f32_same(x->legs[leg].points[j].t_s, y->legs[leg].points[j].t_s) ||
                        !f32_same(x->legs[leg].points[j].voltage_v,
                                  y->legs[leg].points[j].voltage_v)) {
                        return 0;
                    }
                }
            }
            return 1;
        }
    }
}

/* Field by field: struct padding bytes are unspecified. */
static int samples_equal(const stewart_plant_sample *a, const stewart_plant_sample *b)
{
    return a->sequence == b->sequence && a->time_us == b->time_us &&
           memcmp(a->measured_leg_um, b->measured_leg_um, sizeof a->measured_leg_um) == 0 &&
           memcmp(a->reference_leg_um, b->reference_leg_um, sizeof a->reference_leg_um) == 0;
}

static int messages_equal(const stewart_message *a, const stewart_message *b)
{
    if (a->type != b->type) {
        return 0;
    }
    switch (a->type) {
    case STEWART_MSG_HANDSHAKE: {
        const stewart_handshake *x = &a->body.handshake;
        const stewart_handshake *y = &b->body.handshake;
        return x->period_us == y->period_us && x->pacing == y->pacing &&
               x->pose_stream == y->pose_stream && configs_equal(&x->controller, &y->controller);
    }
    case STEWART_MSG_HANDSHAKE_ACK:
        return a->body.handshake_ack.controller_kind == b->body.handshake_ack.controller_kind;
    case STEWART_MSG_PLANT_SAMPLE:
        return samples_equal(&a->body.plant_sample, &b->body.plant_sample);
    case STEWART_MSG_PLANT_POSE:
        return a->body.plant_pose.sequence == b->body.plant_pose.sequence &&
               memcmp(a->body.plant_pose.position_um, b->body.plant_pose.position_um,
                      sizeof a->body.plant_pose.position_um) == 0 &&
               memcmp(a->body.plant_pose.orientation_urad, b->body.plant_pose.orientation_urad,
                      sizeof a->body.plant_pose.orientation_urad) == 0;
    case STEWART_MSG_COMMAND:
        return a->body.command.sequence == b->body.command.sequence &&
               memcmp(a->body.command.voltage_mv, b->body.command.voltage_mv,
                      sizeof a->body.command.voltage_mv) == 0 &&
               a->body.command.compute_time_us == b->body.command.compute_time_us;
    case STEWART_MSG_ERROR:
        return a->body.error.code == b->body.error.code &&
               a->body.error.detail == b->body.error.detail &&
               a->body.error.text_len == b->body.error.text_len &&
               memcmp(a->body.error.text, b->body.error.text, a->body.error.text_len) == 0;
    case STEWART_MSG_RESET:
        return 1;
    default:
        return 0;
    }
}

static size_t hex_to_bytes(const char *hex, uint8_t *out, size_t capacity)
{
    size_t len = 0;
    while (hex[0] != '\0' && hex[1] != '\0' && len < capacity) {
        unsigned byte;
        if (sscanf(hex, "%2x", &byte) != 1) {
            break;
        }
        out[len++] = (uint8_t)byte;
        hex += 2;
    }
    return len;
}

static void print_hex(const char *label, const uint8_t *bytes, size_t len)
{
    size_t i;
    fprintf(stderr, "  %s:", label);
    for (i = 0; i < len; i++) {
        fprintf(stderr, "%02x", bytes[i]);
    }
    fprintf(stderr, "\n");
}

/* The C library implements the `pid` and `open_loop` controller kinds (PROTOCOL.md §6.1-6.2).
 * Vectors of the other kinds (§6.3-6.5, Rust-only laws) must still frame and check correctly,
 * and be refused by name: the session answers them with Error 2 (unknown_controller). */
static int implemented_in_c(const json_value *m)
{
    const char *type = string(m, "type");
    const char *kind = "pid";
    if (strcmp(type, "handshake") == 0) {
        const json_value *controller = need(m, "controller", JSON_OBJECT);
        kind = controller != NULL ? string(controller, "kind") : "pid";
    } else if (strcmp(type, "handshake_ack") == 0) {
        kind = string(m, "controller_kind");
    }
    return strcmp(kind, "pid") == 0 || strcmp(kind, "open_loop") == 0;
}

static void check_refused_as_unknown_controller(const uint8_t *wire, size_t wire_len)
{
    stewart_decoder decoder;
    stewart_message decoded;
    stewart_decode_error error;
    size_t k;
    int refusals = 0;
    stewart_decoder_init(&decoder);
    for (k = 0; k < wire_len; k++) {
        if (stewart_decoder_feed(&decoder, wire[k], &decoded, &error) == STEWART_FEED_ERROR) {
            CHECK_INT(error.status, STEWART_DECODE_UNKNOWN_CONTROLLER);
            refusals++;
        }
    }
    CHECK_INT(refusals, 1);
}

/* PROTOCOL.md §2.5: fed byte by byte, each malformed frame yields nothing before its delimiter
 * and then exactly the listed decode error. */
static void check_decode_errors(const json_value *root)
{
    const json_value *cases = need(root, "decode_errors", JSON_ARRAY);
    size_t i;
    if (cases == NULL) {
        return;
    }
    CHECK(cases->count >= 20u);
    for (i = 0; i < cases->count; i++) {
        const json_value *c = cases->items[i];
        uint8_t wire[2 * STEWART_MAX_FRAME_BYTES];
        stewart_decoder decoder;
        stewart_message decoded;
        stewart_decode_error error;
        size_t wire_len;
        size_t k;
        int errors = 0;
        int early = 0;
        current_vector = string(c, "name");
        wire_len = hex_to_bytes(string(c, "frame_hex"), wire, sizeof wire);
        stewart_decoder_init(&decoder);
        for (k = 0; k < wire_len; k++) {
            stewart_feed_result result = stewart_decoder_feed(&decoder, wire[k], &decoded, &error);
            if (result != STEWART_FEED_PENDING && k + 1 < wire_len) {
                early++;
            }
            if (result == STEWART_FEED_ERROR) {
                errors++;
                if ((int)error.status != (int)number(c, "decode_error")) {
                    check_failures++;
                    fprintf(stderr, "decode error %s: got %d, expected %d\n", current_vector,
                            (int)error.status, (int)number(c, "decode_error"));
                }
            }
        }
        CHECK_INT(early, 0);
        CHECK_INT(errors, 1);
        check_count++;
    }
    printf("  %zu malformed frames checked\n", cases->count);
}

static uint32_t clock_zero(void *context)
{
    (void)context;
    return 0u;
}

/* An expected reply of a session vector against the C session's reply: an ack by kind, a
 * command by sequence and voltages (not the compute time), an error by code, detail and, where
 * the vector gives one, text. */
static int reply_matches(const json_value *expected, const stewart_message *reply)
{
    const char *type = string(expected, "type");
    if (strcmp(type, "handshake_ack") == 0) {
        static const char *const kinds[] = {"?", "pid", "open_loop"};
        return reply->type == STEWART_MSG_HANDSHAKE_ACK
               && reply->body.handshake_ack.controller_kind
                      == (uint8_t)enum_of(string(expected, "controller_kind"), kinds, 3,
                                          "controller_kind");
    }
    if (strcmp(type, "command") == 0) {
        int32_t mv[STEWART_LEG_COUNT];
        size_t leg;
        if (reply->type != STEWART_MSG_COMMAND
            || reply->body.command.sequence != (uint16_t)number(expected, "sequence")) {
            return 0;
        }
        int_array(expected, "voltage_mv", mv, STEWART_LEG_COUNT);
        for (leg = 0; leg < STEWART_LEG_COUNT; leg++) {
            if (reply->body.command.voltage_mv[leg] != mv[leg]) {
                return 0;
            }
        }
        return 1;
    }
    if (strcmp(type, "error") == 0) {
        const json_value *text = json_get(expected, "text");
        if (reply->type != STEWART_MSG_ERROR
            || reply->body.error.code != (uint8_t)number(expected, "code")
            || reply->body.error.detail != (uint32_t)number(expected, "detail")) {
            return 0;
        }
        return text == NULL
               || (text->kind == JSON_STRING && strlen(text->string) == reply->body.error.text_len
                   && memcmp(text->string, reply->body.error.text, reply->body.error.text_len) == 0);
    }
    return 0;
}

static void print_reply(const stewart_message *reply)
{
    size_t leg;
    switch (reply->type) {
    case STEWART_MSG_COMMAND:
        fprintf(stderr, "  got command %u:", (unsigned)reply->body.command.sequence);
        for (leg = 0; leg < STEWART_LEG_COUNT; leg++) {
            fprintf(stderr, " %d", (int)reply->body.command.voltage_mv[leg]);
        }
        fprintf(stderr, "\n");
        break;
    case STEWART_MSG_ERROR:
        fprintf(stderr, "  got error %u detail %lu text \"%.*s\"\n", (unsigned)reply->body.error.code,
                (unsigned long)reply->body.error.detail, (int)reply->body.error.text_len,
                (const char *)reply->body.error.text);
        break;
    default:
        fprintf(stderr, "  got message type 0x%02x\n", (unsigned)reply->type);
        break;
    }
}

/* Whether every controller kind a session vector uses is one the C library implements. */
static int kinds_in_c(const json_value *kinds)
{
    size_t i;
    if (kinds == NULL) {
        return 0;
    }
    for (i = 0; i < kinds->count; i++) {
        const json_value *kind = kinds->items[i];
        if (kind->kind != JSON_STRING
            || (strcmp(kind->string, "pid") != 0 && strcmp(kind->string, "open_loop") != 0)) {
            return 0;
        }
    }
    return 1;
}

/* PROTOCOL.md §5.2, §6.1, §6.2, §6.6: each session vector's frames through the C decoder and
 * session give exactly the expected replies. */
static void check_sessions(const json_value *root)
{
    const json_value *sessions = need(root, "sessions", JSON_ARRAY);
    static uint8_t wire[64 * STEWART_MAX_FRAME_BYTES];
    size_t i;
    size_t commands = 0;
    if (sessions == NULL) {
        return;
    }
    CHECK(sessions->count >= 5u);
    for (i = 0; i < sessions->count; i++) {
        const json_value *steps = need(sessions->items[i], "steps", JSON_ARRAY);
        static stewart_session session;
        stewart_decoder decoder;
        size_t s;
        int mismatches = 0;
        current_vector = string(sessions->items[i], "name");
        if (steps == NULL) {
            continue;
        }
        if (!kinds_in_c(need(sessions->items[i], "controller_kinds", JSON_ARRAY))) {
            printf("  session %-40s skipped (controller kinds not in C)\n", current_vector);
            continue;
        }
        stewart_session_init(&session);
        stewart_decoder_init(&decoder);
        for (s = 0; s < steps->count; s++) {
            const json_value *step = steps->items[s];
            const json_value *expect = need(step, "expect", JSON_ARRAY);
            size_t wire_len = hex_to_bytes(string(step, "send_hex"), wire, sizeof wire);
            size_t replies = 0;
            size_t k;
            if (expect == NULL) {
                continue;
            }
            for (k = 0; k < wire_len; k++) {
                stewart_message decoded;
                stewart_message reply;
                stewart_decode_error error;
                bool answered = false;
                switch (stewart_decoder_feed(&decoder, wire[k], &decoded, &error)) {
                case STEWART_FEED_MESSAGE:
                    answered = stewart_session_handle(&session, &decoded, clock_zero, NULL, &reply);
                    break;
                case STEWART_FEED_ERROR:
                    answered = stewart_session_handle_decode_error(&session, &error, &reply);
                    break;
                default:
                    break;
                }
                if (!answered) {
                    continue;
                }
                if (replies >= expect->count || !reply_matches(expect->items[replies], &reply)) {
                    mismatches++;
                    fprintf(stderr, "session %s, step %zu (%s): unexpected reply %zu\n",
                            current_vector, s, string(step, "what"), replies);
                    print_reply(&reply);
                }
                commands += reply.type == STEWART_MSG_COMMAND;
                replies++;
            }
            if (replies != expect->count) {
                mismatches++;
                fprintf(stderr, "session %s, step %zu (%s): %zu replies, expected %zu\n",
                        current_vector, s, string(step, "what"), replies, expect->count);
            }
            check_count++;
        }
        check_failures += mismatches;
        printf("  session %-40s %s (%zu steps)\n", current_vector, mismatches ? "FAILED" : "ok",
               steps->count);
    }
    CHECK(commands >= 150u);
}

int main(int argc, char **argv)
{
    char *text;
    json_value *root;
    const json_value *vectors;
    const json_value *crc;
    size_t error_offset = 0;
    size_t i;
    unsigned seen_types = 0;
    if (argc != 2) {
        fprintf(stderr, "usage: test_vectors <frames.json>\n");
        return 2;
    }
    text = json_read_file(argv[1]);
    if (text == NULL) {
        fprintf(stderr, "test_vectors: cannot read %s\n", argv[1]);
        return 2;
    }
    root = json_parse(text, &error_offset);
    if (root == NULL) {
        fprintf(stderr, "test_vectors: %s: JSON syntax error at byte %zu\n", argv[1], error_offset);
        return 2;
    }
    CHECK_INT(number(root, "protocol_version"), STEWART_PROTOCOL_VERSION);
    crc = need(root, "crc", JSON_OBJECT);
    if (crc != NULL) {
        char check_hex[8];
        snprintf(check_hex, sizeof check_hex, "%04x",
                 stewart_crc16((const uint8_t *)"123456789", 9));
        CHECK(strcmp(check_hex, string(crc, "check_123456789")) == 0);
    }
    vectors = need(root, "vectors", JSON_ARRAY);
    if (vectors == NULL) {
        json_free(root);
        free(text);
        return check_report("test_vectors");
    }
    for (i = 0; i < vectors->count; i++) {
        const json_value *vector = vectors->items[i];
        const json_value *json_message;
        stewart_message expected;
        stewart_message decoded;
        stewart_decoder decoder;
        stewart_decode_error error;
        uint8_t wire[2 * STEWART_MAX_FRAME_BYTES];
        uint8_t encoded[STEWART_MAX_FRAME_BYTES];
        size_t wire_len;
        size_t encoded_len = 0;
        size_t k;
        int messages = 0;
        int errors = 0;
        current_vector = string(vector, "name");
        json_message = need(vector, "message", JSON_OBJECT);
        if (json_message == NULL) {
            continue;
        }
        wire_len = hex_to_bytes(string(vector, "frame_hex"), wire, sizeof wire);
        if (!implemented_in_c(json_message)) {
            check_refused_as_unknown_controller(wire, wire_len);
            printf("  %-45s refused as unknown controller (not in C)\n", current_vector);
            continue;
        }
        message_from_json(json_message, &expected);

        /* (1) the encoder reproduces the frame byte for byte. */
        CHECK_INT(stewart_encode_frame(&expected, encoded, sizeof encoded, &encoded_len),
                  STEWART_ENCODE_OK);
        if (encoded_len != wire_len || memcmp(encoded, wire, wire_len) != 0) {
            check_failures++;
            fprintf(stderr, "vector %s: encoded frame differs\n", current_vector);
            print_hex("expected", wire, wire_len);
            print_hex("encoded ", encoded, encoded_len);
        }
        check_count++;

        /* (2) the streaming decoder, fed byte by byte, yields exactly one equal message. */
        stewart_decoder_init(&decoder);
        for (k = 0; k < wire_len; k++) {
            switch (stewart_decoder_feed(&decoder, wire[k], &decoded, &error)) {
            case STEWART_FEED_MESSAGE:
                messages++;
                CHECK(k == wire_len - 1);
                break;
            case STEWART_FEED_ERROR:
                errors++;
                fprintf(stderr, "vector %s: decode error %d\n", current_vector, (int)error.status);
                break;
            default:
                break;
            }
        }
        CHECK_INT(messages, 1);
        CHECK_INT(errors, 0);
        if (messages == 1 && !messages_equal(&decoded, &expected)) {
            check_failures++;
            fprintf(stderr, "vector %s: decoded fields differ from the JSON message\n",
                    current_vector);
        }
        check_count++;
        if (expected.type < 0x80) {
            seen_types |= 1u << (expected.type & 0x1Fu);
        }
        printf("  %-45s ok (%zu bytes)\n", current_vector, wire_len);
    }
    /* Every message type must be covered by at least one vector. */
    CHECK((seen_types & (1u << STEWART_MSG_HANDSHAKE)) != 0u);
    CHECK((seen_types & (1u << STEWART_MSG_HANDSHAKE_ACK)) != 0u);
    CHECK((seen_types & (1u << (STEWART_MSG_PLANT_SAMPLE & 0x1F))) != 0u);
    CHECK((seen_types & (1u << (STEWART_MSG_PLANT_POSE & 0x1F))) != 0u);
    CHECK((seen_types & (1u << (STEWART_MSG_COMMAND & 0x1F))) != 0u);
    CHECK((seen_types & (1u << (STEWART_MSG_ERROR & 0x1F))) != 0u);
    CHECK((seen_types & (1u << (STEWART_MSG_RESET & 0x1F))) != 0u);
    CHECK(vectors->count >= 10u);
    check_decode_errors(root);
    check_sessions(root);
    json_free(root);
    free(text);
    return check_report("test_vectors");
}
