/**
 * @file stewart_protocol.h
 * @brief The stewart-hil plant ↔ controller wire protocol, version 1 (firmware/protocol/PROTOCOL.md).
 *
 * wire = COBS(payload) 0x00, payload = type(u8) fields… crc16(u16 LE); all integers little-endian.
 * Every function works on caller-provided memory (no heap) and never reads or writes outside the
 * buffers it is given. Buffer sizes: a frame of any message fits STEWART_MAX_FRAME_BYTES.
 */
#ifndef STEWART_PROTOCOL_H
#define STEWART_PROTOCOL_H

#include "stewart_controller.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- sizes (PROTOCOL.md §2, §3, §8) ---------------------------------------------------------- */

/** Protocol version carried in Handshake and HandshakeAck. */
#define STEWART_PROTOCOL_VERSION 1u
/** CRC bytes at the end of every payload. */
#define STEWART_CRC_BYTES 2u
/** Handshake bytes before the configuration body (type, version, flags, pacing, period, kind). */
#define STEWART_HANDSHAKE_HEADER_BYTES 9u
/** Largest configuration body: a full open-loop schedule, 2 + 6·(1 + 8·8). */
#define STEWART_MAX_CONFIG_BYTES 392u
/** Largest payload including the CRC. */
#define STEWART_MAX_PAYLOAD_BYTES (STEWART_HANDSHAKE_HEADER_BYTES + STEWART_MAX_CONFIG_BYTES + STEWART_CRC_BYTES)
/** Largest COBS-encoded frame without the delimiter (payload + one code byte per 254). */
#define STEWART_MAX_ENCODED_BYTES (STEWART_MAX_PAYLOAD_BYTES + STEWART_MAX_PAYLOAD_BYTES / 254u + 1u)
/** Largest frame on the wire including the 0x00 delimiter (406). */
#define STEWART_MAX_FRAME_BYTES (STEWART_MAX_ENCODED_BYTES + 1u)
/** Payload lengths including the CRC of the fixed-size messages. */
#define STEWART_PLANT_SAMPLE_PAYLOAD_BYTES 45u
#define STEWART_PLANT_POSE_PAYLOAD_BYTES 23u
#define STEWART_COMMAND_PAYLOAD_BYTES 19u
#define STEWART_HANDSHAKE_ACK_PAYLOAD_BYTES 5u
#define STEWART_RESET_PAYLOAD_BYTES 3u
#define STEWART_ERROR_MIN_PAYLOAD_BYTES 8u
/** Longest text of an Error message, bytes. */
#define STEWART_ERROR_TEXT_MAX_BYTES 64u
/** Range of the signed 24-bit fields (µm, µrad). */
#define STEWART_I24_MIN (-8388608L)
#define STEWART_I24_MAX 8388607L
/** Largest voltage magnitude on the wire, mV. */
#define STEWART_VOLTAGE_MV_MAX 32767
/** The pipelined mode (§13): handshake version, mode byte, header bytes before the kind. */
#define STEWART_PIPELINED_VERSION 2u
#define STEWART_MODE_PIPELINED 1u
#define STEWART_PIPELINED_HANDSHAKE_HEADER_BYTES 14u
/** Compact frames: payload lengths incl. CRC, the sequence modulus and the leg field. */
#define STEWART_COMPACT_SAMPLE_PAYLOAD_BYTES 19u
#define STEWART_COMPACT_COMMAND_PAYLOAD_BYTES 17u
#define STEWART_COMPACT_SEQUENCE_MODULUS 252u
#define STEWART_LEG_OFFSET_MAX_UM 131071u

/* ---- messages (PROTOCOL.md §3) ----------------------------------------------------------------- */

/** Message type bytes. */
typedef enum {
    STEWART_MSG_HANDSHAKE = 0x01,
    STEWART_MSG_HANDSHAKE_ACK = 0x02,
    STEWART_MSG_PLANT_SAMPLE = 0x10,
    STEWART_MSG_PLANT_POSE = 0x11,
    STEWART_MSG_COMPACT_SAMPLE = 0x12,
    STEWART_MSG_COMMAND = 0x20,
    STEWART_MSG_COMPACT_COMMAND = 0x21,
    STEWART_MSG_ERROR = 0x7E,
    STEWART_MSG_RESET = 0x7F
} stewart_message_type;

/** Handshake pacing byte (§5.3). */
typedef enum { STEWART_PACING_LOCKSTEP = 0, STEWART_PACING_REAL_TIME = 1 } stewart_pacing;

