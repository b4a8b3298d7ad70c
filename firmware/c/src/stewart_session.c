/* Controller-side session state machine (PROTOCOL.md §5.2); see stewart_session.h. */
#include "stewart_session.h"

#include "stewart_bytes.h"

void stewart_session_init(stewart_session *session)
{
    stewart_zero_bytes(session, sizeof *session);
    session->running = false;
}

static void error_reply(stewart_message *reply, uint8_t code, uint32_t detail)
{
    stewart_zero_bytes(reply, sizeof *reply);
    reply->type = STEWART_MSG_ERROR;
    reply->body.error.code = code;
    reply->body.error.detail = detail;
    reply->body.error.text_len = 0;
}

/* Valid config: fresh controller, Ack. Invalid: Error 3 and the session is dropped. */
static void open_session(stewart_session *session, const stewart_handshake *handshake,
                         stewart_message *reply)
{
    stewart_config_error config_error;
    session->running = false;
    if (!stewart_controller_init(&session->controller, &handshake->controller, &config_error)) {
        error_reply(reply, STEWART_ERROR_INVALID_CONFIG, 0);
        reply->body.error.text_len = (uint8_t)stewart_config_error_format(
            &config_error, reply->body.error.text, STEWART_ERROR_TEXT_MAX_BYTES);
        return;
    }
    session->running = true;
    session->period_us = handshake->period_us;
    session->pose_stream = handshake->pose_stream;
    session->tracker.has_last = false;
    session->tracker.last = 0;
    session->has_pose = false;
    session->has_last_command = false;
    session->pipelined = handshake->pipelined;
    session->leg_origin_um = handshake->leg_origin_um;
    stewart_zero_bytes(session->has_reference, sizeof session->has_reference);
    session->has_last_compact = false;
    session->compact_count = 0;
    stewart_zero_bytes(reply, sizeof *reply);
    reply->type = STEWART_MSG_HANDSHAKE_ACK;
    reply->body.handshake_ack.controller_kind = session->controller.kind;
    reply->body.handshake_ack.pipelined = handshake->pipelined;
}

/* (k − l) mod 252 */
static uint8_t compact_steps(uint8_t l, uint8_t k)
{
    return (uint8_t)(((unsigned)k + STEWART_COMPACT_SEQUENCE_MODULUS - (unsigned)l) %
                     STEWART_COMPACT_SEQUENCE_MODULUS);
}

/* A CompactSample (§13.5). */
static void answer_compact(stewart_session *session, const stewart_compact_sample *sample,
                           stewart_clock_us_fn clock, void *context, stewart_message *reply)
{
    stewart_control_input input;
    float voltage_v[STEWART_LEG_COUNT];
    uint32_t start_us;
    uint32_t end_us;
    int32_t measured_um;
    size_t i;
    size_t leg;
    stewart_compact_command *command = &session->last_compact_command;
    if (!session->running) {
        error_reply(reply, STEWART_ERROR_NOT_READY, sample->sequence);
        return;
    }
    if (!session->pipelined) {
        error_reply(reply, STEWART_ERROR_UNEXPECTED_MESSAGE, STEWART_MSG_COMPACT_SAMPLE);
        return;
    }
    if (!session->has_last_compact) {
        session->compact_count = sample->sequence;
    } else if (sample->sequence == session->last_compact_sequence) {
        reply->type = STEWART_MSG_COMPACT_COMMAND;
        reply->body.compact_command = *command;
        return;
    } else {
        uint8_t steps = compact_steps(session->last_compact_sequence, sample->sequence);
        if ((unsigned)(steps - 1u) >= STEWART_COMPACT_SEQUENCE_MODULUS / 2u) {
            error_reply(reply, STEWART_ERROR_STALE_SEQUENCE, sample->sequence);
            return;
        }
        session->compact_count += steps;
    }
    session->has_last_compact = true;
    session->last_compact_sequence = sample->sequence;
    leg = (size_t)(sample->sequence % STEWART_LEG_COUNT);
    session->reference_um[leg] = session->leg_origin_um + (int32_t)sample->reference_offset_um;
    session->has_reference[leg] = true;
    input.t_s = stewart_s_from_us(session->compact_count * session->period_us);
    for (i = 0; i < STEWART_LEG_COUNT; i++) {
        measured_um = session->leg_origin_um + (int32_t)sample->measured_offset_um[i];
        input.measured_leg_m[i] = stewart_m_from_um(measured_um);
        input.reference_leg_m[i] = stewart_m_from_um(
            session->has_reference[i] ? session->reference_um[i] : measured_um);
    }
    input.has_pose = false;
    start_us = clock != NULL ? clock(context) : 0u;
    stewart_controller_update(&session->controller, &input, voltage_v);
    end_us = clock != NULL ? clock(context) : 0u;
    command->sequence = sample->sequence;
    for (i = 0; i < STEWART_LEG_COUNT; i++) {
        command->voltage_mv[i] = stewart_mv_from_v(voltage_v[i]);
    }
    command->compute_time_us =
        (end_us - start_us) > 255u ? (uint8_t)255u : (uint8_t)(end_us - start_us);
    reply->type = STEWART_MSG_COMPACT_COMMAND;
    reply->body.compact_command = *command;
}

