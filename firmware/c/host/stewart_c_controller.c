/*
 * stewart_c_controller: the stewart-hil controller side in portable C, for a serial line.
 *
 *   stewart_c_controller --device /dev/pts/N [--baud 115200] [--verbose]
 *
 * Opens the device raw 8N1 at the given baud (a pty in tests, a USB-serial adapter in real use),
 * then runs the lockstep loop of PROTOCOL.md §5: wait for a Handshake, answer HandshakeAck (or
 * Error 1/2/3), answer every PlantSample with a Command carrying the echoed sequence and the
 * compute time, go back to waiting on Reset, answer frame errors with Error 6. The plant paces
 * the loop; the controller answers each sample as soon as it is computed.
 * Exits 0 on end of file / hangup (the plant closed the line) or SIGINT/SIGTERM, 2 on bad
 * arguments or when the device cannot be opened or configured, 1 on an I/O error.
 */
#define _DEFAULT_SOURCE
#define _POSIX_C_SOURCE 200809L

#include "stewart_session.h"

#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

static volatile sig_atomic_t stop_requested = 0;

static void on_signal(int signal_number)
{
    (void)signal_number;
    stop_requested = 1;
}

static void usage(FILE *stream)
{
    fprintf(stream,
            "usage: stewart_c_controller --device <path> [--baud <rate>] [--verbose]\n"
            "  --device <path>  serial device: a pty (/dev/pts/N) or a USB-serial adapter\n"
            "  --baud <rate>    9600, 19200, 38400, 57600, 115200 (default), 230400, 460800,\n"
            "                   921600\n"
            "  --verbose        log every message to stderr\n");
}

static int baud_constant(long baud, speed_t *speed)
{
    static const struct {
        long baud;
        speed_t speed;
    } table[] = {{9600, B9600},     {19200, B19200},   {38400, B38400},   {57600, B57600},
                 {115200, B115200}, {230400, B230400}, {460800, B460800}, {921600, B921600}};
    size_t i;
    for (i = 0; i < sizeof table / sizeof table[0]; i++) {
        if (table[i].baud == baud) {
            *speed = table[i].speed;
            return 0;
        }
    }
    return -1;
}

/* Raw 8N1, no flow control, blocking reads of at least one byte. */
static int configure_serial(int fd, speed_t speed)
{
    struct termios tio;
    if (tcgetattr(fd, &tio) != 0) {
        return -1;
    }
    tio.c_iflag &= ~(tcflag_t)(IGNBRK | BRKINT | PARMRK | ISTRIP | INLCR | IGNCR | ICRNL | IXON |
                               IXOFF | IXANY | INPCK);
    tio.c_oflag &= ~(tcflag_t)OPOST;
    tio.c_lflag &= ~(tcflag_t)(ECHO | ECHONL | ICANON | ISIG | IEXTEN);
    tio.c_cflag &= ~(tcflag_t)(CSIZE | PARENB | CSTOPB | CRTSCTS);
    tio.c_cflag |= (tcflag_t)(CS8 | CREAD | CLOCAL);
    tio.c_cc[VMIN] = 1;
    tio.c_cc[VTIME] = 0;
    if (cfsetispeed(&tio, speed) != 0 || cfsetospeed(&tio, speed) != 0) {
        return -1;
    }
    if (tcsetattr(fd, TCSANOW, &tio) != 0) {
        return -1;
    }
    return tcflush(fd, TCIOFLUSH);
}

static uint32_t monotonic_us(void *context)
{
    struct timespec now;
    (void)context;
    clock_gettime(CLOCK_MONOTONIC, &now);
    return (uint32_t)((uint64_t)now.tv_sec * 1000000u + (uint64_t)now.tv_nsec / 1000u);
}

static int write_all(int fd, const uint8_t *bytes, size_t len)
{
    while (len > 0u) {
        const ssize_t n = write(fd, bytes, len);
        if (n < 0) {
            if (errno == EINTR) {
                continue;
            }
            return -1;
        }
        bytes += n;
        len -= (size_t)n;
    }
    return 0;
}

static const char *type_name(uint8_t type)
{
    switch (type) {
    case STEWART_MSG_HANDSHAKE:
        return "Handshake";
    case STEWART_MSG_HANDSHAKE_ACK:
        return "HandshakeAck";
    case STEWART_MSG_PLANT_SAMPLE:
        return "PlantSample";
    case STEWART_MSG_PLANT_POSE:
        return "PlantPose";
    case STEWART_MSG_COMMAND:
        return "Command";
    case STEWART_MSG_ERROR:
        return "Error";
    case STEWART_MSG_RESET:
        return "Reset";
    default:
        return "?";
    }
}

