/*
 * Benchmark (not a test: prints medians, asserts nothing about speed): one lockstep round trip
 * as the controller and plant see it — encode a PlantSample, feed its bytes through the streaming
 * decoder, run the session (PID), encode the Command, feed it through a second decoder — and the
 * PID update alone. Median of 51 batches of 20 000 iterations, CLOCK_MONOTONIC.
 *
 *   make bench
 */
#define _POSIX_C_SOURCE 200809L
#include "stewart_session.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define BATCHES 51
#define ITERATIONS 20000

static double now_ns(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec * 1e9 + (double)t.tv_nsec;
}

static int compare(const void *a, const void *b)
{
    const double x = *(const double *)a;
    const double y = *(const double *)b;
    return (x > y) - (x < y);
}

static volatile int32_t sink;

int main(void)
{
    static stewart_session session;
    static stewart_decoder controller_rx;
    static stewart_decoder plant_rx;
    stewart_message handshake;
    stewart_message sample;
    stewart_message reply;
    stewart_message decoded;
    double round_trip_ns[BATCHES];
    double pid_ns[BATCHES];
    uint8_t frame[STEWART_MAX_FRAME_BYTES];
    size_t len;
    int batch;
    int i;
    size_t leg;

    memset(&handshake, 0, sizeof handshake);
    handshake.type = STEWART_MSG_HANDSHAKE;
    handshake.body.handshake.period_us = 6667;
    handshake.body.handshake.controller.kind = STEWART_CONTROLLER_PID;
    stewart_pid_config_default(&handshake.body.handshake.controller.config.pid, 250.0f, 40.0f,
                               1.5f, 0.006667f);
    handshake.body.handshake.controller.config.pid.anti_windup = STEWART_ANTI_WINDUP_CLAMP;
    stewart_session_init(&session);
    stewart_decoder_init(&controller_rx);
    stewart_decoder_init(&plant_rx);
    stewart_session_handle(&session, &handshake, NULL, NULL, &reply);

    memset(&sample, 0, sizeof sample);
    sample.type = STEWART_MSG_PLANT_SAMPLE;
    for (leg = 0; leg < STEWART_LEG_COUNT; leg++) {
        sample.body.plant_sample.measured_leg_um[leg] = 250000 + (int32_t)leg * 37;
        sample.body.plant_sample.reference_leg_um[leg] = 251000;
    }
    for (batch = 0; batch < BATCHES; batch++) {
        const double start = now_ns();
        for (i = 0; i < ITERATIONS; i++) {
            size_t k;
            sample.body.plant_sample.sequence++;
            sample.body.plant_sample.time_us += 6667u;
            stewart_encode_frame(&sample, frame, sizeof frame, &len);
            for (k = 0; k < len; k++) {
                if (stewart_decoder_feed(&controller_rx, frame[k], &decoded, NULL) ==
                    STEWART_FEED_MESSAGE) {
                    stewart_session_handle(&session, &decoded, NULL, NULL, &reply);
                }
            }
            stewart_encode_frame(&reply, frame, sizeof frame, &len);
            for (k = 0; k < len; k++) {
                if (stewart_decoder_feed(&plant_rx, frame[k], &decoded, NULL) ==
                    STEWART_FEED_MESSAGE) {
                    sink += decoded.body.command.voltage_mv[0];
                }
            }
        }
        round_trip_ns[batch] = (now_ns() - start) / ITERATIONS;
    }
    {
        stewart_pid pid;
        float y[STEWART_LEG_COUNT] = {0.25f, 0.25f, 0.25f, 0.25f, 0.25f, 0.25f};
        float r[STEWART_LEG_COUNT] = {0.251f, 0.251f, 0.251f, 0.251f, 0.251f, 0.251f};
        float u[STEWART_LEG_COUNT];
        stewart_pid_init(&pid, &handshake.body.handshake.controller.config.pid, NULL);
        for (batch = 0; batch < BATCHES; batch++) {
            const double start = now_ns();
            for (i = 0; i < ITERATIONS; i++) {
                y[i % STEWART_LEG_COUNT] += 1e-7f;
                stewart_pid_update(&pid, y, r, u);
                sink += (int32_t)u[0];
            }
            pid_ns[batch] = (now_ns() - start) / ITERATIONS;
        }
    }
    qsort(round_trip_ns, BATCHES, sizeof round_trip_ns[0], compare);
    qsort(pid_ns, BATCHES, sizeof pid_ns[0], compare);
    printf("lockstep round trip (encode + stream-decode sample, session + PID, encode + "
           "stream-decode command): median %.0f ns (min %.0f, max %.0f)\n",
           round_trip_ns[BATCHES / 2], round_trip_ns[0], round_trip_ns[BATCHES - 1]);
    printf("PID update, six legs: median %.1f ns (min %.1f, max %.1f)\n", pid_ns[BATCHES / 2],
           pid_ns[0], pid_ns[BATCHES - 1]);
    return 0;
}
