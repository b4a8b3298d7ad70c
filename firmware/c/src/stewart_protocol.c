/* Wire protocol v1: CRC, COBS, message layout, streaming decoder, quantisation, sequence
 * numbers (firmware/protocol/PROTOCOL.md); see stewart_protocol.h. */
#include "stewart_protocol.h"

#include "stewart_bytes.h"

/* ---- CRC-16/CCITT-FALSE (§2.2) ------------------------------------------------------------- */

/* Table of the CRC of each byte value shifted into the high byte (poly 0x1021): entry i is the
 * bitwise algorithm of PROTOCOL.md §2.2 run on (i << 8); tests/test_decoder_robustness.c checks
 * the table against that bitwise loop. 512 bytes of flash for one lookup per byte. */
static const uint16_t crc16_table[256] = {
    0x0000u, 0x1021u, 0x2042u, 0x3063u, 0x4084u, 0x50A5u, 0x60C6u, 0x70E7u,
    0x8108u, 0x9129u, 0xA14Au, 0xB16Bu, 0xC18Cu, 0xD1ADu, 0xE1CEu, 0xF1EFu,
    0x1231u, 0x0210u, 0x3273u, 0x2252u, 0x52B5u, 0x4294u, 0x72F7u, 0x62D6u,
    0x9339u, 0x8318u, 0xB37Bu, 0xA35Au, 0xD3BDu, 0xC39Cu, 0xF3FFu, 0xE3DEu,
    0x2462u, 0x3443u, 0x0420u, 0x1401u, 0x64E6u, 0x74C7u, 0x44A4u, 0x5485u,
    0xA56Au, 0xB54Bu, 0x8528u, 0x9509u, 0xE5EEu, 0xF5CFu, 0xC5ACu, 0xD58Du,
    0x3653u, 0x2672u, 0x1611u, 0x0630u, 0x76D7u, 0x66F6u, 0x5695u, 0x46B4u,
    0xB75Bu, 0xA77Au, 0x9719u, 0x8738u, 0xF7DFu, 0xE7FEu, 0xD79Du, 0xC7BCu,
    0x48C4u, 0x58E5u, 0x6886u, 0x78A7u, 0x0840u, 0x1861u, 0x2802u, 0x3823u,
    0xC9CCu, 0xD9EDu, 0xE98Eu, 0xF9AFu, 0x8948u, 0x9969u, 0xA90Au, 0xB92Bu,
    0x5AF5u, 0x4AD4u, 0x7AB7u, 0x6A96u, 0x1A71u, 0x0A50u, 0x3A33u, 0x2A12u,
    0xDBFDu, 0xCBDCu, 0xFBBFu, 0xEB9Eu, 0x9B79u, 0x8B58u, 0xBB3Bu, 0xAB1Au,
    0x6CA6u, 0x7C87u, 0x4CE4u, 0x5CC5u, 0x2C22u, 0x3C03u, 0x0C60u, 0x1C41u,
    0xEDAEu, 0xFD8Fu, 0xCDECu, 0xDDCDu, 0xAD2Au, 0xBD0Bu, 0x8D68u, 0x9D49u,
    0x7E97u, 0x6EB6u, 0x5ED5u, 0x4EF4u, 0x3E13u, 0x2E32u, 0x1E51u, 0x0E70u,
    0xFF9Fu, 0xEFBEu, 0xDFDDu, 0xCFFCu, 0xBF1Bu, 0xAF3Au, 0x9F59u, 0x8F78u,
    0x9188u, 0x81A9u, 0xB1CAu, 0xA1EBu, 0xD10Cu, 0xC12Du, 0xF14Eu, 0xE16Fu,
    0x1080u, 0x00A1u, 0x30C2u, 0x20E3u, 0x5004u, 0x4025u, 0x7046u, 0x6067u,
    0x83B9u, 0x9398u, 0xA3FBu, 0xB3DAu, 0xC33Du, 0xD31Cu, 0xE37Fu, 0xF35Eu,
    0x02B1u, 0x1290u, 0x22F3u, 0x32D2u, 0x4235u, 0x5214u, 0x6277u, 0x7256u,
    0xB5EAu, 0xA5CBu, 0x95A8u, 0x8589u, 0xF56Eu, 0xE54Fu, 0xD52Cu, 0xC50Du,
    0x34E2u, 0x24C3u, 0x14A0u, 0x0481u, 0x7466u, 0x6447u, 0x5424u, 0x4405u,
    0xA7DBu, 0xB7FAu, 0x8799u, 0x97B8u, 0xE75Fu, 0xF77Eu, 0xC71Du, 0xD73Cu,
    0x26D3u, 0x36F2u, 0x0691u, 0x16B0u, 0x6657u, 0x7676u, 0x4615u, 0x5634u,
    0xD94Cu, 0xC96Du, 0xF90Eu, 0xE92Fu, 0x99C8u, 0x89E9u, 0xB98Au, 0xA9ABu,
    0x5844u, 0x4865u, 0x7806u, 0x6827u, 0x18C0u, 0x08E1u, 0x3882u, 0x28A3u,
    0xCB7Du, 0xDB5Cu, 0xEB3Fu, 0xFB1Eu, 0x8BF9u, 0x9BD8u, 0xABBBu, 0xBB9Au,
    0x4A75u, 0x5A54u, 0x6A37u, 0x7A16u, 0x0AF1u, 0x1AD0u, 0x2AB3u, 0x3A92u,
    0xFD2Eu, 0xED0Fu, 0xDD6Cu, 0xCD4Du, 0xBDAAu, 0xAD8Bu, 0x9DE8u, 0x8DC9u,
    0x7C26u, 0x6C07u, 0x5C64u, 0x4C45u, 0x3CA2u, 0x2C83u, 0x1CE0u, 0x0CC1u,
    0xEF1Fu, 0xFF3Eu, 0xCF5Du, 0xDF7Cu, 0xAF9Bu, 0xBFBAu, 0x8FD9u, 0x9FF8u,
    0x6E17u, 0x7E36u, 0x4E55u, 0x5E74u, 0x2E93u, 0x3EB2u, 0x0ED1u, 0x1EF0u,
};