static int send_message(int fd, const stewart_message *message, int verbose)
{
    uint8_t frame[STEWART_MAX_FRAME_BYTES];
    size_t len;
    const stewart_encode_status status = stewart_encode_frame(message, frame, sizeof frame, &len);
    if (status != STEWART_ENCODE_OK) {
        fprintf(stderr, "stewart_c_controller: cannot encode a %s reply (status %d)\n",
                type_name(message->type), (int)status);
        return 0;
    }
    if (verbose) {
        if (message->type == STEWART_MSG_ERROR) {
            fprintf(stderr, "-> Error code %u detail %lu: %.*s\n", message->body.error.code,
                    (unsigned long)message->body.error.detail, (int)message->body.error.text_len,
                    (const char *)message->body.error.text);
        } else if (message->type == STEWART_MSG_COMMAND) {
            fprintf(stderr, "-> Command %u (%u us)\n", message->body.command.sequence,
                    message->body.command.compute_time_us);
        } else {
            fprintf(stderr, "-> %s\n", type_name(message->type));
        }
    }
    return write_all(fd, frame, len);
}

int main(int argc, char **argv)
{
    const char *device = NULL;
    long baud = 115200;
    int verbose = 0;
    int i;
    speed_t speed;
    int fd;
    struct sigaction action;
    static stewart_session session;
    static stewart_decoder decoder;
    static stewart_message message;
    static stewart_message reply;

    for (i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--device") == 0 && i + 1 < argc) {
            device = argv[++i];
        } else if (strcmp(argv[i], "--baud") == 0 && i + 1 < argc) {
            char *end;
            baud = strtol(argv[++i], &end, 10);
            if (*end != '\0') {
                fprintf(stderr, "stewart_c_controller: --baud '%s' is not a number\n", argv[i]);
                return 2;
            }
        } else if (strcmp(argv[i], "--verbose") == 0) {
            verbose = 1;
        } else if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) {
            usage(stdout);
            return 0;
        } else {
            fprintf(stderr, "stewart_c_controller: unexpected argument '%s'\n", argv[i]);
            usage(stderr);
            return 2;
        }
    }
    if (device == NULL) {
        fprintf(stderr, "stewart_c_controller: --device <path> is required\n");
        usage(stderr);
        return 2;
    }
    if (baud_constant(baud, &speed) != 0) {
        fprintf(stderr, "stewart_c_controller: unsupported --baud %ld (see --help)\n", baud);
        return 2;
    }
    fd = open(device, O_RDWR | O_NOCTTY);
    if (fd < 0) {
        fprintf(stderr, "stewart_c_controller: cannot open %s: %s\n", device, strerror(errno));
        return 2;
    }
    if (configure_serial(fd, speed) != 0) {
        fprintf(stderr, "stewart_c_controller: cannot configure %s as raw 8N1 at %ld baud: %s\n",
                device, baud, strerror(errno));
        close(fd);
        return 2;
    }

    memset(&action, 0, sizeof action);
    action.sa_handler = on_signal;
    sigemptyset(&action.sa_mask);
    sigaction(SIGINT, &action, NULL);
    sigaction(SIGTERM, &action, NULL);
    signal(SIGPIPE, SIG_IGN);

    stewart_session_init(&session);
    stewart_decoder_init(&decoder);
    if (verbose) {
        fprintf(stderr, "stewart_c_controller: %s at %ld baud, waiting for a handshake\n", device,
                baud);
    }

    while (!stop_requested) {
        uint8_t buffer[512];
        struct pollfd pfd;
        ssize_t n;
        ssize_t k;
        pfd.fd = fd;
        pfd.events = POLLIN;
        pfd.revents = 0;
        if (poll(&pfd, 1, -1) < 0) {
            if (errno == EINTR) {
                continue;
            }
            fprintf(stderr, "stewart_c_controller: poll: %s\n", strerror(errno));
            close(fd);
            return 1;
        }
        if ((pfd.revents & POLLIN) == 0 && (pfd.revents & (POLLHUP | POLLERR | POLLNVAL)) != 0) {
            break; /* hangup without data left */
        }
        n = read(fd, buffer, sizeof buffer);
        if (n == 0 || (n < 0 && errno == EIO)) {
            break; /* end of file / hangup */
        }
        if (n < 0) {
            if (errno == EINTR || errno == EAGAIN) {
                continue;
            }
            fprintf(stderr, "stewart_c_controller: read: %s\n", strerror(errno));
            close(fd);
            return 1;
        }
        for (k = 0; k < n; k++) {
            stewart_decode_error error;
            bool send = false;
            switch (stewart_decoder_feed(&decoder, buffer[k], &message, &error)) {
            case STEWART_FEED_MESSAGE:
                if (verbose && message.type != STEWART_MSG_PLANT_SAMPLE) {
                    fprintf(stderr, "<- %s\n", type_name(message.type));
                }
                send = stewart_session_handle(&session, &message, monotonic_us, NULL, &reply);
                break;
            case STEWART_FEED_ERROR:
                if (verbose) {
                    fprintf(stderr, "<- bad frame (decode error %d)\n", (int)error.status);
                }
                send = stewart_session_handle_decode_error(&session, &error, &reply);
                break;
            case STEWART_FEED_PENDING:
            default:
                break;
            }
            if (send && send_message(fd, &reply, verbose) != 0) {
                if (errno == EIO || errno == EPIPE) {
                    stop_requested = 1;
                    break;
                }
                fprintf(stderr, "stewart_c_controller: write: %s\n", strerror(errno));
                close(fd);
                return 1;
            }
        }
    }
    if (verbose) {
        fprintf(stderr, "stewart_c_controller: line closed, exiting\n");
    }
    close(fd);
    return 0;
}
