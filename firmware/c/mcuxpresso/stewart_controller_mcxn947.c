/*
 * stewart-hil controller for the FRDM-MCXN947 (the paper's board, Section III) on the MCUXpresso
 * SDK: the portable C library (firmware/c) behind LPUART4, the MCU-Link virtual COM port, at
 * 115200 8N1, with CTIMER4 as a free-running 1 MHz clock.
 *
 * Paper Algorithm 1 mapped onto PROTOCOL.md §5 (lockstep; real-time pacing is the same loop):
 *   line 1   initialise variables            -> stewart_session_init / the handshake's config
 *   line 2   initialise UART and timer       -> init_lpuart4(), init_ctimer4()
 *   line 4   receive plant output y_k        -> LPUART_ReadBlocking, byte by byte into the
 *                                               streaming decoder (resyncs on every 0x00)
 *   line 5–16 PID                            -> stewart_session_handle (stewart_pid_update)
 *   line 17  wait until next sampling period -> the plant paces the loop: it sends sample k+1 one
 *                                               period later (real time) or right after applying
 *                                               command k (lockstep); the board answers at once
 *   line 18  transmit u_k                    -> LPUART_WriteBlocking of the Command frame
 *
 * Builds only where the MCUXpresso SDK for the FRDM-MCXN947 is installed (see README.md).
 */
#include "board.h"
#include "clock_config.h"
#include "fsl_clock.h"
#include "fsl_ctimer.h"
#include "fsl_lpuart.h"
#include "pin_mux.h"

#include "stewart_session.h"

#define STEWART_LPUART LPUART4
#define STEWART_LPUART_INSTANCE 4u
#define STEWART_BAUD_BPS 115200u
#define STEWART_CTIMER CTIMER4
#define STEWART_CTIMER_INSTANCE 4u
#define STEWART_CLOCK_HZ 1000000u

/* Loop statistics for a debugger watch window (no console: the UART carries the protocol). */
volatile uint32_t g_samples_answered = 0;
volatile uint32_t g_frame_errors = 0;
volatile uint32_t g_uart_errors = 0;
volatile uint32_t g_max_compute_time_us = 0;
volatile uint32_t g_last_sample_interval_us = 0;

static stewart_session session;
static stewart_decoder decoder;
static stewart_message message;
static stewart_message reply;
static uint8_t frame[STEWART_MAX_FRAME_BYTES];

/* LPUART4 on FLEXCOMM4 clocked from FRO 12 MHz, raw 8N1, no flow control. */
static void init_lpuart4(void)
{
    lpuart_config_t config;
    CLOCK_SetClkDiv(kCLOCK_DivFlexcom4Clk, 1u);
    CLOCK_AttachClk(kFRO12M_to_FLEXCOMM4);
    LPUART_GetDefaultConfig(&config); /* 8 data bits, no parity, 1 stop bit, no flow control */
    config.baudRate_Bps = STEWART_BAUD_BPS;
    config.enableTx = true;
    config.enableRx = true;
    (void)LPUART_Init(STEWART_LPUART, &config, CLOCK_GetLPFlexCommClkFreq(STEWART_LPUART_INSTANCE));
}

/* CTIMER4 from FRO HF, prescaled to count microseconds, free running (wraps after 71.6 min,
 * the session uses wrapping differences). */
static void init_ctimer4(void)
{
    ctimer_config_t config;
    CLOCK_SetClkDiv(kCLOCK_DivCtimer4Clk, 1u);
    CLOCK_AttachClk(kFRO_HF_to_CTIMER4);
    CTIMER_GetDefaultConfig(&config);
    config.prescale = CLOCK_GetCTimerClkFreq(STEWART_CTIMER_INSTANCE) / STEWART_CLOCK_HZ - 1u;
    CTIMER_Init(STEWART_CTIMER, &config);
    CTIMER_StartTimer(STEWART_CTIMER);
}

static uint32_t ctimer_us(void *context)
{
    (void)context;
    return CTIMER_GetTimerCountValue(STEWART_CTIMER);
}

static void send(const stewart_message *out)
{
    size_t len = 0;
    if (stewart_encode_frame(out, frame, sizeof frame, &len) == STEWART_ENCODE_OK) {
        (void)LPUART_WriteBlocking(STEWART_LPUART, frame, len);
    }
}

int main(void)
{
    uint32_t last_sample_us = 0;
    BOARD_InitBootPins();
    BOARD_InitBootClocks();
    init_lpuart4();
    init_ctimer4();
    stewart_session_init(&session);
    stewart_decoder_init(&decoder);

    for (;;) {
        uint8_t byte;
        stewart_decode_error error;
        bool answer = false;
        if (LPUART_ReadBlocking(STEWART_LPUART, &byte, 1u) != kStatus_Success) {
            /* overrun, framing or noise error: the frame in progress is lost; the decoder
             * rejects it at the next 0x00 and the plant retransmits. */
            g_uart_errors++;
            continue;
        }
        switch (stewart_decoder_feed(&decoder, byte, &message, &error)) {
        case STEWART_FEED_MESSAGE:
            if (message.type == STEWART_MSG_PLANT_SAMPLE) {
                const uint32_t now_us = ctimer_us(NULL);
                g_last_sample_interval_us = now_us - last_sample_us;
                last_sample_us = now_us;
            }
            answer = stewart_session_handle(&session, &message, ctimer_us, NULL, &reply);
            break;
        case STEWART_FEED_ERROR:
            g_frame_errors++;
            answer = stewart_session_handle_decode_error(&session, &error, &reply);
            break;
        case STEWART_FEED_PENDING:
        default:
            break;
        }
        if (answer) {
            if (reply.type == STEWART_MSG_COMMAND) {
                g_samples_answered++;
                if (reply.body.command.compute_time_us > g_max_compute_time_us) {
                    g_max_compute_time_us = reply.body.command.compute_time_us;
                }
            }
            send(&reply);
        }
    }
}