uint16_t stewart_crc16(const uint8_t *data, size_t len)
{
    uint16_t crc = 0xFFFFu;
    size_t i;
    for (i = 0; i < len; i++) {
        crc = (uint16_t)((uint16_t)(crc << 8) ^ crc16_table[((crc >> 8) ^ data[i]) & 0xFFu]);
    }
    return crc;
}

/* ---- COBS (§2.3) ------------------------------------------------------------------------------ */

size_t stewart_cobs_encode(const uint8_t *input, size_t len, uint8_t *output,
                           size_t output_capacity)
{
    size_t code_index = 0;
    size_t write = 1;
    uint8_t code = 1;
    size_t i;
    if (output_capacity < 1u) {
        return 0;
    }
    for (i = 0; i < len; i++) {
        const uint8_t byte = input[i];
        if (byte != 0u) {
            if (write >= output_capacity) {
                return 0;
            }
            output[write++] = byte;
            code++;
        }
        /* A zero ends the block; so does a full block (254 data bytes) that more input follows.
         * A full block at the very end needs no extra code byte (canonical form). */
        if (byte == 0u || (code == 0xFFu && i + 1u < len)) {
            if (write >= output_capacity) {
                return 0;
            }
            output[code_index] = code;
            code_index = write++;
            code = 1;
        }
    }
    output[code_index] = code;
    return write;
}

bool stewart_cobs_decode_in_place(uint8_t *buffer, size_t len, size_t *decoded_len)
{
    size_t read = 0;
    size_t write = 0;
    while (read < len) {
        const size_t code = buffer[read];
        size_t j;
        if (code == 0u || code > len - read) {
            return false;
        }
        read++;
        for (j = 1; j < code; j++) {
            const uint8_t byte = buffer[read++];
            if (byte == 0u) {
                return false;
            }
            buffer[write++] = byte;
        }
        if (code < 0xFFu && read < len) {
            buffer[write++] = 0;
        }
    }
    *decoded_len = write;
    return true;
}

/* ---- little-endian primitives ---------------------------------------------------------------- */

/* Appends to a bounded buffer; `ok` turns false (and stays false) once it would overflow. */
typedef struct {
    uint8_t *bytes;
    size_t capacity;
    size_t len;
    bool ok;
} writer;

static void put_u8(writer *w, uint8_t value)
{
    if (w->ok && w->len < w->capacity) {
        w->bytes[w->len++] = value;
    } else {
        w->ok = false;
    }
}

static void put_u16(writer *w, uint16_t value)
{
    put_u8(w, (uint8_t)(value & 0xFFu));
    put_u8(w, (uint8_t)(value >> 8));
}

static void put_u32(writer *w, uint32_t value)
{
    put_u16(w, (uint16_t)(value & 0xFFFFu));
    put_u16(w, (uint16_t)(value >> 16));
}

static void put_f32(writer *w, float value)
{
    put_u32(w, stewart_f32_bits(value));
}

/* Signed 24-bit little-endian; false when out of range. */
static bool put_i24(writer *w, int32_t value)
{
    uint32_t bits;
    if (value < STEWART_I24_MIN || value > STEWART_I24_MAX) {
        return false;
    }
    bits = (uint32_t)value;
    put_u8(w, (uint8_t)(bits & 0xFFu));
    put_u8(w, (uint8_t)((bits >> 8) & 0xFFu));
    put_u8(w, (uint8_t)((bits >> 16) & 0xFFu));
    return true;
}

/* Reads from a bounded buffer; `ok` turns false once a read runs past the end (reads zeros). */
typedef struct {
    const uint8_t *bytes;
    size_t len;
    size_t pos;
    bool ok;
} reader;

static uint8_t get_u8(reader *r)
{
    if (r->pos < r->len) {
        return r->bytes[r->pos++];
    }
    r->ok = false;
    return 0;
}

static uint16_t get_u16(reader *r)
{
    const uint16_t low = get_u8(r);
    const uint16_t high = get_u8(r);
    return (uint16_t)(low | (uint16_t)(high << 8));
}

static uint32_t get_u32(reader *r)
{
    const uint32_t low = get_u16(r);
    const uint32_t high = get_u16(r);
    return low | (high << 16);
}

static float get_f32(reader *r)
{
    return stewart_f32_from_bits(get_u32(r));
}

static int32_t get_i24(reader *r)
{
    const uint32_t b0 = get_u8(r);
    const uint32_t b1 = get_u8(r);
    const uint32_t b2 = get_u8(r);
    const uint32_t bits = b0 | (b1 << 8) | (b2 << 16);
    /* Sign-extend bit 23 without relying on implementation-defined shifts. */
    return (bits & 0x800000u) != 0u ? (int32_t)(bits - 0x800000u) - (int32_t)0x800000
                                    : (int32_t)bits;
}

static int16_t get_i16(reader *r)
{
    const uint16_t bits = get_u16(r);
    return (bits & 0x8000u) != 0u ? (int16_t)((int32_t)bits - 65536) : (int16_t)bits;
}

static uint16_t i16_bits(int16_t value)
{
    return value < 0 ? (uint16_t)((int32_t)value + 65536) : (uint16_t)value;
}

/* ---- configuration bodies (§6) ---------------------------------------------------------------- */

