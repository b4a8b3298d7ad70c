/*
 * The controller-side state machine (PROTOCOL.md §5.2), table row by table row, with the
 * commands checked against the PID formula computed here independently.
 */
#include "check.h"
#include "stewart_session.h"

static uint32_t fake_clock_us = 0;
static uint32_t ticking_clock(void *context)
{
    (void)context;
    fake_clock_us += 17u; /* each read advances: compute time = 17 µs */
    return fake_clock_us;
}

static stewart_message handshake(uint8_t kind, float period_s)
{
    stewart_message m;
    memset(&m, 0, sizeof m);
    m.type = STEWART_MSG_HANDSHAKE;
    m.body.handshake.period_us = 10000;
    m.body.handshake.pacing = STEWART_PACING_LOCKSTEP;
    m.body.handshake.controller.kind = kind;
    if (kind == STEWART_CONTROLLER_PID) {
        stewart_pid_config_default(&m.body.handshake.controller.config.pid, 2.0f, 0.5f, 0.25f,
                                   period_s);
    } else {
        size_t leg;
        m.body.handshake.controller.config.open_loop.source = STEWART_OPEN_LOOP_CONSTANT;
        for (leg = 0; leg < STEWART_LEG_COUNT; leg++) {
            m.body.handshake.controller.config.open_loop.voltage_v[leg] = 1.0f;
        }
    }
    return m;
}

/* Sample k with every leg measured at y_um and referenced at 1 m. */
static stewart_message sample(uint16_t sequence, int32_t y_um)
{
    stewart_message m;
    size_t leg;
    memset(&m, 0, sizeof m);
    m.type = STEWART_MSG_PLANT_SAMPLE;
    m.body.plant_sample.sequence = sequence;
    m.body.plant_sample.time_us = 10000u * sequence;
    for (leg = 0; leg < STEWART_LEG_COUNT; leg++) {
        m.body.plant_sample.measured_leg_um[leg] = y_um;
        m.body.plant_sample.reference_leg_um[leg] = 1000000;
    }
    return m;
}

static void expect_error(const stewart_message *reply, uint8_t code, uint32_t detail)
{
    CHECK_INT(reply->type, STEWART_MSG_ERROR);
    CHECK_INT(reply->body.error.code, code);
    CHECK_INT(reply->body.error.detail, detail);
}

/* What the frame carrying `payload` (CRC appended here) makes the session answer. */
static bool reply_to_raw(stewart_session *session, uint8_t *payload, size_t len,
                         stewart_message *reply)
{
    uint8_t frame[STEWART_MAX_FRAME_BYTES];
    const uint16_t crc = stewart_crc16(payload, len);
    size_t frame_len;
    size_t i;
    stewart_decoder decoder;
    stewart_message message;
    stewart_decode_error error;
    bool answered = false;
    payload[len] = (uint8_t)(crc & 0xFFu);
    payload[len + 1u] = (uint8_t)(crc >> 8);
    frame_len = stewart_cobs_encode(payload, len + 2u, frame, sizeof frame);
    frame[frame_len++] = 0;
    stewart_decoder_init(&decoder);
    for (i = 0; i < frame_len; i++) {
        switch (stewart_decoder_feed(&decoder, frame[i], &message, &error)) {
        case STEWART_FEED_MESSAGE:
            answered = stewart_session_handle(session, &message, ticking_clock, NULL, reply);
            break;
        case STEWART_FEED_ERROR:
            answered = stewart_session_handle_decode_error(session, &error, reply);
            break;
        default:
            break;
        }
    }
    return answered;
}

