/* The paper's discrete PID per leg (Algorithm 1 / eqs. 21–22); see stewart_pid.h. */
#include "stewart_pid.h"

#include "stewart_bytes.h"

static bool fail(stewart_config_error *error, const char *field, const char *requirement)
{
    if (error != NULL) {
        error->field = field;
        error->index = STEWART_CONFIG_ERROR_NO_INDEX;
        error->requirement = requirement;
    }
    return false;
}

void stewart_pid_config_default(stewart_pid_config *config, float kp, float ki, float kd,
                                float period_s)
{
    config->kp = kp;
    config->ki = ki;
    config->kd = kd;
    config->period_s = period_s;
    config->output_limit_v = 12.0f;
    config->derivative_filter_tau_s = 0.0f;
    config->form = STEWART_PID_FORM_EQ21;
    config->derivative = STEWART_PID_DERIVATIVE_ON_ERROR;
    config->anti_windup = STEWART_ANTI_WINDUP_OFF;
    config->back_calculation_gain = 0.0f;
}

bool stewart_pid_config_validate(const stewart_pid_config *config, stewart_config_error *error)
{
    static const char finite[] = "must be a finite number";
    if (!stewart_is_finite_f32(config->kp)) {
        return fail(error, "kp", finite);
    }
    if (!stewart_is_finite_f32(config->ki)) {
        return fail(error, "ki", finite);
    }
    if (!stewart_is_finite_f32(config->kd)) {
        return fail(error, "kd", finite);
    }
    if (!(stewart_is_finite_f32(config->period_s) && config->period_s > 0.0f)) {
        return fail(error, "period_s", "must be a finite period > 0 s");
    }
    if (!(stewart_is_finite_f32(config->derivative_filter_tau_s) &&
          config->derivative_filter_tau_s >= 0.0f)) {
        return fail(error, "derivative_filter_tau_s",
                    "must be a finite time constant >= 0 s (0 disables the filter)");
    }
    if (!(stewart_is_finite_f32(config->output_limit_v) && config->output_limit_v > 0.0f)) {
        return fail(error, "output_limit_v", "must be a finite voltage > 0 V");
    }
    if (config->form != STEWART_PID_FORM_EQ21 && config->form != STEWART_PID_FORM_ALGORITHM1) {
        return fail(error, "form", "must be eq21 (0) or algorithm1 (1)");
    }
    if (config->derivative != STEWART_PID_DERIVATIVE_ON_ERROR &&
        config->derivative != STEWART_PID_DERIVATIVE_ON_MEASUREMENT) {
        return fail(error, "derivative", "must be error (0) or measurement (1)");
    }
    switch (config->anti_windup) {
    case STEWART_ANTI_WINDUP_OFF:
    case STEWART_ANTI_WINDUP_CLAMP:
        break;
    case STEWART_ANTI_WINDUP_BACK_CALCULATION: {
        const float gain = config->back_calculation_gain;
        if (!(stewart_is_finite_f32(gain) && gain > 0.0f && gain * config->period_s <= 1.0f)) {
            return fail(error, "anti_windup.back_calculation.gain",
                        "must satisfy 0 < gain <= 1/period_s (1/s)");
        }
        break;
    }
    default:
        return fail(error, "anti_windup", "must be off (0), clamp (1) or back_calculation (2)");
    }
    return true;
}

bool stewart_pid_init(stewart_pid *pid, const stewart_pid_config *config,
                      stewart_config_error *error)
{
    if (!stewart_pid_config_validate(config, error)) {
        return false;
    }
    pid->config = *config;
    stewart_pid_reset(pid);
    return true;
}

void stewart_pid_reset(stewart_pid *pid)
{
    stewart_zero_bytes(pid->legs, sizeof pid->legs);
    pid->started = false;
}

/* Saturation to ±limit_v with the semantics of Rust's f32::clamp (NaN passes through). */
static float saturate(float value_v, float limit_v)
{
    if (value_v < -limit_v) {
        value_v = -limit_v;
    }
    if (value_v > limit_v) {
        value_v = limit_v;
    }
    return value_v;
}

float stewart_pid_update_leg(const stewart_pid_config *config, stewart_pid_leg_state *leg,
                             bool started, float measured_m, float reference_m)
{
    const float period_s = config->period_s;
    const float limit_v = config->output_limit_v;
    /* Algorithm 1, line 5: e_k = r − y_k. */
    const float error_m = reference_m - measured_m;
    /* Line 7: u_P = K_P·e_k. */
    const float proportional_v = config->kp * error_m;
    /* Line 9 (e_{k−1}) or eq. (21) (e_k): u_I = u_{I,k−1} + K_I·T·e. */
    const float integrated_error_m =
        config->form == STEWART_PID_FORM_ALGORITHM1 ? leg->previous_error_m : error_m;
    const float integral_candidate_v = leg->integral_v + config->ki * period_s * integrated_error_m;
    /* Line 11: u_D = K_D·(e_k − e_{k−1})/T, optionally on −y and low-passed. */
    float change_m;
    if (config->derivative == STEWART_PID_DERIVATIVE_ON_MEASUREMENT) {
        change_m = started ? -(measured_m - leg->previous_measured_m) : 0.0f;
    } else {
        change_m = error_m - leg->previous_error_m;
    }
    const float tau_s = config->derivative_filter_tau_s;
    const float rate_m_per_s = (tau_s * leg->rate_m_per_s + change_m) / (tau_s + period_s);
    const float derivative_v = config->kd * rate_m_per_s;
    /* Line 13 / eq. (22), then saturation at the supply voltage. */
    const float unsaturated_v = proportional_v + integral_candidate_v + derivative_v;
    float output_v = saturate(unsaturated_v, limit_v);

    switch (config->anti_windup) {
    case STEWART_ANTI_WINDUP_CLAMP: {
        const float increment_v = integral_candidate_v - leg->integral_v;
        const bool pushes_further = (unsaturated_v > limit_v && increment_v > 0.0f) ||
                                    (unsaturated_v < -limit_v && increment_v < 0.0f);
        if (pushes_further) {
            output_v = saturate(proportional_v + leg->integral_v + derivative_v, limit_v);
        } else {
            leg->integral_v = integral_candidate_v;
        }
        break;
    }
    case STEWART_ANTI_WINDUP_BACK_CALCULATION:
        leg->integral_v = integral_candidate_v +
                          config->back_calculation_gain * period_s * (output_v - unsaturated_v);
        break;
    case STEWART_ANTI_WINDUP_OFF:
    default:
        leg->integral_v = integral_candidate_v;
        break;
    }
    /* Lines 15–16: store e_{k−1} (and y_{k−1}, d_{k−1}); u_{I,k−1} was stored above. */
    leg->previous_error_m = error_m;
    leg->previous_measured_m = measured_m;
    leg->rate_m_per_s = rate_m_per_s;
    return output_v;
}

void stewart_pid_update(stewart_pid *pid, const float measured_leg_m[STEWART_LEG_COUNT],
                        const float reference_leg_m[STEWART_LEG_COUNT],
                        float voltage_v[STEWART_LEG_COUNT])
{
    size_t leg;
    for (leg = 0; leg < STEWART_LEG_COUNT; leg++) {
        voltage_v[leg] = stewart_pid_update_leg(&pid->config, &pid->legs[leg], pid->started,
                                                measured_leg_m[leg], reference_leg_m[leg]);
    }
    pid->started = true;
}