static stewart_encode_status encode_pid_config(writer *w, const stewart_pid_config *config)
{
    uint8_t anti_windup;
    float gain = 0.0f;
    if ((config->form != STEWART_PID_FORM_EQ21 && config->form != STEWART_PID_FORM_ALGORITHM1) ||
        (config->derivative != STEWART_PID_DERIVATIVE_ON_ERROR &&
         config->derivative != STEWART_PID_DERIVATIVE_ON_MEASUREMENT)) {
        return STEWART_ENCODE_BAD_FIELD;
    }
    switch (config->anti_windup) {
    case STEWART_ANTI_WINDUP_OFF:
        anti_windup = 0;
        break;
    case STEWART_ANTI_WINDUP_CLAMP:
        anti_windup = 1;
        break;
    case STEWART_ANTI_WINDUP_BACK_CALCULATION:
        anti_windup = 2;
        gain = config->back_calculation_gain;
        break;
    default:
        return STEWART_ENCODE_BAD_FIELD;
    }
    put_f32(w, config->kp);
    put_f32(w, config->ki);
    put_f32(w, config->kd);
    put_f32(w, config->period_s);
    put_f32(w, config->output_limit_v);
    put_f32(w, config->derivative_filter_tau_s);
    put_u8(w, (uint8_t)config->form);
    put_u8(w, (uint8_t)config->derivative);
    put_u8(w, anti_windup);
    put_f32(w, gain);
    return STEWART_ENCODE_OK;
}

static void put_f32x6(writer *w, const float values[STEWART_LEG_COUNT])
{
    size_t i;
    for (i = 0; i < STEWART_LEG_COUNT; i++) {
        put_f32(w, values[i]);
    }
}

static stewart_encode_status encode_open_loop_config(writer *w,
                                                     const stewart_open_loop_config *config)
{
    size_t leg;
    size_t j;
    switch (config->source) {
    case STEWART_OPEN_LOOP_CONSTANT:
        put_u8(w, 0);
        put_f32x6(w, config->voltage_v);
        return STEWART_ENCODE_OK;
    case STEWART_OPEN_LOOP_STEP:
        put_u8(w, 1);
        put_f32(w, config->time_s);
        put_f32x6(w, config->before_v);
        put_f32x6(w, config->after_v);
        return STEWART_ENCODE_OK;
    case STEWART_OPEN_LOOP_SCHEDULE:
        if (config->interpolation != STEWART_INTERPOLATION_HOLD &&
            config->interpolation != STEWART_INTERPOLATION_LINEAR) {
            return STEWART_ENCODE_BAD_FIELD;
        }
        put_u8(w, 2);
        put_u8(w, (uint8_t)config->interpolation);
        for (leg = 0; leg < STEWART_LEG_COUNT; leg++) {
            const stewart_leg_schedule *schedule = &config->legs[leg];
            if (schedule->count > STEWART_OPEN_LOOP_MAX_BREAKPOINTS) {
                return STEWART_ENCODE_BAD_FIELD;
            }
            put_u8(w, schedule->count);
            for (j = 0; j < schedule->count; j++) {
                put_f32(w, schedule->points[j].t_s);
                put_f32(w, schedule->points[j].voltage_v);
            }
        }
        return STEWART_ENCODE_OK;
    default:
        return STEWART_ENCODE_BAD_FIELD;
    }
}

static void config_error(stewart_decode_error *error, stewart_config_codec_reason reason,
                         const char *field, uint32_t value)
{
    error->status = STEWART_DECODE_CONFIG;
    error->config_reason = reason;
    error->field = field;
    error->value = value;
}

static bool decode_pid_config(reader *r, stewart_pid_config *config, stewart_decode_error *error)
{
    uint8_t form;
    uint8_t derivative;
    uint8_t anti_windup;
    config->kp = get_f32(r);
    config->ki = get_f32(r);
    config->kd = get_f32(r);
    config->period_s = get_f32(r);
    config->output_limit_v = get_f32(r);
    config->derivative_filter_tau_s = get_f32(r);
    form = get_u8(r);
    if (r->ok && form > 1u) {
        config_error(error, STEWART_CONFIG_CODEC_BAD_ENUM, "form", form);
        return false;
    }
    derivative = get_u8(r);
    if (r->ok && derivative > 1u) {
        config_error(error, STEWART_CONFIG_CODEC_BAD_ENUM, "derivative", derivative);
        return false;
    }
    anti_windup = get_u8(r);
    config->back_calculation_gain = get_f32(r);
    if (!r->ok) {
        config_error(error, STEWART_CONFIG_CODEC_TRUNCATED, NULL, 0);
        return false;
    }
    if (anti_windup > 2u) {
        config_error(error, STEWART_CONFIG_CODEC_BAD_ENUM, "anti_windup", anti_windup);
        return false;
    }
    config->form = (stewart_pid_form)form;
    config->derivative = (stewart_pid_derivative)derivative;
    config->anti_windup = (stewart_anti_windup)anti_windup;
    if (config->anti_windup != STEWART_ANTI_WINDUP_BACK_CALCULATION) {
        config->back_calculation_gain = 0.0f;
    }
    return true;
}

static void get_f32x6(reader *r, float values[STEWART_LEG_COUNT])
{
    size_t i;
    for (i = 0; i < STEWART_LEG_COUNT; i++) {
        values[i] = get_f32(r);
    }
}

static bool decode_open_loop_config(reader *r, stewart_open_loop_config *config,
                                    stewart_decode_error *error)
{
    uint8_t source;
    size_t leg;
    size_t j;
    stewart_zero_bytes(config, sizeof *config);
    source = get_u8(r);
    switch (source) {
    case 0:
        config->source = STEWART_OPEN_LOOP_CONSTANT;
        get_f32x6(r, config->voltage_v);
        break;
    case 1:
        config->source = STEWART_OPEN_LOOP_STEP;
        config->time_s = get_f32(r);
        get_f32x6(r, config->before_v);
        get_f32x6(r, config->after_v);
        break;
    case 2: {
        const uint8_t interpolation = get_u8(r);
        config->source = STEWART_OPEN_LOOP_SCHEDULE;
        if (r->ok && interpolation > 1u) {
            config_error(error, STEWART_CONFIG_CODEC_BAD_ENUM, "interpolation", interpolation);
            return false;
        }
        config->interpolation = (stewart_interpolation)interpolation;
        for (leg = 0; leg < STEWART_LEG_COUNT && r->ok; leg++) {
            const uint8_t count = get_u8(r);
            if (count > STEWART_OPEN_LOOP_MAX_BREAKPOINTS) {
                config_error(error, STEWART_CONFIG_CODEC_TOO_MANY, "legs", count);
                return false;
            }
            config->legs[leg].count = count;
            for (j = 0; j < count; j++) {
                config->legs[leg].points[j].t_s = get_f32(r);
                config->legs[leg].points[j].voltage_v = get_f32(r);
            }
        }
        break;
    }
    default:
        if (r->ok) {
            config_error(error, STEWART_CONFIG_CODEC_BAD_ENUM, "source", source);
            return false;
        }
        break;
    }
    if (!r->ok) {
        config_error(error, STEWART_CONFIG_CODEC_TRUNCATED, NULL, 0);
        return false;
    }
    return true;
}

