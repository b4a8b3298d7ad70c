/*
 * The discrete PID (paper Algorithm 1 and eq. 21) against sequences computed by hand, plus
 * saturation, anti-windup, the derivative filter and source, validation, the open-loop sources
 * and the quantisation rules. Gains and errors are exact binary fractions, so every expected
 * value below is exact in binary32 and compared bit for bit.
 */
#include "check.h"
#include "stewart_controller.h"
#include "stewart_protocol.h"

/* Drives leg 0 with r = reference[k], y = measured[k] and returns u_k in out[k]. */
static void run_leg(const stewart_pid_config *config, const float *measured, const float *reference,
                    float *out, int steps)
{
    stewart_pid pid;
    stewart_config_error error;
    int k;
    CHECK(stewart_pid_init(&pid, config, &error));
    for (k = 0; k < steps; k++) {
        float y[STEWART_LEG_COUNT] = {0};
        float r[STEWART_LEG_COUNT] = {0};
        float u[STEWART_LEG_COUNT];
        y[0] = measured[k];
        r[0] = reference[k];
        stewart_pid_update(&pid, y, r, u);
        out[k] = u[0];
        CHECK_F32(u[1], 0.0f); /* legs are independent: zero error gives zero output */
    }
}

/* K_P = 2, K_I = 0.5, K_D = 0.25, T = 0.5 s (K_I·T = 0.25, K_D/T = 0.5); r = 1,
 * y = 0, 0.5, 0.75 → e = 1, 0.5, 0.25. */
static void test_eq21_and_algorithm1_by_hand(void)
{
    const float y[3] = {0.0f, 0.5f, 0.75f};
    const float r[3] = {1.0f, 1.0f, 1.0f};
    float u[3];
    stewart_pid_config config;
    stewart_pid_config_default(&config, 2.0f, 0.5f, 0.25f, 0.5f);

    /* eq. 21: u_I = 0.25, 0.375, 0.4375; u_P = 2, 1, 0.5; u_D = 0.5, −0.25, −0.125. */
    run_leg(&config, y, r, u, 3);
    CHECK_F32(u[0], 2.75f);
    CHECK_F32(u[1], 1.125f);
    CHECK_F32(u[2], 0.8125f);

    /* Algorithm 1 (integral of e_{k−1}, e_{−1} = 0): u_I = 0, 0.25, 0.375. */
    config.form = STEWART_PID_FORM_ALGORITHM1;
    run_leg(&config, y, r, u, 3);
    CHECK_F32(u[0], 2.5f);
    CHECK_F32(u[1], 1.0f);
    CHECK_F32(u[2], 0.75f);
}

/* Output saturates at ±output_limit_v, the supply voltage. */
static void test_saturation(void)
{
    const float y[2] = {0.0f, 2.0f};
    const float r[2] = {1.0f, 0.0f};
    float u[2];
    stewart_pid_config config;
    stewart_pid_config_default(&config, 100.0f, 0.0f, 0.0f, 0.5f);
    config.output_limit_v = 12.0f;
    run_leg(&config, y, r, u, 2);
    CHECK_F32(u[0], 12.0f);
    CHECK_F32(u[1], -12.0f);
}