/** Plant → controller: opens (or re-opens) a session. */
typedef struct {
    uint32_t period_us;    /**< loop period, µs */
    stewart_pacing pacing;
    bool pose_stream;      /**< flags bit 0: a PlantPose precedes every PlantSample */
    stewart_controller_config controller;
    bool pipelined;        /**< version 2: the pipelined mode (§13.2) */
    int32_t leg_origin_um; /**< version 2: what the 17-bit leg fields count from, µm */
} stewart_handshake;

/** Controller → plant: the session is open. */
typedef struct {
    uint8_t controller_kind; /**< the kind that was built */
    bool pipelined;          /**< version 2 (answers a version-2 handshake) */
} stewart_handshake_ack;

/** Plant → controller, pipelined mode (§13.3): 17-bit offsets above the origin. */
typedef struct {
    uint8_t sequence;                              /**< k mod 252 */
    uint32_t measured_offset_um[STEWART_LEG_COUNT]; /**< 0…131071 */
    uint32_t reference_offset_um;                  /**< of leg sequence mod 6 */
} stewart_compact_sample;

/** Controller → plant, pipelined mode (§13.3). */
typedef struct {
    uint8_t sequence;
    int16_t voltage_mv[STEWART_LEG_COUNT];
    uint8_t compute_time_us; /**< saturates at 255 */
} stewart_compact_command;

/** Plant → controller: one sample, wire units. */
typedef struct {
    uint16_t sequence;
    uint32_t time_us;
    int32_t measured_leg_um[STEWART_LEG_COUNT];  /**< i24 on the wire */
    int32_t reference_leg_um[STEWART_LEG_COUNT]; /**< i24 on the wire */
} stewart_plant_sample;

/** Plant → controller: the measured pose of the PlantSample with the same sequence. */
typedef struct {
    uint16_t sequence;
    int32_t position_um[3];      /**< x, y, z, µm (i24) */
    int32_t orientation_urad[3]; /**< roll, pitch, yaw, µrad (i24) */
} stewart_plant_pose;

/** Controller → plant: six voltages for one sample. */
typedef struct {
    uint16_t sequence;                      /**< echo of the PlantSample's sequence */
    int16_t voltage_mv[STEWART_LEG_COUNT];  /**< −32767…32767 mV */
    uint16_t compute_time_us;               /**< saturates at 65535 */
} stewart_command;

/** Error codes (§7). */
typedef enum {
    STEWART_ERROR_UNSUPPORTED_VERSION = 1,
    STEWART_ERROR_UNKNOWN_CONTROLLER = 2,
    STEWART_ERROR_INVALID_CONFIG = 3,
    STEWART_ERROR_NOT_READY = 4,
    STEWART_ERROR_STALE_SEQUENCE = 5,
    STEWART_ERROR_DECODE_FAILED = 6,
    STEWART_ERROR_UNEXPECTED_MESSAGE = 7,
    STEWART_ERROR_TIMEOUT = 8
} stewart_error_code;

/** Either direction: an error report. */
typedef struct {
    uint8_t code;    /**< a stewart_error_code (unknown codes are kept) */
    uint32_t detail; /**< code-specific number */
    uint8_t text_len; /**< 0…64 */
    uint8_t text[STEWART_ERROR_TEXT_MAX_BYTES]; /**< UTF-8, not terminated */
} stewart_error_report;

/** Any message; `type` selects the member of `body` (Reset has none). */
typedef struct {
    uint8_t type; /**< a stewart_message_type */
    union {
        stewart_handshake handshake;
        stewart_handshake_ack handshake_ack;
        stewart_plant_sample plant_sample;
        stewart_plant_pose plant_pose;
        stewart_command command;
        stewart_error_report error;
        stewart_compact_sample compact_sample;
        stewart_compact_command compact_command;
    } body;
} stewart_message;

/* ---- CRC and COBS (§2) ------------------------------------------------------------------------- */

/** CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF, no reflection); check("123456789") = 0x29B1. */
uint16_t stewart_crc16(const uint8_t *data, size_t len);

/**
 * COBS-encodes `input` (canonical form, no delimiter) into `output`.
 * @param output_capacity bytes available; len + len/254 + 1 always suffices
 * @return encoded length, or 0 when `output` is too small
 */
size_t stewart_cobs_encode(const uint8_t *input, size_t len, uint8_t *output,
                           size_t output_capacity);

/**
 * Decodes a COBS frame (without delimiter) in place.
 * @return true with the decoded length in `*decoded_len`; false when malformed (a 0x00 inside,
 *         or a block running past the end); an empty input decodes to 0 bytes
 */
bool stewart_cobs_decode_in_place(uint8_t *buffer, size_t len, size_t *decoded_len);

/* ---- encoding ---------------------------------------------------------------------------------- */