/* ---- encoding ---------------------------------------------------------------------------------- */

static bool valid_utf8(const uint8_t *text, size_t len);

/* Type byte and fields (no CRC) of `message`. */
static stewart_encode_status write_body(const stewart_message *message, writer *w)
{
    size_t i;
    put_u8(w, message->type);
    switch (message->type) {
    case STEWART_MSG_HANDSHAKE: {
        const stewart_handshake *handshake = &message->body.handshake;
        const stewart_controller_config *controller = &handshake->controller;
        if (handshake->pacing != STEWART_PACING_LOCKSTEP &&
            handshake->pacing != STEWART_PACING_REAL_TIME) {
            return STEWART_ENCODE_BAD_FIELD;
        }
        if (handshake->pipelined) {
            if (handshake->pose_stream || handshake->leg_origin_um < STEWART_I24_MIN ||
                (int64_t)handshake->leg_origin_um + (int64_t)STEWART_LEG_OFFSET_MAX_UM >
                    STEWART_I24_MAX) {
                return STEWART_ENCODE_BAD_FIELD;
            }
            put_u8(w, STEWART_PIPELINED_VERSION);
            put_u8(w, 0u);
            put_u8(w, (uint8_t)handshake->pacing);
            put_u32(w, handshake->period_us);
            put_u8(w, STEWART_MODE_PIPELINED);
            put_u32(w, (uint32_t)handshake->leg_origin_um);
        } else {
            put_u8(w, STEWART_PROTOCOL_VERSION);
            put_u8(w, handshake->pose_stream ? 1u : 0u);
            put_u8(w, (uint8_t)handshake->pacing);
            put_u32(w, handshake->period_us);
        }
        put_u8(w, controller->kind);
        switch (controller->kind) {
        case STEWART_CONTROLLER_PID:
            return encode_pid_config(w, &controller->config.pid);
        case STEWART_CONTROLLER_OPEN_LOOP:
            return encode_open_loop_config(w, &controller->config.open_loop);
        default:
            return STEWART_ENCODE_BAD_FIELD;
        }
    }
    case STEWART_MSG_HANDSHAKE_ACK:
        put_u8(w, message->body.handshake_ack.pipelined ? STEWART_PIPELINED_VERSION
                                                        : STEWART_PROTOCOL_VERSION);
        put_u8(w, message->body.handshake_ack.controller_kind);
        return STEWART_ENCODE_OK;
    case STEWART_MSG_COMPACT_SAMPLE: {
        /* Seven 17-bit fields, least significant bit first, in 15 bytes (§13.3). */
        const stewart_compact_sample *sample = &message->body.compact_sample;
        uint8_t packed[15];
        size_t bit;
        if (sample->sequence >= STEWART_COMPACT_SEQUENCE_MODULUS) {
            return STEWART_ENCODE_BAD_FIELD;
        }
        stewart_zero_bytes(packed, sizeof packed);
        for (bit = 0; bit < 119u; bit++) {
            size_t field = bit / 17u;
            uint32_t value = field < STEWART_LEG_COUNT ? sample->measured_offset_um[field]
                                                       : sample->reference_offset_um;
            if (value > STEWART_LEG_OFFSET_MAX_UM) {
                return STEWART_ENCODE_OUT_OF_RANGE;
            }
            if ((value >> (bit % 17u)) & 1u) {
                packed[bit / 8u] = (uint8_t)(packed[bit / 8u] | (1u << (bit % 8u)));
            }
        }
        put_u8(w, sample->sequence);
        for (i = 0; i < sizeof packed; i++) {
            put_u8(w, packed[i]);
        }
        return STEWART_ENCODE_OK;
    }
    case STEWART_MSG_COMPACT_COMMAND: {
        const stewart_compact_command *command = &message->body.compact_command;
        put_u8(w, command->sequence);
        for (i = 0; i < STEWART_LEG_COUNT; i++) {
            put_u16(w, i16_bits(command->voltage_mv[i]));
        }
        put_u8(w, command->compute_time_us);
        return STEWART_ENCODE_OK;
    }
    case STEWART_MSG_PLANT_SAMPLE: {
        const stewart_plant_sample *sample = &message->body.plant_sample;
        put_u16(w, sample->sequence);
        put_u32(w, sample->time_us);
        for (i = 0; i < STEWART_LEG_COUNT; i++) {
            if (!put_i24(w, sample->measured_leg_um[i])) {
                return STEWART_ENCODE_OUT_OF_RANGE;
            }
        }
        for (i = 0; i < STEWART_LEG_COUNT; i++) {
            if (!put_i24(w, sample->reference_leg_um[i])) {
                return STEWART_ENCODE_OUT_OF_RANGE;
            }
        }
        return STEWART_ENCODE_OK;
    }
    case STEWART_MSG_PLANT_POSE: {
        const stewart_plant_pose *pose = &message->body.plant_pose;
        put_u16(w, pose->sequence);
        for (i = 0; i < 3u; i++) {
            if (!put_i24(w, pose->position_um[i])) {
                return STEWART_ENCODE_OUT_OF_RANGE;
            }
        }
        for (i = 0; i < 3u; i++) {
            if (!put_i24(w, pose->orientation_urad[i])) {
                return STEWART_ENCODE_OUT_OF_RANGE;
            }
        }
        return STEWART_ENCODE_OK;
    }
    case STEWART_MSG_COMMAND: {
        const stewart_command *command = &message->body.command;
        put_u16(w, command->sequence);
        for (i = 0; i < STEWART_LEG_COUNT; i++) {
            put_u16(w, i16_bits(command->voltage_mv[i]));
        }
        put_u16(w, command->compute_time_us);
        return STEWART_ENCODE_OK;
    }
    case STEWART_MSG_ERROR: {
        const stewart_error_report *report = &message->body.error;
        if (report->text_len > STEWART_ERROR_TEXT_MAX_BYTES ||
            !valid_utf8(report->text, report->text_len)) {
            return STEWART_ENCODE_BAD_FIELD;
        }
        put_u8(w, report->code);
        put_u32(w, report->detail);
        for (i = 0; i < report->text_len; i++) {
            put_u8(w, report->text[i]);
        }
        return STEWART_ENCODE_OK;
    }
    case STEWART_MSG_RESET:
        return STEWART_ENCODE_OK;
    default:
        return STEWART_ENCODE_UNKNOWN_TYPE;
    }
}

