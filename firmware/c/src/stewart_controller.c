/* Kind byte → control law dispatch; see stewart_controller.h. */
#include "stewart_controller.h"

#include "stewart_bytes.h"

bool stewart_controller_kind_known(uint8_t kind)
{
    return kind == STEWART_CONTROLLER_PID || kind == STEWART_CONTROLLER_OPEN_LOOP;
}

bool stewart_controller_init(stewart_controller *controller,
                             const stewart_controller_config *config,
                             stewart_config_error *error)
{
    switch (config->kind) {
    case STEWART_CONTROLLER_PID:
        if (!stewart_pid_init(&controller->law.pid, &config->config.pid, error)) {
            return false;
        }
        break;
    case STEWART_CONTROLLER_OPEN_LOOP:
        if (!stewart_open_loop_config_validate(&config->config.open_loop, error)) {
            return false;
        }
        controller->law.open_loop = config->config.open_loop;
        break;
    default:
        if (error != NULL) {
            error->field = "kind";
            error->index = STEWART_CONFIG_ERROR_NO_INDEX;
            error->requirement = "must be pid (1) or open_loop (2)";
        }
        return false;
    }
    controller->kind = config->kind;
    return true;
}

void stewart_controller_update(stewart_controller *controller, const stewart_control_input *input,
                               float voltage_v[STEWART_LEG_COUNT])
{
    switch (controller->kind) {
    case STEWART_CONTROLLER_PID:
        stewart_pid_update(&controller->law.pid, input->measured_leg_m, input->reference_leg_m,
                           voltage_v);
        break;
    case STEWART_CONTROLLER_OPEN_LOOP:
        stewart_open_loop_evaluate(&controller->law.open_loop, input->t_s, voltage_v);
        break;
    default:
        stewart_zero_bytes(voltage_v, sizeof(float) * STEWART_LEG_COUNT);
        break;
    }
}

void stewart_controller_reset(stewart_controller *controller)
{
    if (controller->kind == STEWART_CONTROLLER_PID) {
        stewart_pid_reset(&controller->law.pid);
    }
}