/* K_P = 2, K_I·T = 0.25, limit 1 V, e = 1, 1, 1, then −0.25. */
static void test_anti_windup_by_hand(void)
{
    const float y[4] = {0.0f, 0.0f, 0.0f, 1.25f};
    const float r[4] = {1.0f, 1.0f, 1.0f, 1.0f};
    float u[4];
    stewart_pid_config config;
    stewart_pid_config_default(&config, 2.0f, 0.5f, 0.0f, 0.5f);
    config.output_limit_v = 1.0f;

    /* Off: u_I winds up to 0.75, then 0.75 − 0.0625; u_3 = −0.5 + 0.6875. */
    run_leg(&config, y, r, u, 4);
    CHECK_F32(u[0], 1.0f);
    CHECK_F32(u[2], 1.0f);
    CHECK_F32(u[3], 0.1875f);

    /* Clamp: every update pushes further into saturation, so u_I stays 0; then −0.0625. */
    config.anti_windup = STEWART_ANTI_WINDUP_CLAMP;
    run_leg(&config, y, r, u, 4);
    CHECK_F32(u[0], 1.0f);
    CHECK_F32(u[2], 1.0f);
    CHECK_F32(u[3], -0.5625f);

    /* Back-calculation, gain 1/s (gain·T = 0.5): u_I = 0.25 + 0.5·(1 − 2.25) = −0.375, then
     * −0.125 + 0.5·(1 − 1.875) = −0.5625, then −0.3125 + 0.5·(1 − 1.6875) = −0.65625;
     * u_3 = −0.5 + (−0.65625 − 0.0625) = −1.21875 → saturated to −1. */
    config.anti_windup = STEWART_ANTI_WINDUP_BACK_CALCULATION;
    config.back_calculation_gain = 1.0f;
    {
        stewart_pid pid;
        float yy[STEWART_LEG_COUNT] = {0};
        float rr[STEWART_LEG_COUNT] = {0};
        float out[STEWART_LEG_COUNT];
        const float expected_integral[3] = {-0.375f, -0.5625f, -0.65625f};
        int k;
        CHECK(stewart_pid_init(&pid, &config, NULL));
        for (k = 0; k < 3; k++) {
            rr[0] = 1.0f;
            stewart_pid_update(&pid, yy, rr, out);
            CHECK_F32(out[0], 1.0f);
            CHECK_F32(pid.legs[0].integral_v, expected_integral[k]);
        }
        yy[0] = 1.25f;
        stewart_pid_update(&pid, yy, rr, out);
        CHECK_F32(out[0], -1.0f);
    }
}

/* Filtered derivative, τ = T = 0.5 s: a unit error step gives d_k = a^k/(τ + T), a = 1/2. */
static void test_derivative_filter(void)
{
    const float y[4] = {0.0f, 0.0f, 0.0f, 0.0f};
    const float r[4] = {1.0f, 1.0f, 1.0f, 1.0f};
    float u[4];
    stewart_pid_config config;
    stewart_pid_config_default(&config, 0.0f, 0.0f, 1.0f, 0.5f);
    config.derivative_filter_tau_s = 0.5f;
    run_leg(&config, y, r, u, 4);
    CHECK_F32(u[0], 1.0f);
    CHECK_F32(u[1], 0.5f);
    CHECK_F32(u[2], 0.25f);
    CHECK_F32(u[3], 0.125f);

    /* τ = 0: the paper's plain difference, (e_k − e_{k−1})/T = 2, then 0. */
    config.derivative_filter_tau_s = 0.0f;
    run_leg(&config, y, r, u, 2);
    CHECK_F32(u[0], 2.0f);
    CHECK_F32(u[1], 0.0f);
}

/* Derivative on −y: no kick on the first sample nor on a reference step. */
static void test_derivative_on_measurement(void)
{
    const float y[2] = {0.5f, 0.75f};
    const float r[2] = {1.0f, 2.0f};
    float u[2];
    stewart_pid_config config;
    stewart_pid_config_default(&config, 0.0f, 0.0f, 1.0f, 0.5f);
    config.derivative = STEWART_PID_DERIVATIVE_ON_MEASUREMENT;
    run_leg(&config, y, r, u, 2);
    CHECK_F32(u[0], 0.0f);
    CHECK_F32(u[1], -0.5f); /* −(0.75 − 0.5)/0.5 */
    config.derivative = STEWART_PID_DERIVATIVE_ON_ERROR;
    run_leg(&config, y, r, u, 2);
    CHECK_F32(u[0], 1.0f); /* (0.5 − 0)/0.5 */
    CHECK_F32(u[1], 1.5f); /* (1.25 − 0.5)/0.5 */
}

