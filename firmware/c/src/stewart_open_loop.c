/* Open-loop voltage sources (paper Figs. 4–6); see stewart_open_loop.h. */
#include "stewart_open_loop.h"

#include "stewart_bytes.h"

static bool fail_at(stewart_config_error *error, const char *field, int index,
                    const char *requirement)
{
    if (error != NULL) {
        error->field = field;
        error->index = index;
        error->requirement = requirement;
    }
    return false;
}

static bool check_legs(const float values_v[STEWART_LEG_COUNT], const char *field,
                       stewart_config_error *error)
{
    int leg;
    for (leg = 0; leg < STEWART_LEG_COUNT; leg++) {
        if (!stewart_is_finite_f32(values_v[leg])) {
            return fail_at(error, field, leg, "must be a finite voltage");
        }
    }
    return true;
}

bool stewart_open_loop_config_validate(const stewart_open_loop_config *config,
                                       stewart_config_error *error)
{
    int leg;
    switch (config->source) {
    case STEWART_OPEN_LOOP_CONSTANT:
        return check_legs(config->voltage_v, "voltage_v", error);
    case STEWART_OPEN_LOOP_STEP:
        if (!stewart_is_finite_f32(config->time_s)) {
            return fail_at(error, "time_s", STEWART_CONFIG_ERROR_NO_INDEX,
                           "must be a finite number");
        }
        return check_legs(config->before_v, "before_v", error) &&
               check_legs(config->after_v, "after_v", error);
    case STEWART_OPEN_LOOP_SCHEDULE:
        if (config->interpolation != STEWART_INTERPOLATION_HOLD &&
            config->interpolation != STEWART_INTERPOLATION_LINEAR) {
            return fail_at(error, "interpolation", STEWART_CONFIG_ERROR_NO_INDEX,
                           "must be hold (0) or linear (1)");
        }
        for (leg = 0; leg < STEWART_LEG_COUNT; leg++) {
            const stewart_leg_schedule *schedule = &config->legs[leg];
            size_t j;
            if (schedule->count == 0u) {
                return fail_at(error, "legs", leg, "needs at least one breakpoint");
            }
            if (schedule->count > STEWART_OPEN_LOOP_MAX_BREAKPOINTS) {
                return fail_at(error, "legs", leg, "holds more than 8 breakpoints");
            }
            for (j = 0; j < schedule->count; j++) {
                if (!(stewart_is_finite_f32(schedule->points[j].t_s) &&
                      stewart_is_finite_f32(schedule->points[j].voltage_v))) {
                    return fail_at(error, "legs", leg,
                                   "breakpoint times and voltages must be finite");
                }
            }
            for (j = 1; j < schedule->count; j++) {
                if (!(schedule->points[j].t_s > schedule->points[j - 1u].t_s)) {
                    return fail_at(error, "legs", leg, "breakpoint times must increase strictly");
                }
            }
        }
        return true;
    default:
        return fail_at(error, "source", STEWART_CONFIG_ERROR_NO_INDEX,
                       "must be constant (0), step (1) or schedule (2)");
    }
}

/* One leg's schedule at t_s: first voltage before the first breakpoint, then the last
 * breakpoint with t_j <= t, held or interpolated towards the next one. */
static float schedule_voltage_at(const stewart_leg_schedule *schedule, float t_s,
                                 stewart_interpolation interpolation)
{
    size_t index = 0;
    size_t j;
    if (schedule->count == 0u) {
        return 0.0f;
    }
    if (t_s < schedule->points[0].t_s) {
        return schedule->points[0].voltage_v;
    }
    for (j = 0; j < schedule->count; j++) {
        if (schedule->points[j].t_s <= t_s) {
            index = j;
        }
    }
    if (interpolation == STEWART_INTERPOLATION_LINEAR && index + 1u < schedule->count) {
        const stewart_breakpoint current = schedule->points[index];
        const stewart_breakpoint next = schedule->points[index + 1u];
        return current.voltage_v +
               (next.voltage_v - current.voltage_v) * (t_s - current.t_s) / (next.t_s - current.t_s);
    }
    return schedule->points[index].voltage_v;
}

void stewart_open_loop_evaluate(const stewart_open_loop_config *config, float t_s,
                                float voltage_v[STEWART_LEG_COUNT])
{
    size_t leg;
    switch (config->source) {
    case STEWART_OPEN_LOOP_CONSTANT:
        stewart_copy_bytes(voltage_v, config->voltage_v, sizeof config->voltage_v);
        break;
    case STEWART_OPEN_LOOP_STEP:
        stewart_copy_bytes(voltage_v, t_s < config->time_s ? config->before_v : config->after_v,
               sizeof config->before_v);
        break;
    case STEWART_OPEN_LOOP_SCHEDULE:
        for (leg = 0; leg < STEWART_LEG_COUNT; leg++) {
            voltage_v[leg] = schedule_voltage_at(&config->legs[leg], t_s, config->interpolation);
        }
        break;
    default:
        stewart_zero_bytes(voltage_v, sizeof(float) * STEWART_LEG_COUNT);
        break;
    }
}
