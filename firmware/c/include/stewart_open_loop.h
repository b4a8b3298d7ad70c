/**
 * @file stewart_open_loop.h
 * @brief Open-loop voltage sources (paper Figs. 4–6): constant, step, piecewise schedule.
 *
 * They ignore the measurements and depend only on the sample time t_s:
 * - constant: u_i(t) = V_i;
 * - step:     u_i(t) = before_i for t < time_s, after_i for t ≥ time_s;
 * - schedule: per leg 1…8 breakpoints (t_j, V_j), strictly increasing t_j; before the first the
 *   first voltage, after the last the last voltage, in between hold (V_j for t_j ≤ t < t_j+1) or
 *   linear (V_j + (V_j+1 − V_j)·(t − t_j)/(t_j+1 − t_j)).
 * The plant saturates at its supply voltage; the sources do not clamp.
 */
#ifndef STEWART_OPEN_LOOP_H
#define STEWART_OPEN_LOOP_H

#include "stewart_control.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Capacity of one leg's schedule. */
#define STEWART_OPEN_LOOP_MAX_BREAKPOINTS 8

/** Source shape (wire byte `source`). */
typedef enum {
    STEWART_OPEN_LOOP_CONSTANT = 0,
    STEWART_OPEN_LOOP_STEP = 1,
    STEWART_OPEN_LOOP_SCHEDULE = 2
} stewart_open_loop_source;

/** Schedule interpolation (wire byte `interpolation`). */
typedef enum {
    STEWART_INTERPOLATION_HOLD = 0,
    STEWART_INTERPOLATION_LINEAR = 1
} stewart_interpolation;

/** One breakpoint of a schedule. */
typedef struct {
    float t_s;       /**< time, s */
    float voltage_v; /**< voltage from this time on, V */
} stewart_breakpoint;

/** Up to 8 breakpoints of one leg. */
typedef struct {
    uint8_t count; /**< 1…8 for a valid schedule */
    stewart_breakpoint points[STEWART_OPEN_LOOP_MAX_BREAKPOINTS];
} stewart_leg_schedule;

/** Open-loop configuration (the handshake's kind-2 body); `source` selects the member used. */
typedef struct {
    stewart_open_loop_source source;
    /** constant: V per leg */
    float voltage_v[STEWART_LEG_COUNT];
    /** step: time, s, and the voltages before / from it on, V */
    float time_s;
    float before_v[STEWART_LEG_COUNT];
    float after_v[STEWART_LEG_COUNT];
    /** schedule */
    stewart_interpolation interpolation;
    stewart_leg_schedule legs[STEWART_LEG_COUNT];
} stewart_open_loop_config;

/**
 * Checks the values the selected source uses: finite voltages and times, 1…8 breakpoints per
 * leg with strictly increasing times, defined enumerations.
 * @param error receives the first bad field (may be NULL)
 * @return true when valid
 */
bool stewart_open_loop_config_validate(const stewart_open_loop_config *config,
                                       stewart_config_error *error);

/**
 * The voltages at time `t_s` (stateless).
 * @param config    a validated configuration
 * @param t_s       sample time, s
 * @param voltage_v receives the six voltages, V
 */
void stewart_open_loop_evaluate(const stewart_open_loop_config *config, float t_s,
                                float voltage_v[STEWART_LEG_COUNT]);

#ifdef __cplusplus
}
#endif

#endif /* STEWART_OPEN_LOOP_H */