static void test_reset_restores_initial_state(void)
{
    stewart_pid pid;
    stewart_pid_config config;
    float y[STEWART_LEG_COUNT] = {0};
    float r[STEWART_LEG_COUNT] = {1, 1, 1, 1, 1, 1};
    float first[STEWART_LEG_COUNT];
    float again[STEWART_LEG_COUNT];
    stewart_pid_config_default(&config, 2.0f, 0.5f, 0.25f, 0.5f);
    CHECK(stewart_pid_init(&pid, &config, NULL));
    stewart_pid_update(&pid, y, r, first);
    stewart_pid_update(&pid, y, r, again);
    CHECK(memcmp(first, again, sizeof first) != 0);
    stewart_pid_reset(&pid);
    stewart_pid_update(&pid, y, r, again);
    CHECK(memcmp(first, again, sizeof first) == 0);
}

static void test_validation(void)
{
    stewart_pid_config config;
    stewart_config_error error;
    uint8_t text[64];
    size_t len;
    stewart_pid_config_default(&config, 1.0f, 1.0f, 1.0f, 0.0f);
    CHECK(!stewart_pid_config_validate(&config, &error));
    CHECK(strcmp(error.field, "period_s") == 0);
    len = stewart_config_error_format(&error, text, sizeof text);
    CHECK(len == strlen("`period_s`: must be a finite period > 0 s") &&
          memcmp(text, "`period_s`: must be a finite period > 0 s", len) == 0);

    stewart_pid_config_default(&config, 1.0f, 1.0f, 1.0f, 0.01f);
    CHECK(stewart_pid_config_validate(&config, &error));
    config.anti_windup = STEWART_ANTI_WINDUP_BACK_CALCULATION;
    config.back_calculation_gain = 200.0f; /* gain·T = 2 > 1 */
    CHECK(!stewart_pid_config_validate(&config, &error));
    CHECK(strcmp(error.field, "anti_windup.back_calculation.gain") == 0);
    config.back_calculation_gain = 100.0f; /* gain·T = 1: allowed */
    CHECK(stewart_pid_config_validate(&config, &error));
    config.output_limit_v = 0.0f;
    CHECK(!stewart_pid_config_validate(&config, &error));
    CHECK(strcmp(error.field, "output_limit_v") == 0);
    config.output_limit_v = 12.0f;
    config.derivative_filter_tau_s = -1.0f;
    CHECK(!stewart_pid_config_validate(&config, &error));
    config.derivative_filter_tau_s = 0.0f;
    {
        const uint32_t nan_bits = 0x7FC00000u;
        memcpy(&config.kd, &nan_bits, sizeof config.kd);
    }
    CHECK(!stewart_pid_config_validate(&config, &error));
    CHECK(strcmp(error.field, "kd") == 0);
}

static void test_open_loop(void)
{
    stewart_controller_config config;
    stewart_controller controller;
    stewart_control_input input;
    stewart_config_error error;
    float u[STEWART_LEG_COUNT];
    size_t leg;
    memset(&config, 0, sizeof config);
    memset(&input, 0, sizeof input);
    config.kind = STEWART_CONTROLLER_OPEN_LOOP;

    config.config.open_loop.source = STEWART_OPEN_LOOP_STEP;
    config.config.open_loop.time_s = 0.5f;
    for (leg = 0; leg < STEWART_LEG_COUNT; leg++) {
        config.config.open_loop.before_v[leg] = 0.0f;
        config.config.open_loop.after_v[leg] = (float)leg;
    }
    CHECK(stewart_controller_init(&controller, &config, &error));
    input.t_s = 0.25f;
    stewart_controller_update(&controller, &input, u);
    CHECK_F32(u[5], 0.0f);
    input.t_s = 0.5f; /* t ≥ time_s: after */
    stewart_controller_update(&controller, &input, u);
    CHECK_F32(u[5], 5.0f);

    config.config.open_loop.source = STEWART_OPEN_LOOP_SCHEDULE;
    config.config.open_loop.interpolation = STEWART_INTERPOLATION_LINEAR;
    for (leg = 0; leg < STEWART_LEG_COUNT; leg++) {
        stewart_leg_schedule *s = &config.config.open_loop.legs[leg];
        s->count = 2;
        s->points[0].t_s = 1.0f;
        s->points[0].voltage_v = -1.0f;
        s->points[1].t_s = 2.0f;
        s->points[1].voltage_v = 3.0f;
    }
    CHECK(stewart_controller_init(&controller, &config, &error));
    input.t_s = 0.0f; /* before the first breakpoint: its voltage */
    stewart_controller_update(&controller, &input, u);
    CHECK_F32(u[0], -1.0f);
    input.t_s = 1.25f; /* −1 + 4·0.25 */
    stewart_controller_update(&controller, &input, u);
    CHECK_F32(u[0], 0.0f);
    input.t_s = 9.0f; /* after the last: its voltage */
    stewart_controller_update(&controller, &input, u);
    CHECK_F32(u[0], 3.0f);
    config.config.open_loop.interpolation = STEWART_INTERPOLATION_HOLD;
    CHECK(stewart_controller_init(&controller, &config, &error));
    input.t_s = 1.75f;
    stewart_controller_update(&controller, &input, u);
    CHECK_F32(u[0], -1.0f);

    config.config.open_loop.legs[3].points[1].t_s = 1.0f; /* not strictly increasing */
    CHECK(!stewart_controller_init(&controller, &config, &error));
    CHECK(strcmp(error.field, "legs") == 0 && error.index == 3);
    config.config.open_loop.legs[3].count = 0;
    CHECK(!stewart_controller_init(&controller, &config, &error));

    config.kind = 9;
    CHECK(!stewart_controller_init(&controller, &config, &error));
    CHECK(strcmp(error.field, "kind") == 0);
}