/** Why a message could not be encoded. */
typedef enum {
    STEWART_ENCODE_OK = 0,
    STEWART_ENCODE_BUFFER_TOO_SMALL = 1, /**< STEWART_MAX_FRAME_BYTES always suffices */
    STEWART_ENCODE_OUT_OF_RANGE = 2,     /**< an i24 field outside ±2^23 */
    STEWART_ENCODE_BAD_FIELD = 3,        /**< undefined enumeration, count > 8, text > 64 bytes */
    STEWART_ENCODE_UNKNOWN_TYPE = 4      /**< `type` names no message */
} stewart_encode_status;

/**
 * Encodes one complete frame (payload, CRC, COBS, trailing 0x00).
 * @param message  the message
 * @param out      destination buffer
 * @param capacity bytes available in `out` (STEWART_MAX_FRAME_BYTES always suffices)
 * @param written  receives the frame length including the delimiter (0 on error)
 */
stewart_encode_status stewart_encode_frame(const stewart_message *message, uint8_t *out,
                                           size_t capacity, size_t *written);

/**
 * Writes the payload (type byte, fields, CRC) without COBS: what the CRC covers plus the CRC.
 * @param capacity bytes in `out` (STEWART_MAX_PAYLOAD_BYTES always suffices)
 * @param written  receives the payload length
 */
stewart_encode_status stewart_encode_payload(const stewart_message *message, uint8_t *out,
                                             size_t capacity, size_t *written);

/* ---- decoding ---------------------------------------------------------------------------------- */

/** Decode error codes (§7, `DecodeError::code()`); 0 = no error. */
typedef enum {
    STEWART_DECODE_OK = 0,
    STEWART_DECODE_OVERSIZED = 1,
    STEWART_DECODE_COBS = 2,
    STEWART_DECODE_TOO_SHORT = 3,
    STEWART_DECODE_CRC = 4,
    STEWART_DECODE_UNKNOWN_TYPE = 5,
    STEWART_DECODE_BAD_LENGTH = 6,
    STEWART_DECODE_UNSUPPORTED_VERSION = 7,
    STEWART_DECODE_BAD_FIELD = 8,
    STEWART_DECODE_UNKNOWN_CONTROLLER = 9,
    STEWART_DECODE_CONFIG = 10
} stewart_decode_status;

/** Why a configuration body is malformed (decode error CONFIG). */
typedef enum {
    STEWART_CONFIG_CODEC_NONE = 0,
    STEWART_CONFIG_CODEC_TRUNCATED = 1, /**< the body ends early */
    STEWART_CONFIG_CODEC_TRAILING = 2,  /**< bytes left over after the body */
    STEWART_CONFIG_CODEC_BAD_ENUM = 3,  /**< an enumeration byte (`field`, `value`) is undefined */
    STEWART_CONFIG_CODEC_TOO_MANY = 4   /**< a breakpoint count (`value`) exceeds 8 */
} stewart_config_codec_reason;

/** Why a frame was rejected, with the numbers the Error reply and logs need. */
typedef struct {
    stewart_decode_status status;
    /** The type byte (0 when the payload was too short or the frame not decodable). */
    uint8_t message_type;
    /** UNSUPPORTED_VERSION: the version; UNKNOWN_CONTROLLER: the kind; BAD_FIELD: the value;
     *  UNKNOWN_TYPE: the type; BAD_LENGTH / TOO_SHORT: the payload length incl. CRC;
     *  CRC: the CRC carried by the frame; CONFIG: the bad enumeration value or count. */
    uint32_t value;
    /** BAD_FIELD / CONFIG: the field's name (static string), otherwise NULL. */
    const char *field;
    /** CONFIG only: why the configuration body is malformed. */
    stewart_config_codec_reason config_reason;
} stewart_decode_error;

/**
 * Checks the CRC of a decoded payload (type byte to CRC inclusive) and parses the message.
 * Order of checks: length ≥ 3, CRC, type, length for the type, then fields (version first).
 * @return STEWART_DECODE_OK with `*message` filled; otherwise the error (also in `*error` when
 *         it is not NULL) and `*message` unspecified
 */
stewart_decode_status stewart_decode_payload(const uint8_t *payload, size_t len,
                                             stewart_message *message,
                                             stewart_decode_error *error);

/**
 * COBS-decodes `frame` (without its 0x00 delimiter) in place, then stewart_decode_payload.
 * @param frame   the encoded bytes, overwritten by the decoded payload
 * @param len     bytes in `frame`
 * @return STEWART_DECODE_OK or the error (also in `*error` when it is not NULL)
 */
stewart_decode_status stewart_decode_frame_in_place(uint8_t *frame, size_t len,
                                                    stewart_message *message,
                                                    stewart_decode_error *error);

/** Streaming decoder state (fixed buffer; ~410 bytes). Initialise with stewart_decoder_init. */
typedef struct {
    uint8_t buffer[STEWART_MAX_ENCODED_BYTES];
    size_t len;
    bool overflowed;
} stewart_decoder;

