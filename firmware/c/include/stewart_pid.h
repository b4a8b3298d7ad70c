/**
 * @file stewart_pid.h
 * @brief The paper's discrete PID, one independent loop per leg on leg length (Section II.C).
 *
 * Per leg, with error e_k = r_k − y_k (m) and period T (s):
 * - proportional  u_P = K_P·e_k;
 * - integral      eq. (21), STEWART_PID_FORM_EQ21 (default):     u_I,k = u_I,k−1 + K_I·T·e_k;
 *                 Algorithm 1 line 9, STEWART_PID_FORM_ALGORITHM1: u_I,k = u_I,k−1 + K_I·T·e_k−1;
 * - derivative    u_D = K_D·d_k with d_k the rate of the error, (e_k − e_k−1)/T (Algorithm 1
 *                 line 11), or of the negated measurement, −(y_k − y_k−1)/T; optionally low-passed:
 *                 d_k = (τ·d_k−1 + Δ_k)/(τ + T) (backward Euler of τ·ḋ + d = ė; τ = 0 is the
 *                 paper's plain difference);
 * - output        u_k = u_P + u_I + u_D (eq. 22), saturated to ±output_limit_v (supply voltage).
 *
 * Initial state (Algorithm 1, line 1): e_−1 = 0, u_I,−1 = 0, d_−1 = 0; for the measurement
 * derivative y_−1 = y_0 (no kick on the first sample).
 *
 * The arithmetic is single-precision `+ − × ÷` in the same order as the Rust crate
 * `stewart-control`, so with IEEE-754 binary32 and no fused multiply-add (build with
 * `-ffp-contract=off`) the voltages are bit-identical to the Rust firmware's.
 */
#ifndef STEWART_PID_H
#define STEWART_PID_H

#include "stewart_control.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Which error the integral accumulates (wire byte `form`). */
typedef enum {
    /** Eq. (21): integrate e_k. The default. */
    STEWART_PID_FORM_EQ21 = 0,
    /** Algorithm 1, line 9: integrate e_{k−1}. */
    STEWART_PID_FORM_ALGORITHM1 = 1
} stewart_pid_form;

/** What the derivative term differentiates (wire byte `derivative`). */
typedef enum {
    /** The error e = r − y, as in the paper. The default. */
    STEWART_PID_DERIVATIVE_ON_ERROR = 0,
    /** The negated measurement −y (no kick on reference steps). */
    STEWART_PID_DERIVATIVE_ON_MEASUREMENT = 1
} stewart_pid_derivative;

/** What the integral does while the output saturates (wire byte `anti_windup`). */
typedef enum {
    /** Keep accumulating (the paper). The default. */
    STEWART_ANTI_WINDUP_OFF = 0,
    /** Conditional integration: skip the step's integral update when the unsaturated output is
     *  beyond the limit and the update pushes it further out; the output is then recomputed with
     *  the held integral and saturated. */
    STEWART_ANTI_WINDUP_CLAMP = 1,
    /** After saturating, u_I += gain·T·(u_saturated − u_unsaturated); 0 < gain ≤ 1/T (1/s). */
    STEWART_ANTI_WINDUP_BACK_CALCULATION = 2
} stewart_anti_windup;

/** PID configuration, the same gains for all six legs (the handshake's kind-1 body). */
typedef struct {
    float kp;                      /**< K_P, V/m */
    float ki;                      /**< K_I, V/(m·s) */
    float kd;                      /**< K_D, V·s/m */
    float period_s;                /**< T, s (> 0) */
    float output_limit_v;          /**< saturation ±limit, V (> 0, the supply voltage) */
    float derivative_filter_tau_s; /**< τ, s (≥ 0; 0 = no filter) */
    stewart_pid_form form;
    stewart_pid_derivative derivative;
    stewart_anti_windup anti_windup;
    float back_calculation_gain;   /**< 1/s, used only with STEWART_ANTI_WINDUP_BACK_CALCULATION */
} stewart_pid_config;

/** Stored variables of one leg's loop (Algorithm 1, lines 15–16). */
typedef struct {
    float previous_error_m;    /**< e_{k−1}, m */
    float previous_measured_m; /**< y_{k−1}, m */
    float integral_v;          /**< u_{I,k−1}, V */
    float rate_m_per_s;        /**< filtered rate d_{k−1}, m/s */
} stewart_pid_leg_state;

/** Six independent PID loops on leg length. */
typedef struct {
    stewart_pid_config config;
    stewart_pid_leg_state legs[STEWART_LEG_COUNT];
    /** False until the first update (selects y_{−1} = y_0 for the measurement derivative). */
    bool started;
} stewart_pid;

/**
 * Fills `config` with the paper's defaults: eq. (21), derivative on error, no filter, no
 * anti-windup, 12 V limit.
 */
void stewart_pid_config_default(stewart_pid_config *config, float kp, float ki, float kd,
                                float period_s);

/**
 * Checks every value: finite gains, period_s > 0, tau ≥ 0, output_limit_v > 0, and for
 * back-calculation 0 < gain ≤ 1/period_s, and that the enumerations are defined.
 * @param config the configuration to check
 * @param error  receives the first bad field (may be NULL)
 * @return true when valid
 */
bool stewart_pid_config_validate(const stewart_pid_config *config, stewart_config_error *error);

/**
 * Validates `config` and initialises `pid` with fresh state (Algorithm 1, line 1).
 * @return true on success; false (with `error` filled, `pid` untouched) on an invalid config
 */
bool stewart_pid_init(stewart_pid *pid, const stewart_pid_config *config,
                      stewart_config_error *error);

/** Returns to the state right after stewart_pid_init (same configuration). */
void stewart_pid_reset(stewart_pid *pid);

/**
 * One leg, one sample (Algorithm 1 lines 5–16 / eq. 21–22) with saturation and anti-windup.
 * @param config      a validated configuration
 * @param leg         the leg's stored variables, updated
 * @param started     false on the first sample after init/reset
 * @param measured_m  y_k, m
 * @param reference_m r_k, m
 * @return u_k, V, within ±output_limit_v (NaN only if an input is NaN)
 */
float stewart_pid_update_leg(const stewart_pid_config *config, stewart_pid_leg_state *leg,
                             bool started, float measured_m, float reference_m);

/**
 * All six legs, one sample.
 * @param pid             an initialised controller
 * @param measured_leg_m  y_k per leg, m
 * @param reference_leg_m r_k per leg, m
 * @param voltage_v       receives u_k per leg, V
 */
void stewart_pid_update(stewart_pid *pid, const float measured_leg_m[STEWART_LEG_COUNT],
                        const float reference_leg_m[STEWART_LEG_COUNT],
                        float voltage_v[STEWART_LEG_COUNT]);

#ifdef __cplusplus
}
#endif

#endif /* STEWART_PID_H */