int main(void)
{
    stewart_session session;
    stewart_message m;
    stewart_message reply;
    stewart_session_init(&session);

    /* AWAITING: a sample → Error 4 (not ready), detail = sequence. */
    m = sample(5, 0);
    CHECK(stewart_session_handle(&session, &m, ticking_clock, NULL, &reply));
    expect_error(&reply, STEWART_ERROR_NOT_READY, 5);

    /* AWAITING: frame errors are line noise, no reply. */
    {
        uint8_t payload[8] = {0x10, 1, 2, 3};
        stewart_decode_error error;
        memset(&error, 0, sizeof error);
        error.status = STEWART_DECODE_CRC;
        CHECK(!stewart_session_handle_decode_error(&session, &error, &reply));
        CHECK(!reply_to_raw(&session, payload, 4, &reply)); /* BadLength, ignored */
    }

    /* Invalid config → Error 3 with the text of the shared vector `error_invalid_config`. */
    m = handshake(STEWART_CONTROLLER_PID, 0.0f);
    CHECK(stewart_session_handle(&session, &m, ticking_clock, NULL, &reply));
    expect_error(&reply, STEWART_ERROR_INVALID_CONFIG, 0);
    CHECK(reply.body.error.text_len == strlen("`period_s`: must be a finite period > 0 s") &&
          memcmp(reply.body.error.text, "`period_s`: must be a finite period > 0 s",
                 reply.body.error.text_len) == 0);
    CHECK(!session.running);

    /* Valid handshake → Ack with the kind; RUNNING. */
    m = handshake(STEWART_CONTROLLER_PID, 0.5f);
    CHECK(stewart_session_handle(&session, &m, ticking_clock, NULL, &reply));
    CHECK_INT(reply.type, STEWART_MSG_HANDSHAKE_ACK);
    CHECK_INT(reply.body.handshake_ack.controller_kind, STEWART_CONTROLLER_PID);
    CHECK(session.running);

    /* Samples → Commands with the echoed sequence and the PID of test_pid (eq. 21):
     * r = 1 m, y = 0, 0.5, 0.75 m → 2.75, 1.125, 0.8125 V. */
    {
        const int32_t y_um[3] = {0, 500000, 750000};
        const int16_t expected_mv[3] = {2750, 1125, 813}; /* 812.5 rounds away from zero */
        uint16_t k;
        for (k = 0; k < 3; k++) {
            m = sample((uint16_t)(100 + k), y_um[k]);
            CHECK(stewart_session_handle(&session, &m, ticking_clock, NULL, &reply));
            CHECK_INT(reply.type, STEWART_MSG_COMMAND);
            CHECK_INT(reply.body.command.sequence, 100 + k);
            CHECK_INT(reply.body.command.voltage_mv[0], expected_mv[k]);
            CHECK_INT(reply.body.command.voltage_mv[5], expected_mv[k]);
            CHECK_INT(reply.body.command.compute_time_us, 17);
            if (k == 1) {
                /* a retransmission of 101 gets the stored command; the law does not run */
                const stewart_command stored = reply.body.command;
                CHECK(stewart_session_handle(&session, &m, ticking_clock, NULL, &reply));
                CHECK(memcmp(&reply.body.command, &stored, sizeof stored) == 0);
            }
        }
    }

    /* Older sample → Error 5; a gap is accepted. */
    m = sample(101, 0);
    CHECK(stewart_session_handle(&session, &m, ticking_clock, NULL, &reply));
    expect_error(&reply, STEWART_ERROR_STALE_SEQUENCE, 101);
    m = sample(110, 1000000);
    CHECK(stewart_session_handle(&session, &m, ticking_clock, NULL, &reply));
    CHECK_INT(reply.type, STEWART_MSG_COMMAND);
    CHECK_INT(reply.body.command.sequence, 110);

    /* RUNNING: a frame error → Error 6 with the decode code (CRC = 4). */
    {
        stewart_decode_error error;
        memset(&error, 0, sizeof error);
        error.status = STEWART_DECODE_CRC;
        CHECK(stewart_session_handle_decode_error(&session, &error, &reply));
        expect_error(&reply, STEWART_ERROR_DECODE_FAILED, 4);
    }

    /* Command or HandshakeAck from the plant → Error 7 with the type byte. */
    memset(&m, 0, sizeof m);
    m.type = STEWART_MSG_COMMAND;
    CHECK(stewart_session_handle(&session, &m, ticking_clock, NULL, &reply));
    expect_error(&reply, STEWART_ERROR_UNEXPECTED_MESSAGE, 0x20);

    /* An Error from the plant is ignored. */
    memset(&m, 0, sizeof m);
    m.type = STEWART_MSG_ERROR;
    CHECK(!stewart_session_handle(&session, &m, ticking_clock, NULL, &reply));

    /* Handshake version 3 → Error 1 (detail 3; version 2 is the pipelined mode, §13); unknown
     * kind 9 → Error 2 (detail 9). */
    {
        uint8_t payload[64] = {0x01, 3, 0, 0, 0x10, 0x27, 0, 0, 1};
        CHECK(reply_to_raw(&session, payload, 9, &reply));
        expect_error(&reply, STEWART_ERROR_UNSUPPORTED_VERSION, 3);
        payload[1] = 1;
        payload[8] = 9;
        CHECK(reply_to_raw(&session, payload, 9, &reply));
        expect_error(&reply, STEWART_ERROR_UNKNOWN_CONTROLLER, 9);
        CHECK(session.running); /* unchanged */
    }

    /* A new handshake while running rebuilds the controller (fresh state): open loop 1 V. */
    m = handshake(STEWART_CONTROLLER_OPEN_LOOP, 0.5f);
    CHECK(stewart_session_handle(&session, &m, ticking_clock, NULL, &reply));
    CHECK_INT(reply.body.handshake_ack.controller_kind, STEWART_CONTROLLER_OPEN_LOOP);
    m = sample(3, 0); /* any first sequence is accepted after a handshake */
    CHECK(stewart_session_handle(&session, &m, ticking_clock, NULL, &reply));
    CHECK_INT(reply.type, STEWART_MSG_COMMAND);
    CHECK_INT(reply.body.command.voltage_mv[2], 1000);

    /* Reset → no reply, back to AWAITING: samples get Error 4 again. */
    memset(&m, 0, sizeof m);
    m.type = STEWART_MSG_RESET;
    CHECK(!stewart_session_handle(&session, &m, ticking_clock, NULL, &reply));
    CHECK(!session.running);
    m = sample(4, 0);
    CHECK(stewart_session_handle(&session, &m, ticking_clock, NULL, &reply));
    expect_error(&reply, STEWART_ERROR_NOT_READY, 4);

    /* Pose stream: the pose with the sample's sequence reaches the controller input. */
    m = handshake(STEWART_CONTROLLER_PID, 0.5f);
    m.body.handshake.pose_stream = true;
    CHECK(stewart_session_handle(&session, &m, ticking_clock, NULL, &reply));
    memset(&m, 0, sizeof m);
    m.type = STEWART_MSG_PLANT_POSE;
    m.body.plant_pose.sequence = 9;
    m.body.plant_pose.position_um[2] = 250000;
    CHECK(!stewart_session_handle(&session, &m, ticking_clock, NULL, &reply));
    CHECK(session.has_pose && session.pose.position_um[2] == 250000);

    /* An invalid config while running drops the session (as the Rust reference does). */
    m = handshake(STEWART_CONTROLLER_PID, -1.0f);
    CHECK(stewart_session_handle(&session, &m, ticking_clock, NULL, &reply));
    expect_error(&reply, STEWART_ERROR_INVALID_CONFIG, 0);
    CHECK(!session.running);

    /* A PlantPose while awaiting a handshake is ignored (no reply, not stored). */
    session.has_pose = false;
    memset(&m, 0, sizeof m);
    m.type = STEWART_MSG_PLANT_POSE;
    CHECK(!stewart_session_handle(&session, &m, ticking_clock, NULL, &reply));
    CHECK(!session.has_pose);

    /* A HandshakeAck from the plant → Error 7 with its type byte, in any state. */
    memset(&m, 0, sizeof m);
    m.type = STEWART_MSG_HANDSHAKE_ACK;
    m.body.handshake_ack.controller_kind = STEWART_CONTROLLER_PID;
    CHECK(stewart_session_handle(&session, &m, ticking_clock, NULL, &reply));
    expect_error(&reply, STEWART_ERROR_UNEXPECTED_MESSAGE, 0x02);
    return check_report("test_session");
}