/** What feeding one byte produced. */
typedef enum {
    STEWART_FEED_PENDING = 0, /**< no frame completed (or an empty frame was skipped) */
    STEWART_FEED_MESSAGE = 1, /**< a valid message is in `*message` */
    STEWART_FEED_ERROR = 2    /**< a frame was rejected, the reason is in `*error` */
} stewart_feed_result;

/** An empty decoder. */
void stewart_decoder_init(stewart_decoder *decoder);

/**
 * Feeds one received byte. Every 0x00 ends a frame; garbage, cut, merged, corrupted or oversized
 * frames give one STEWART_FEED_ERROR at their delimiter and decoding restarts after it
 * (resynchronisation). Bytes beyond STEWART_MAX_ENCODED_BYTES are dropped and reported as
 * OVERSIZED at the next 0x00; nothing is ever written outside the decoder's buffer.
 * @param decoder initialised with stewart_decoder_init (one per link; not reentrant)
 * @param byte    the next received byte
 * @param message receives the message on STEWART_FEED_MESSAGE (must not be NULL; may be written
 *                also when the frame is then rejected)
 * @param error   receives the reason on STEWART_FEED_ERROR (may be NULL)
 * @return what the byte completed
 */
stewart_feed_result stewart_decoder_feed(stewart_decoder *decoder, uint8_t byte,
                                         stewart_message *message, stewart_decode_error *error);

/**
 * A short English description of a decode error (for Error texts and logs), written without a
 * terminator into `out`, cut to `capacity`.
 * @return bytes written
 */
size_t stewart_decode_error_format(const stewart_decode_error *error, uint8_t *out,
                                   size_t capacity);

/* ---- quantisation (§4), deterministic ---------------------------------------------------------- */

/** Rounds half away from zero and saturates to [min, max]; NaN → 0. */
int64_t stewart_round_saturating(double value, int64_t min, int64_t max);
/** m (double) → µm, saturated to the i24 range. */
int32_t stewart_um_from_m(double length_m);
/** rad (double) → µrad, saturated to the i24 range. */
int32_t stewart_urad_from_rad(double angle_rad);
/** s (double) → µs, saturated to 0…2^32−1. */
uint32_t stewart_us_from_s(double time_s);
/** V (float, a controller's output) → mV, widened exactly to double, saturated to ±32767. */
int16_t stewart_mv_from_v(float voltage_v);
/** µm → m as float: `(float)um / 1.0e6f` (what controllers see). */
float stewart_m_from_um(int32_t length_um);
/** µrad → rad as float: `(float)urad / 1.0e6f`. */
float stewart_rad_from_urad(int32_t angle_urad);
/** µs → s as float: `(float)((double)us / 1.0e6)`. */
float stewart_s_from_us(uint32_t time_us);
/** mV → V as double (what the plant applies): `(double)mv / 1000.0`. */
double stewart_v_from_mv(int16_t voltage_mv);

/**
 * What the controller sees for a sample: lengths in m (float), time in s, and the pose when
 * `pose` is not NULL.
 */
void stewart_control_input_from_sample(const stewart_plant_sample *sample,
                                       const stewart_plant_pose *pose,
                                       stewart_control_input *input);

/**
 * Fills a Command: quantises `voltage_v` (V) to mV (half away from zero, ±32767, NaN → 0) and
 * saturates `compute_time_us` (µs) at 65535.
 */
void stewart_command_from_voltages(uint16_t sequence, const float voltage_v[STEWART_LEG_COUNT],
                                   uint32_t compute_time_us, stewart_command *command);

/* ---- sequence numbers (§5.2) ------------------------------------------------------------------- */

/** How a sequence number relates to the last accepted one. */
typedef enum {
    STEWART_SEQUENCE_NEXT = 0,      /**< the first, or exactly last + 1: accepted */
    STEWART_SEQUENCE_GAP = 1,       /**< newer, numbers skipped: accepted */
    STEWART_SEQUENCE_DUPLICATE = 2, /**< equal to the last one (a retransmission) */
    STEWART_SEQUENCE_STALE = 3      /**< older than the last one: not accepted */
} stewart_sequence_class;

/** Last accepted sequence number. */
typedef struct {
    bool has_last;
    uint16_t last;
} stewart_sequence_tracker;

/**
 * Classifies `sequence` and accepts it when NEXT or GAP. Newer means
 * (k − l − 1) mod 65536 < 32768.
 */
stewart_sequence_class stewart_sequence_observe(stewart_sequence_tracker *tracker,
                                                uint16_t sequence);

#ifdef __cplusplus
}
#endif

#endif /* STEWART_PROTOCOL_H */