stewart_encode_status stewart_encode_payload(const stewart_message *message, uint8_t *out,
                                             size_t capacity, size_t *written)
{
    writer w;
    stewart_encode_status status;
    uint16_t crc;
    w.bytes = out;
    w.capacity = capacity;
    w.len = 0;
    w.ok = true;
    *written = 0;
    status = write_body(message, &w);
    if (status != STEWART_ENCODE_OK) {
        return status;
    }
    crc = stewart_crc16(out, w.len);
    put_u16(&w, crc);
    if (!w.ok) {
        return STEWART_ENCODE_BUFFER_TOO_SMALL;
    }
    *written = w.len;
    return STEWART_ENCODE_OK;
}

stewart_encode_status stewart_encode_frame(const stewart_message *message, uint8_t *out,
                                           size_t capacity, size_t *written)
{
    uint8_t payload[STEWART_MAX_PAYLOAD_BYTES];
    size_t payload_len;
    size_t encoded_len;
    stewart_encode_status status;
    *written = 0;
    status = stewart_encode_payload(message, payload, sizeof payload, &payload_len);
    if (status != STEWART_ENCODE_OK) {
        return status;
    }
    encoded_len = stewart_cobs_encode(payload, payload_len, out, capacity);
    if (encoded_len == 0u || encoded_len >= capacity) {
        return STEWART_ENCODE_BUFFER_TOO_SMALL;
    }
    out[encoded_len] = 0;
    *written = encoded_len + 1u;
    return STEWART_ENCODE_OK;
}

/* ---- decoding ---------------------------------------------------------------------------------- */

/* Strict UTF-8 (no overlong forms, no surrogates, nothing above U+10FFFF). */
static bool valid_utf8(const uint8_t *text, size_t len)
{
    size_t i = 0;
    while (i < len) {
        const uint8_t b0 = text[i];
        size_t extra;
        uint32_t min;
        uint32_t code;
        size_t j;
        if (b0 < 0x80u) {
            i++;
            continue;
        } else if (b0 >= 0xC2u && b0 <= 0xDFu) {
            extra = 1;
            min = 0x80u;
            code = b0 & 0x1Fu;
        } else if (b0 >= 0xE0u && b0 <= 0xEFu) {
            extra = 2;
            min = 0x800u;
            code = b0 & 0x0Fu;
        } else if (b0 >= 0xF0u && b0 <= 0xF4u) {
            extra = 3;
            min = 0x10000u;
            code = b0 & 0x07u;
        } else {
            return false;
        }
        if (extra > len - i - 1u) {
            return false;
        }
        for (j = 1; j <= extra; j++) {
            const uint8_t b = text[i + j];
            if ((b & 0xC0u) != 0x80u) {
                return false;
            }
            code = (code << 6) | (b & 0x3Fu);
        }
        if (code < min || code > 0x10FFFFu || (code >= 0xD800u && code <= 0xDFFFu)) {
            return false;
        }
        i += extra + 1u;
    }
    return true;
}

static stewart_decode_status fail_decode(stewart_decode_error *error,
                                         stewart_decode_status status, uint32_t value,
                                         const char *field)
{
    error->status = status;
    error->value = value;
    error->field = field;
    return status;
}