/* PROTOCOL.md §4: half away from zero, saturated, NaN → 0; wire → SI single roundings. */
static void test_quantisation(void)
{
    const uint32_t nan_bits = 0x7FC00000u;
    float nan_f;
    memcpy(&nan_f, &nan_bits, sizeof nan_f);
    CHECK_INT(stewart_round_saturating(2.5, -10, 10), 3);
    CHECK_INT(stewart_round_saturating(-2.5, -10, 10), -3);
    CHECK_INT(stewart_round_saturating(2.4999, -10, 10), 2);
    CHECK_INT(stewart_round_saturating(1e30, -10, 10), 10);
    CHECK_INT(stewart_round_saturating(-1e30, -10, 10), -10);
    CHECK_INT(stewart_round_saturating((double)nan_f, -10, 10), 0);
    CHECK_INT(stewart_mv_from_v(1.0f), 1000);
    CHECK_INT(stewart_mv_from_v(-11.9996f), -12000);
    CHECK_INT(stewart_mv_from_v(40.0f), 32767);
    CHECK_INT(stewart_mv_from_v(-40.0f), -32767);
    CHECK_INT(stewart_mv_from_v(nan_f), 0);
    CHECK_INT(stewart_um_from_m(0.2500006), 250001);
    CHECK_INT(stewart_um_from_m(-0.000001), -1);
    CHECK_INT(stewart_um_from_m(9.0), STEWART_I24_MAX);
    CHECK_INT(stewart_um_from_m(-9.0), STEWART_I24_MIN);
    CHECK_INT(stewart_us_from_s(0.0066666), 6667);
    CHECK_INT(stewart_us_from_s(-1.0), 0);
    CHECK_F32(stewart_m_from_um(250000), 0.25f);
    CHECK_F32(stewart_s_from_us(6667), (float)0.006667);
    {
        /* wire → SI → wire is the identity for every voltage and for lengths across the range */
        int32_t mv;
        int32_t um;
        int mismatches = 0;
        for (mv = -32767; mv <= 32767; mv++) {
            if (stewart_mv_from_v((float)stewart_v_from_mv((int16_t)mv)) != mv) {
                mismatches++;
            }
        }
        for (um = STEWART_I24_MIN; um <= STEWART_I24_MAX; um += 997) {
            if (stewart_um_from_m((double)stewart_m_from_um(um)) != um) {
                mismatches++;
            }
        }
        CHECK_INT(mismatches, 0);
    }
}

int main(void)
{
    test_eq21_and_algorithm1_by_hand();
    test_saturation();
    test_anti_windup_by_hand();
    test_derivative_filter();
    test_derivative_on_measurement();
    test_reset_restores_initial_state();
    test_validation();
    test_open_loop();
    test_quantisation();
    return check_report("test_pid");
}
