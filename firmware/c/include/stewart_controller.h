/**
 * @file stewart_controller.h
 * @brief Any control law the handshake can select (kind byte → law), dispatched by `switch`.
 */
#ifndef STEWART_CONTROLLER_H
#define STEWART_CONTROLLER_H

#include "stewart_open_loop.h"
#include "stewart_pid.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Controller kinds (the handshake's `controller_kind` byte, PROTOCOL.md §6). */
typedef enum {
    STEWART_CONTROLLER_PID = 1,
    STEWART_CONTROLLER_OPEN_LOOP = 2
} stewart_controller_kind;

/** True when `kind` names a law this library implements. */
bool stewart_controller_kind_known(uint8_t kind);

/** A configuration of any law: `kind` selects the member of `config`. */
typedef struct {
    uint8_t kind; /**< a stewart_controller_kind */
    union {
        stewart_pid_config pid;
        stewart_open_loop_config open_loop;
    } config;
} stewart_controller_config;

/** A built controller of any law. */
typedef struct {
    uint8_t kind; /**< a stewart_controller_kind */
    union {
        stewart_pid pid;
        stewart_open_loop_config open_loop;
    } law;
} stewart_controller;

/**
 * Validates `config` and builds the controller with fresh state.
 * @param error receives the first bad field (may be NULL); an unknown kind reports field
 *              "kind"
 * @return true on success
 */
bool stewart_controller_init(stewart_controller *controller,
                             const stewart_controller_config *config,
                             stewart_config_error *error);

/**
 * Computes the six voltages (V) for one sample and advances the controller's state.
 */
void stewart_controller_update(stewart_controller *controller, const stewart_control_input *input,
                               float voltage_v[STEWART_LEG_COUNT]);

/** Returns to the state right after stewart_controller_init. */
void stewart_controller_reset(stewart_controller *controller);

#ifdef __cplusplus
}
#endif

#endif /* STEWART_CONTROLLER_H */