static stewart_decode_status decode_checked(const uint8_t *payload, size_t len,
                                            stewart_message *message, stewart_decode_error *error)
{
    reader r;
    uint16_t received;
    uint8_t type;
    size_t i;
    stewart_zero_bytes(error, sizeof *error);
    if (len < 1u + STEWART_CRC_BYTES) {
        return fail_decode(error, STEWART_DECODE_TOO_SHORT, (uint32_t)len, NULL);
    }
    received = (uint16_t)(payload[len - 2u] | (uint16_t)(payload[len - 1u] << 8));
    type = payload[0];
    error->message_type = type;
    if (received != stewart_crc16(payload, len - STEWART_CRC_BYTES)) {
        return fail_decode(error, STEWART_DECODE_CRC, received, NULL);
    }
    r.bytes = payload;
    r.len = len - STEWART_CRC_BYTES;
    r.pos = 1;
    r.ok = true;
    message->type = type;
#define EXPECT_LEN(n)                                                                              \
    do {                                                                                           \
        if (len != (n)) {                                                                          \
            return fail_decode(error, STEWART_DECODE_BAD_LENGTH, (uint32_t)len, NULL);             \
        }                                                                                          \
    } while (0)
    switch (type) {
    case STEWART_MSG_HANDSHAKE: {
        stewart_handshake *handshake = &message->body.handshake;
        uint8_t version;
        uint8_t flags;
        uint8_t pacing;
        uint8_t kind;
        bool body_ok;
        if (len < STEWART_HANDSHAKE_HEADER_BYTES + STEWART_CRC_BYTES) {
            return fail_decode(error, STEWART_DECODE_BAD_LENGTH, (uint32_t)len, NULL);
        }
        version = get_u8(&r);
        if (version != STEWART_PROTOCOL_VERSION && version != STEWART_PIPELINED_VERSION) {
            return fail_decode(error, STEWART_DECODE_UNSUPPORTED_VERSION, version, NULL);
        }
        handshake->pipelined = version == STEWART_PIPELINED_VERSION;
        if (handshake->pipelined &&
            len < STEWART_PIPELINED_HANDSHAKE_HEADER_BYTES + STEWART_CRC_BYTES) {
            return fail_decode(error, STEWART_DECODE_BAD_LENGTH, (uint32_t)len, NULL);
        }
        flags = get_u8(&r);
        if ((flags & (handshake->pipelined ? 0xFFu : 0xFEu)) != 0u) {
            return fail_decode(error, STEWART_DECODE_BAD_FIELD, flags, "flags");
        }
        pacing = get_u8(&r);
        if (pacing > 1u) {
            return fail_decode(error, STEWART_DECODE_BAD_FIELD, pacing, "pacing");
        }
        handshake->pose_stream = (flags & 1u) != 0u;
        handshake->pacing = (stewart_pacing)pacing;
        handshake->period_us = get_u32(&r);
        handshake->leg_origin_um = 0;
        if (handshake->pipelined) {
            uint8_t mode = get_u8(&r);
            int32_t origin;
            if (mode != STEWART_MODE_PIPELINED) {
                return fail_decode(error, STEWART_DECODE_BAD_FIELD, mode, "mode");
            }
            origin = (int32_t)get_u32(&r);
            if (origin < STEWART_I24_MIN ||
                (int64_t)origin + (int64_t)STEWART_LEG_OFFSET_MAX_UM > STEWART_I24_MAX) {
                return fail_decode(error, STEWART_DECODE_BAD_FIELD, 0, "leg_origin_um");
            }
            handshake->leg_origin_um = origin;
        }
        kind = get_u8(&r);
        handshake->controller.kind = kind;
        switch (kind) {
        case STEWART_CONTROLLER_PID:
            body_ok = decode_pid_config(&r, &handshake->controller.config.pid, error);
            break;
        case STEWART_CONTROLLER_OPEN_LOOP:
            body_ok = decode_open_loop_config(&r, &handshake->controller.config.open_loop, error);
            break;
        default:
            return fail_decode(error, STEWART_DECODE_UNKNOWN_CONTROLLER, kind, NULL);
        }
        if (!body_ok) {
            return STEWART_DECODE_CONFIG;
        }
        if (r.pos != r.len) {
            config_error(error, STEWART_CONFIG_CODEC_TRAILING, NULL, 0);
            return STEWART_DECODE_CONFIG;
        }
        return STEWART_DECODE_OK;
    }
    case STEWART_MSG_HANDSHAKE_ACK: {
        uint8_t version;
        uint8_t kind;
        EXPECT_LEN(STEWART_HANDSHAKE_ACK_PAYLOAD_BYTES);
        version = get_u8(&r);
        if (version != STEWART_PROTOCOL_VERSION && version != STEWART_PIPELINED_VERSION) {
            return fail_decode(error, STEWART_DECODE_UNSUPPORTED_VERSION, version, NULL);
        }
        kind = get_u8(&r);
        if (!stewart_controller_kind_known(kind)) {
            return fail_decode(error, STEWART_DECODE_UNKNOWN_CONTROLLER, kind, NULL);
        }
        message->body.handshake_ack.controller_kind = kind;
        message->body.handshake_ack.pipelined = version == STEWART_PIPELINED_VERSION;
        return STEWART_DECODE_OK;
    }
    case STEWART_MSG_COMPACT_SAMPLE: {
        stewart_compact_sample *sample = &message->body.compact_sample;
        size_t bit;
        EXPECT_LEN(STEWART_COMPACT_SAMPLE_PAYLOAD_BYTES);
        sample->sequence = get_u8(&r);
        if (sample->sequence >= STEWART_COMPACT_SEQUENCE_MODULUS) {
            return fail_decode(error, STEWART_DECODE_BAD_FIELD, sample->sequence, "sequence");
        }
        if ((payload[16] & 0x80u) != 0u) {
            return fail_decode(error, STEWART_DECODE_BAD_FIELD, payload[16], "reserved bit 119");
        }
        for (i = 0; i < STEWART_LEG_COUNT; i++) {
            sample->measured_offset_um[i] = 0;
        }
        sample->reference_offset_um = 0;
        for (bit = 0; bit < 119u; bit++) {
            size_t field = bit / 17u;
            uint32_t one = (uint32_t)((payload[2u + bit / 8u] >> (bit % 8u)) & 1u) << (bit % 17u);
            if (field < STEWART_LEG_COUNT) {
                sample->measured_offset_um[field] |= one;
            } else {
                sample->reference_offset_um |= one;
            }
        }
        return STEWART_DECODE_OK;
    }
    case STEWART_MSG_COMPACT_COMMAND: {
        stewart_compact_command *command = &message->body.compact_command;
        EXPECT_LEN(STEWART_COMPACT_COMMAND_PAYLOAD_BYTES);
        command->sequence = get_u8(&r);
        if (command->sequence >= STEWART_COMPACT_SEQUENCE_MODULUS) {
            return fail_decode(error, STEWART_DECODE_BAD_FIELD, command->sequence, "sequence");
        }
        for (i = 0; i < STEWART_LEG_COUNT; i++) {
            command->voltage_mv[i] = get_i16(&r);
        }
        command->compute_time_us = get_u8(&r);
        return STEWART_DECODE_OK;
    }
    case STEWART_MSG_PLANT_SAMPLE: {
        stewart_plant_sample *sample = &message->body.plant_sample;
        EXPECT_LEN(STEWART_PLANT_SAMPLE_PAYLOAD_BYTES);
        sample->sequence = get_u16(&r);
        sample->time_us = get_u32(&r);
        for (i = 0; i < STEWART_LEG_COUNT; i++) {
            sample->measured_leg_um[i] = get_i24(&r);
        }
        for (i = 0; i < STEWART_LEG_COUNT; i++) {
            sample->reference_leg_um[i] = get_i24(&r);
        }
        return STEWART_DECODE_OK;
    }
    case STEWART_MSG_PLANT_POSE: {
        stewart_plant_pose *pose = &message->body.plant_pose;
        EXPECT_LEN(STEWART_PLANT_POSE_PAYLOAD_BYTES);
        pose->sequence = get_u16(&r);
        for (i = 0; i < 3u; i++) {
            pose->position_um[i] = get_i24(&r);
        }
        for (i = 0; i < 3u; i++) {
            pose->orientation_urad[i] = get_i24(&r);
        }
        return STEWART_DECODE_OK;
    }
    case STEWART_MSG_COMMAND: {
        stewart_command *command = &message->body.command;
        EXPECT_LEN(STEWART_COMMAND_PAYLOAD_BYTES);
        command->sequence = get_u16(&r);
        for (i = 0; i < STEWART_LEG_COUNT; i++) {
            command->voltage_mv[i] = get_i16(&r);
        }
        command->compute_time_us = get_u16(&r);
        return STEWART_DECODE_OK;
    }
    case STEWART_MSG_ERROR: {
        stewart_error_report *report = &message->body.error;
        size_t text_len;
        if (len < STEWART_ERROR_MIN_PAYLOAD_BYTES) {
            return fail_decode(error, STEWART_DECODE_BAD_LENGTH, (uint32_t)len, NULL);
        }
        text_len = len - STEWART_ERROR_MIN_PAYLOAD_BYTES;
        if (text_len > STEWART_ERROR_TEXT_MAX_BYTES ||
            !valid_utf8(payload + 6u, text_len)) {
            return fail_decode(error, STEWART_DECODE_BAD_LENGTH, (uint32_t)len, NULL);
        }
        report->code = get_u8(&r);
        report->detail = get_u32(&r);
        report->text_len = (uint8_t)text_len;
        stewart_copy_bytes(report->text, payload + 6u, text_len);
        return STEWART_DECODE_OK;
    }
    case STEWART_MSG_RESET:
        EXPECT_LEN(STEWART_RESET_PAYLOAD_BYTES);
        return STEWART_DECODE_OK;
    default:
        return fail_decode(error, STEWART_DECODE_UNKNOWN_TYPE, type, NULL);
    }
#undef EXPECT_LEN
}

