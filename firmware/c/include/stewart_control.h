/**
 * @file stewart_control.h
 * @brief Types shared by every control law: leg count, the per-sample input, configuration errors.
 *
 * Portable C99, no heap, no libc beyond <stdint.h>, <stddef.h>, <stdbool.h>, <string.h>.
 * Units are in the names: `_m` metres, `_s` seconds, `_v` volts, `_rad` radians.
 */
#ifndef STEWART_CONTROL_H
#define STEWART_CONTROL_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/** Number of legs (and actuators) of the Stewart platform. */
#define STEWART_LEG_COUNT 6

/** What a controller sees at sampling instant k (paper Algorithm 1, line 4). */
typedef struct {
    /** Simulation time of the sample, s (from the wire's µs: `(float)((double)us / 1e6)`). */
    float t_s;
    /** Measured leg lengths y_k, m, leg 1 first. */
    float measured_leg_m[STEWART_LEG_COUNT];
    /** Reference leg lengths r_k (inverse kinematics of the reference pose), m. */
    float reference_leg_m[STEWART_LEG_COUNT];
    /** True when `measured_pose` holds the PlantPose of this sample (pose stream on). */
    bool has_pose;
    /** Measured pose [x, y, z (m), roll, pitch, yaw (rad)]; valid only when `has_pose`. */
    float measured_pose[6];
} stewart_control_input;

/** No index: the error is about the field as a whole. */
#define STEWART_CONFIG_ERROR_NO_INDEX (-1)

/** An invalid configuration value: which field and what it must satisfy (static strings). */
typedef struct {
    /** Field name as written in the scenario, e.g. "period_s". */
    const char *field;
    /** Index of the offending leg/entry, or STEWART_CONFIG_ERROR_NO_INDEX. */
    int index;
    /** The requirement the value failed, e.g. "must be a finite period > 0 s". */
    const char *requirement;
} stewart_config_error;

/**
 * Writes the error as the text of an `Error{invalid_config}` message:
 * "`field`: requirement" or "`field` (entry N): requirement" (same text as the Rust crate),
 * cut to `capacity` bytes (no terminator is written).
 * @param error    the error to describe
 * @param out      destination, `capacity` bytes
 * @param capacity bytes available in `out` (the protocol allows 64)
 * @return number of bytes written (≤ capacity)
 */
size_t stewart_config_error_format(const stewart_config_error *error, uint8_t *out,
                                   size_t capacity);

/** True when `value` is neither infinite nor NaN (no <math.h>). */
bool stewart_is_finite_f32(float value);

#ifdef __cplusplus
}
#endif

#endif /* STEWART_CONTROL_H */
