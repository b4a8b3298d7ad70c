/**
 * @file stewart_session.h
 * @brief The controller side of the protocol as a state machine (PROTOCOL.md §5.2).
 *
 * AWAITING_HANDSHAKE → (valid Handshake) → RUNNING; Reset → AWAITING_HANDSHAKE. In RUNNING every
 * PlantSample is answered by one Command with the echoed sequence; a retransmitted sample (same
 * sequence as the last) gets the stored Command again without running the law; an older one
 * gets Error 5. The session holds the controller; nothing is allocated.
 */
#ifndef STEWART_SESSION_H
#define STEWART_SESSION_H

#include "stewart_protocol.h"

#ifdef __cplusplus
extern "C" {
#endif

/** A free-running, wrapping microsecond clock used to measure the compute time. */
typedef uint32_t (*stewart_clock_us_fn)(void *context);

/** Controller-side session. Initialise with stewart_session_init. */
typedef struct {
    bool running;               /**< true after a successful handshake, until Reset */
    stewart_controller controller;
    uint32_t period_us;         /**< the handshake's loop period, µs */
    bool pose_stream;
    stewart_sequence_tracker tracker;
    bool has_pose;
    stewart_plant_pose pose;    /**< last PlantPose received */
    bool has_last_command;
    stewart_command last_command;
    /* The pipelined mode (§13.5), set by a version-2 handshake. */
    bool pipelined;
    int32_t leg_origin_um;
    bool has_reference[STEWART_LEG_COUNT];
    int32_t reference_um[STEWART_LEG_COUNT]; /**< the last reference received per leg */
    bool has_last_compact;
    uint8_t last_compact_sequence;
    uint32_t compact_count;                  /**< n: samples counted since the handshake */
    stewart_compact_command last_compact_command;
} stewart_session;

/** A session waiting for a handshake. */
void stewart_session_init(stewart_session *session);

/**
 * Handles one decoded message.
 * @param clock   microsecond clock read before and after the control law (may be NULL: 0 µs)
 * @param context passed to `clock`
 * @param reply   receives the message to send back
 * @return true when `*reply` must be sent
 */
bool stewart_session_handle(stewart_session *session, const stewart_message *message,
                            stewart_clock_us_fn clock, void *context, stewart_message *reply);

/**
 * The reply to a frame that failed to decode: Error 1 (version) or Error 2 (unknown kind) in
 * any state, Error 6 (detail = decode code) while running, nothing before the handshake.
 * @return true when `*reply` must be sent
 */
bool stewart_session_handle_decode_error(const stewart_session *session,
                                         const stewart_decode_error *error,
                                         stewart_message *reply);

#ifdef __cplusplus
}
#endif

#endif /* STEWART_SESSION_H */