stewart_decode_status stewart_decode_payload(const uint8_t *payload, size_t len,
                                             stewart_message *message,
                                             stewart_decode_error *error)
{
    stewart_decode_error local;
    return decode_checked(payload, len, message, error != NULL ? error : &local);
}

stewart_decode_status stewart_decode_frame_in_place(uint8_t *frame, size_t len,
                                                    stewart_message *message,
                                                    stewart_decode_error *error)
{
    size_t decoded_len;
    if (!stewart_cobs_decode_in_place(frame, len, &decoded_len)) {
        if (error != NULL) {
            stewart_zero_bytes(error, sizeof *error);
            error->status = STEWART_DECODE_COBS;
        }
        return STEWART_DECODE_COBS;
    }
    return stewart_decode_payload(frame, decoded_len, message, error);
}

void stewart_decoder_init(stewart_decoder *decoder)
{
    decoder->len = 0;
    decoder->overflowed = false;
}

stewart_feed_result stewart_decoder_feed(stewart_decoder *decoder, uint8_t byte,
                                         stewart_message *message, stewart_decode_error *error)
{
    size_t len;
    bool overflowed;
    stewart_decode_error local;
    stewart_decode_error *out = error != NULL ? error : &local;
    if (byte != 0u) {
        if (decoder->len < sizeof decoder->buffer) {
            decoder->buffer[decoder->len++] = byte;
        } else {
            decoder->overflowed = true;
        }
        return STEWART_FEED_PENDING;
    }
    len = decoder->len;
    overflowed = decoder->overflowed;
    stewart_decoder_init(decoder);
    if (overflowed) {
        stewart_zero_bytes(out, sizeof *out);
        out->status = STEWART_DECODE_OVERSIZED;
        return STEWART_FEED_ERROR;
    }
    if (len == 0u) {
        return STEWART_FEED_PENDING;
    }
    return stewart_decode_frame_in_place(decoder->buffer, len, message, out) == STEWART_DECODE_OK
               ? STEWART_FEED_MESSAGE
               : STEWART_FEED_ERROR;
}

/* ---- error texts ------------------------------------------------------------------------------- */

typedef struct {
    uint8_t *out;
    size_t capacity;
    size_t len;
} text_sink;

static void text_append(text_sink *sink, const char *text)
{
    while (*text != '\0' && sink->len < sink->capacity) {
        sink->out[sink->len++] = (uint8_t)*text++;
    }
}

static void text_append_unsigned(text_sink *sink, uint32_t value)
{
    char digits[11];
    size_t count = 0;
    do {
        digits[count++] = (char)('0' + value % 10u);
        value /= 10u;
    } while (value != 0u);
    while (count > 0u && sink->len < sink->capacity) {
        sink->out[sink->len++] = (uint8_t)digits[--count];
    }
}