static void answer_sample(stewart_session *session, const stewart_plant_sample *sample,
                          stewart_clock_us_fn clock, void *context, stewart_message *reply)
{
    stewart_control_input input;
    float voltage_v[STEWART_LEG_COUNT];
    uint32_t start_us;
    uint32_t end_us;
    const stewart_plant_pose *pose;
    if (!session->running) {
        error_reply(reply, STEWART_ERROR_NOT_READY, sample->sequence);
        return;
    }
    if (session->pipelined) {
        error_reply(reply, STEWART_ERROR_UNEXPECTED_MESSAGE, STEWART_MSG_PLANT_SAMPLE);
        return;
    }
    switch (stewart_sequence_observe(&session->tracker, sample->sequence)) {
    case STEWART_SEQUENCE_DUPLICATE:
        /* A retransmitted sample: the command was lost. Resend it, do not step again. */
        if (session->has_last_command) {
            reply->type = STEWART_MSG_COMMAND;
            reply->body.command = session->last_command;
            return;
        }
        break;
    case STEWART_SEQUENCE_STALE:
        error_reply(reply, STEWART_ERROR_STALE_SEQUENCE, sample->sequence);
        return;
    case STEWART_SEQUENCE_NEXT:
    case STEWART_SEQUENCE_GAP:
    default:
        break;
    }
    pose = session->pose_stream && session->has_pose && session->pose.sequence == sample->sequence
               ? &session->pose
               : NULL;
    stewart_control_input_from_sample(sample, pose, &input);
    start_us = clock != NULL ? clock(context) : 0u;
    stewart_controller_update(&session->controller, &input, voltage_v);
    end_us = clock != NULL ? clock(context) : 0u;
    stewart_command_from_voltages(sample->sequence, voltage_v, (uint32_t)(end_us - start_us),
                                  &session->last_command);
    session->has_last_command = true;
    reply->type = STEWART_MSG_COMMAND;
    reply->body.command = session->last_command;
}

bool stewart_session_handle(stewart_session *session, const stewart_message *message,
                            stewart_clock_us_fn clock, void *context, stewart_message *reply)
{
    switch (message->type) {
    case STEWART_MSG_HANDSHAKE:
        open_session(session, &message->body.handshake, reply);
        return true;
    case STEWART_MSG_RESET:
        session->running = false;
        return false;
    case STEWART_MSG_PLANT_POSE:
        if (session->running) {
            session->pose = message->body.plant_pose;
            session->has_pose = true;
        }
        return false;
    case STEWART_MSG_PLANT_SAMPLE:
        answer_sample(session, &message->body.plant_sample, clock, context, reply);
        return true;
    case STEWART_MSG_COMPACT_SAMPLE:
        answer_compact(session, &message->body.compact_sample, clock, context, reply);
        return true;
    case STEWART_MSG_ERROR:
        /* An error report from the plant ends nothing by itself; the plant resets if needed. */
        return false;
    case STEWART_MSG_HANDSHAKE_ACK:
    case STEWART_MSG_COMMAND:
    default:
        error_reply(reply, STEWART_ERROR_UNEXPECTED_MESSAGE, message->type);
        return true;
    }
}

bool stewart_session_handle_decode_error(const stewart_session *session,
                                         const stewart_decode_error *error,
                                         stewart_message *reply)
{
    uint8_t code;
    uint32_t detail;
    switch (error->status) {
    case STEWART_DECODE_UNSUPPORTED_VERSION:
        code = STEWART_ERROR_UNSUPPORTED_VERSION;
        detail = error->value;
        break;
    case STEWART_DECODE_UNKNOWN_CONTROLLER:
        code = STEWART_ERROR_UNKNOWN_CONTROLLER;
        detail = error->value;
        break;
    default:
        if (!session->running) {
            return false; /* line noise at boot */
        }
        code = STEWART_ERROR_DECODE_FAILED;
        detail = (uint32_t)error->status;
        break;
    }
    error_reply(reply, code, detail);
    reply->body.error.text_len = (uint8_t)stewart_decode_error_format(
        error, reply->body.error.text, STEWART_ERROR_TEXT_MAX_BYTES);
    return true;
}