size_t stewart_decode_error_format(const stewart_decode_error *error, uint8_t *out,
                                   size_t capacity)
{
    text_sink sink;
    sink.out = out;
    sink.capacity = capacity;
    sink.len = 0;
    switch (error->status) {
    case STEWART_DECODE_OK:
        text_append(&sink, "no error");
        break;
    case STEWART_DECODE_OVERSIZED:
        text_append(&sink, "frame longer than 405 bytes");
        break;
    case STEWART_DECODE_COBS:
        text_append(&sink, "malformed COBS encoding");
        break;
    case STEWART_DECODE_TOO_SHORT:
        text_append(&sink, "payload of ");
        text_append_unsigned(&sink, error->value);
        text_append(&sink, " bytes is too short");
        break;
    case STEWART_DECODE_CRC:
        text_append(&sink, "CRC mismatch");
        break;
    case STEWART_DECODE_UNKNOWN_TYPE:
        text_append(&sink, "unknown message type ");
        text_append_unsigned(&sink, error->value);
        break;
    case STEWART_DECODE_BAD_LENGTH:
        text_append(&sink, "message type ");
        text_append_unsigned(&sink, error->message_type);
        text_append(&sink, " with wrong payload length ");
        text_append_unsigned(&sink, error->value);
        break;
    case STEWART_DECODE_UNSUPPORTED_VERSION:
        text_append(&sink, "protocol version ");
        text_append_unsigned(&sink, error->value);
        text_append(&sink, " not supported (this side speaks 1 and 2)");
        break;
    case STEWART_DECODE_BAD_FIELD:
        text_append(&sink, "field `");
        text_append(&sink, error->field != NULL ? error->field : "?");
        text_append(&sink, "` has undefined value ");
        text_append_unsigned(&sink, error->value);
        break;
    case STEWART_DECODE_UNKNOWN_CONTROLLER:
        text_append(&sink, "unknown controller kind ");
        text_append_unsigned(&sink, error->value);
        break;
    case STEWART_DECODE_CONFIG:
        text_append(&sink, "controller configuration: ");
        switch (error->config_reason) {
        case STEWART_CONFIG_CODEC_TRUNCATED:
            text_append(&sink, "bytes end early");
            break;
        case STEWART_CONFIG_CODEC_TRAILING:
            text_append(&sink, "bytes left over");
            break;
        case STEWART_CONFIG_CODEC_BAD_ENUM:
        case STEWART_CONFIG_CODEC_TOO_MANY:
            text_append(&sink, "field `");
            text_append(&sink, error->field != NULL ? error->field : "?");
            text_append(&sink, "` has bad value ");
            text_append_unsigned(&sink, error->value);
            break;
        case STEWART_CONFIG_CODEC_NONE:
        default:
            text_append(&sink, "malformed");
            break;
        }
        break;
    default:
        text_append(&sink, "decode error");
        break;
    }
    return sink.len;
}

/* ---- quantisation (§4) ------------------------------------------------------------------------- */

int64_t stewart_round_saturating(double value, int64_t min, int64_t max)
{
    int64_t truncated;
    int64_t rounded;
    double fraction;
    if (value != value) {
        return 0;
    }
    if (value >= (double)max) {
        return max;
    }
    if (value <= (double)min) {
        return min;
    }
    /* |value| < 2^53 here (the fields' ranges are far smaller): truncation and the fraction are
     * exact. */
    truncated = (int64_t)value;
    fraction = value - (double)truncated;
    if (fraction >= 0.5) {
        rounded = truncated + 1;
    } else if (fraction <= -0.5) {
        rounded = truncated - 1;
    } else {
        rounded = truncated;
    }
    return rounded < min ? min : (rounded > max ? max : rounded);
}

int32_t stewart_um_from_m(double length_m)
{
    return (int32_t)stewart_round_saturating(length_m * 1.0e6, STEWART_I24_MIN, STEWART_I24_MAX);
}

int32_t stewart_urad_from_rad(double angle_rad)
{
    return (int32_t)stewart_round_saturating(angle_rad * 1.0e6, STEWART_I24_MIN, STEWART_I24_MAX);
}

uint32_t stewart_us_from_s(double time_s)
{
    return (uint32_t)stewart_round_saturating(time_s * 1.0e6, 0, (int64_t)0xFFFFFFFFu);
}

int16_t stewart_mv_from_v(float voltage_v)
{
    return (int16_t)stewart_round_saturating((double)voltage_v * 1.0e3, -STEWART_VOLTAGE_MV_MAX,
                                             STEWART_VOLTAGE_MV_MAX);
}

float stewart_m_from_um(int32_t length_um)
{
    return (float)length_um / 1.0e6f;
}

float stewart_rad_from_urad(int32_t angle_urad)
{
    return (float)angle_urad / 1.0e6f;
}

float stewart_s_from_us(uint32_t time_us)
{
    return (float)((double)time_us / 1.0e6);
}

double stewart_v_from_mv(int16_t voltage_mv)
{
    return (double)voltage_mv / 1000.0;
}

void stewart_control_input_from_sample(const stewart_plant_sample *sample,
                                       const stewart_plant_pose *pose,
                                       stewart_control_input *input)
{
    size_t i;
    input->t_s = stewart_s_from_us(sample->time_us);
    for (i = 0; i < STEWART_LEG_COUNT; i++) {
        input->measured_leg_m[i] = stewart_m_from_um(sample->measured_leg_um[i]);
        input->reference_leg_m[i] = stewart_m_from_um(sample->reference_leg_um[i]);
    }
    input->has_pose = pose != NULL;
    for (i = 0; i < 3u; i++) {
        input->measured_pose[i] = pose != NULL ? stewart_m_from_um(pose->position_um[i]) : 0.0f;
        input->measured_pose[3u + i] =
            pose != NULL ? stewart_rad_from_urad(pose->orientation_urad[i]) : 0.0f;
    }
}

void stewart_command_from_voltages(uint16_t sequence, const float voltage_v[STEWART_LEG_COUNT],
                                   uint32_t compute_time_us, stewart_command *command)
{
    size_t i;
    command->sequence = sequence;
    for (i = 0; i < STEWART_LEG_COUNT; i++) {
        command->voltage_mv[i] = stewart_mv_from_v(voltage_v[i]);
    }
    command->compute_time_us = compute_time_us > 0xFFFFu ? (uint16_t)0xFFFFu
                                                         : (uint16_t)compute_time_us;
}

/* ---- sequence numbers (§5.2) ------------------------------------------------------------------- */

stewart_sequence_class stewart_sequence_observe(stewart_sequence_tracker *tracker,
                                                uint16_t sequence)
{
    uint16_t ahead;
    if (!tracker->has_last) {
        tracker->has_last = true;
        tracker->last = sequence;
        return STEWART_SEQUENCE_NEXT;
    }
    if (sequence == tracker->last) {
        return STEWART_SEQUENCE_DUPLICATE;
    }
    ahead = (uint16_t)(sequence - (uint16_t)(tracker->last + 1u));
    if (ahead >= 0x8000u) {
        return STEWART_SEQUENCE_STALE;
    }
    tracker->last = sequence;
    return ahead == 0u ? STEWART_SEQUENCE_NEXT : STEWART_SEQUENCE_GAP;
}
