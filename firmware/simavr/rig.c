/*
 * rig.c - run the real firmware ELF under simavr, with its UART on a pty.
 *
 * Why not the stock `simavr` command: it has no serial input. Why not the
 * uart_pty part: it makes a symlink at one fixed temp path (two rigs collide),
 * runs its own thread, and anything the firmware prints before the host opens
 * the pty is lost. This program owns the pty itself, single-threaded:
 *
 *   - prints "PTY <slave path>" on stdout, then waits for a client to open it;
 *   - resets the CPU each time a client opens the pty (the Arduino's DTR
 *     auto-reset), and pauses the CPU while no client holds it open;
 *   - feeds received bytes to USART0 no faster than the line rate, only while
 *     the receiver is enabled and simavr's input FIFO is not full (no byte is
 *     dropped by the rig, whatever the host sends);
 *   - logs simulated-time stamps (microseconds since simulation start):
 *       RESET <us>                  the CPU was reset (client connected)
 *       PIN <us> <name> <0|1>       edges of VALVE (PD7) and LED (PB5)
 *       PWM <us> <width_us> <src>   the servo pulse on OC1A/PB1 settled at a
 *                                   new width (two pulses agree); <us> is the
 *                                   first one's rising edge (src T = timer
 *                                   compare output, P = port pin)
 *       OCR1A <us> <value>          the firmware wrote OCR1A
 *       TICK <us>                   every 10 ms of simulated time, so a reader
 *                                   knows how far the simulation has got
 *   - runs at --speed times real time (0 = as fast as the host can);
 *   - feeds the ADC (AVcc = 5.000 V) from --adc-file: lines "<channel>
 *     <mV at EXHAUST> <mV at SUPPLY>", read again at every conversion, so a
 *     host can change the supply-pressure sensor's voltage while the rig runs
 *     (the bench's tank: the tank before a prime, the settled pressure once the
 *     valve is at SUPPLY); channels not listed read 0 mV.
 *
 * Usage: rig [--speed X] [--log FILE] [--link PATH] [--mcu NAME] [--freq HZ]
 *            [--adc-file FILE] ELF
 */
#define _DEFAULT_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <stdarg.h>
#include <pty.h>
#include <signal.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include "avr_adc.h"
#include "avr_ioport.h"
#include "avr_timer.h"
#include "avr_uart.h"
#include "sim_avr.h"
#include "sim_elf.h"

#define RX_MAX 65536u /* host -> AVR bytes buffered in the rig */
#define TX_MAX (1u << 20)
#define BATCH 2000 /* instructions between pty services */
#define UCSR0B_ADDR 0xC1 /* ATmega328P; RXEN0 is bit 4 */
#define RXEN0_BIT 4
/* Wall time between a client's open and the reset. A serial client flushes its
 * input while it opens the port (pyserial: tcflush after configuring it); a
 * banner printed before that flush is lost, and the client then waits for a
 * READY that never comes (seen once in CI under load). An Arduino's bootloader
 * likewise waits after the DTR reset before the sketch runs. */
#define CONNECT_SETTLE_US 100000

typedef struct {
    uint8_t level;
    uint64_t rise, prev_rise;
    uint64_t prev_width; /* width of the previous pulse, cycles */
    uint64_t last_width; /* last logged width, cycles; 0 = none yet */
    char src;
} pwm_track_t;

static avr_t *avr;
static FILE *logf;
static volatile sig_atomic_t stop_requested;
static uint8_t rxq[RX_MAX];
static size_t rx_head, rx_len;
static uint8_t txq[TX_MAX];
static size_t tx_len;
static int xoff;
static pwm_track_t pwm_timer = {.src = 'T'}, pwm_pin = {.src = 'P'};
static int timer_seen;
static uint64_t reset_cycle = UINT64_MAX;
static const char *adc_path;
static uint8_t valve_level;

static uint64_t sim_us(void) { return avr->cycle * 1000000ull / avr->frequency; }

static void on_stop(int sig) {
    (void)sig;
    stop_requested = 1;
}

static void log_line(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
static void log_line(const char *fmt, ...) {
    if (!logf) return;
    va_list ap;
    va_start(ap, fmt);
    vfprintf(logf, fmt, ap);
    va_end(ap);
    fflush(logf);
}

static void on_uart_out(struct avr_irq_t *irq, uint32_t value, void *param) {
    (void)irq;
    (void)param;
    if (tx_len < TX_MAX) txq[tx_len++] = (uint8_t)value;
}

static void on_xoff(struct avr_irq_t *irq, uint32_t value, void *param) {
    (void)irq;
    (void)value;
    (void)param;
    xoff = 1;
}

static void on_xon(struct avr_irq_t *irq, uint32_t value, void *param) {
    (void)irq;
    (void)value;
    (void)param;
    xoff = 0;
}

static void on_pin(struct avr_irq_t *irq, uint32_t value, void *param) {
    (void)irq;
    static uint8_t last[2] = {2, 2};
    int which = (int)(intptr_t)param;
    uint8_t level = value & 1u;
    if (last[which] == level) return;
    last[which] = level;
    if (which == 0) valve_level = level;
    log_line("PIN %llu %s %u\n", (unsigned long long)sim_us(), which ? "LED" : "VALVE", level);
}

/* A conversion starts: give the channel the voltage --adc-file names for the
 * valve's state now. */
static void on_adc_trigger(struct avr_irq_t *irq, uint32_t value, void *param) {
    (void)irq;
    (void)param;
    union {
        avr_adc_mux_t mux;
        uint32_t v;
    } e = {.v = value}; /* as simavr's ADC packs it */
    unsigned channel = e.mux.src;
    uint32_t mv = 0;
    FILE *f = adc_path ? fopen(adc_path, "r") : NULL;
    if (f) {
        unsigned ch, exhaust, supply;
        while (fscanf(f, "%u %u %u", &ch, &exhaust, &supply) == 3) {
            if (ch == channel) mv = valve_level ? supply : exhaust;
        }
        fclose(f);
    }
    if (channel < 8) avr_raise_irq(avr_io_getirq(avr, AVR_IOCTL_ADC_GETIRQ, ADC_IRQ_ADC0 + channel), mv);
}

static int same_width(uint64_t a, uint64_t b) { return a + 2 >= b && a <= b + 2; }

/* A width is logged once two pulses in a row agree: a new OCR1A value applied
 * mid-pulse stretches exactly one pulse, and that one is not a servo command. */
static void pwm_edge(pwm_track_t *t, uint8_t level) {
    if (level == t->level) return;
    t->level = level;
    if (level) {
        t->prev_rise = t->rise;
        t->rise = avr->cycle;
        return;
    }
    uint64_t width = avr->cycle - t->rise;
    int settled = t->prev_width && same_width(width, t->prev_width);
    t->prev_width = width;
    if (!settled || (t->last_width && same_width(width, t->last_width))) return;
    t->last_width = width;
    log_line("PWM %llu %.3f %c\n", (unsigned long long)(t->prev_rise * 1000000ull / avr->frequency),
             (double)width * 1e6 / avr->frequency, t->src);
}

static void on_oc1a(struct avr_irq_t *irq, uint32_t value, void *param) {
    (void)irq;
    (void)param;
    timer_seen = 1;
    pwm_edge(&pwm_timer, value & 1u);
}

static void on_pb1(struct avr_irq_t *irq, uint32_t value, void *param) {
    (void)irq;
    (void)param;
    if (!timer_seen) pwm_edge(&pwm_pin, value & 1u);
}

/*
 * simavr 1.6 does not reschedule Timer1's compare match when OCR1A is written
 * in fast PWM mode (ICR1 top), so a new servo angle would never change the
 * pulse on the pin. After each OCR1AL write (the low byte completes a 16-bit
 * write), stop and restart Timer1's clock through its own TCCR1B write handler,
 * which makes simavr re-read OCR1A. The real chip double-buffers OCR1A and
 * applies it at TOP; here it applies at once, which can stretch the one pulse
 * in flight. Analysis therefore uses the settled width, not the first pulse.
 */
#define OCR1AL_ADDR 0x88
#define TCCR1B_ADDR 0x81
static void on_ocr1a_write(avr_t *a, avr_io_addr_t addr, uint8_t v, void *param) {
    (void)addr;
    (void)v;
    (void)param;
    unsigned io = AVR_DATA_TO_IO(TCCR1B_ADDR);
    uint8_t tccr1b = a->data[TCCR1B_ADDR];
    if (a->io[io].w.c && (tccr1b & 0x07u)) {
        /* the handler ignores a rewrite of the same value: stop the clock, restart it */
        a->io[io].w.c(a, TCCR1B_ADDR, tccr1b & (uint8_t)~0x07u, a->io[io].w.param);
        a->io[io].w.c(a, TCCR1B_ADDR, tccr1b, a->io[io].w.param);
    }
    log_line("OCR1A %llu %u\n", (unsigned long long)sim_us(),
             (unsigned)(a->data[OCR1AL_ADDR] | (a->data[OCR1AL_ADDR + 1] << 8)));
}

/* The rig paces itself; simavr's default sleep callback would usleep too. */
static void no_sleep(avr_t *a, avr_cycle_count_t how_long) {
    (void)a;
    (void)how_long;
}

static uint64_t wall_us(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (uint64_t)ts.tv_sec * 1000000ull + (uint64_t)ts.tv_nsec / 1000u;
}

static void on_reset_state(void) {
    rx_head = rx_len = 0;
    tx_len = 0;
    xoff = 0;
    pwm_timer.level = pwm_pin.level = 0;
    pwm_timer.last_width = pwm_pin.last_width = 0;
    pwm_timer.prev_width = pwm_pin.prev_width = 0;
}

/* Read from the host and write to it without blocking; returns 1 on hangup. */
static int service_pty(int master, int timeout_ms) {
    struct pollfd p = {.fd = master, .events = POLLIN | (tx_len ? POLLOUT : 0)};
    if (poll(&p, 1, timeout_ms) < 0) return errno == EINTR ? 0 : 1;
    if (p.revents & POLLHUP) return 1;
    if ((p.revents & POLLIN) && rx_len < RX_MAX) {
        size_t tail = (rx_head + rx_len) % RX_MAX;
        size_t room = (tail >= rx_head) ? RX_MAX - tail : rx_head - tail;
        if (room > RX_MAX - rx_len) room = RX_MAX - rx_len;
        ssize_t n = read(master, rxq + tail, room);
        if (n > 0) rx_len += (size_t)n;
    }
    if (tx_len) {
        ssize_t n = write(master, txq, tx_len);
        if (n > 0) {
            memmove(txq, txq + n, tx_len - (size_t)n);
            tx_len -= (size_t)n;
        }
    }
    return 0;
}

static int client_present(int master) {
    struct pollfd p = {.fd = master, .events = POLLIN};
    if (poll(&p, 1, 0) < 0) return 0;
    return !(p.revents & POLLHUP);
}

static void usage(void) {
    fprintf(stderr,
            "usage: rig [--speed X] [--log FILE] [--link PATH] [--mcu NAME] [--freq HZ] "
            "[--adc-file FILE] ELF\n");
}

int main(int argc, char **argv) {
    double speed = 1.0;
    const char *log_path = NULL, *link_path = NULL, *mcu = "atmega328p", *elf = NULL;
    uint32_t freq = 16000000u;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--speed") && i + 1 < argc) speed = atof(argv[++i]);
        else if (!strcmp(argv[i], "--log") && i + 1 < argc) log_path = argv[++i];
        else if (!strcmp(argv[i], "--link") && i + 1 < argc) link_path = argv[++i];
        else if (!strcmp(argv[i], "--mcu") && i + 1 < argc) mcu = argv[++i];
        else if (!strcmp(argv[i], "--freq") && i + 1 < argc) freq = (uint32_t)atol(argv[++i]);
        else if (!strcmp(argv[i], "--adc-file") && i + 1 < argc) adc_path = argv[++i];
        else if (argv[i][0] == '-') { usage(); return 2; }
        else elf = argv[i];
    }
    if (!elf) { usage(); return 2; }

    elf_firmware_t fw;
    memset(&fw, 0, sizeof fw);
    if (elf_read_firmware(elf, &fw) != 0) {
        fprintf(stderr, "rig: cannot read ELF %s\n", elf);
        return 2;
    }
    avr = avr_make_mcu_by_name(mcu);
    if (!avr) {
        fprintf(stderr, "rig: simavr does not know the MCU %s\n", mcu);
        return 2;
    }
    avr_init(avr);
    avr->log = LOG_ERROR;
    avr_load_firmware(avr, &fw);
    avr->frequency = freq;
    avr->sleep = no_sleep;
    avr->vcc = avr->avcc = avr->aref = 5000; /* mV: a ratiometric sensor on the 5 V rail */

    if (log_path) {
        logf = fopen(log_path, "w");
        if (!logf) { perror("rig: log"); return 2; }
    }

    uint32_t flags = 0;
    avr_ioctl(avr, AVR_IOCTL_UART_GET_FLAGS('0'), &flags);
    flags &= ~AVR_UART_FLAG_STDIO;
    avr_ioctl(avr, AVR_IOCTL_UART_SET_FLAGS('0'), &flags);
    avr_irq_t *uart_in = avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_INPUT);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUTPUT),
                            on_uart_out, NULL);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUT_XOFF),
                            on_xoff, NULL);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUT_XON),
                            on_xon, NULL);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ('D'), 7), on_pin,
                            (void *)(intptr_t)0);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ('B'), 5), on_pin,
                            (void *)(intptr_t)1);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_TIMER_GETIRQ('1'), TIMER_IRQ_OUT_COMP),
                            on_oc1a, NULL);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ('B'), 1), on_pb1, NULL);

    avr_register_io_write(avr, OCR1AL_ADDR, on_ocr1a_write, NULL);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_ADC_GETIRQ, ADC_IRQ_OUT_TRIGGER),
                            on_adc_trigger, NULL);

    struct termios raw;
    memset(&raw, 0, sizeof raw);
    cfmakeraw(&raw);
    cfsetispeed(&raw, B115200);
    cfsetospeed(&raw, B115200);
    int master, slave;
    char name[128];
    if (openpty(&master, &slave, name, &raw, NULL) != 0) {
        perror("rig: openpty");
        return 2;
    }
    close(slave); /* the master now reports POLLHUP until a client opens the slave */
    fcntl(master, F_SETFL, fcntl(master, F_GETFL) | O_NONBLOCK);
    if (link_path) {
        unlink(link_path);
        if (symlink(name, link_path) != 0) perror("rig: symlink");
    }
    signal(SIGTERM, on_stop);
    signal(SIGINT, on_stop);
    signal(SIGPIPE, SIG_IGN);
    printf("PTY %s\n", name);
    fflush(stdout);

    const uint64_t cycles_per_byte = (uint64_t)freq * 10u / 115200u;
    int connected = 0;
    uint64_t next_feed = 0, wall0 = 0, cyc0 = 0, next_tick_us = 0;
    int status = 0;
    while (!stop_requested) {
        if (!connected) {
            if (!client_present(master)) {
                usleep(10000);
                continue;
            }
            connected = 1;
            usleep(CONNECT_SETTLE_US);
            avr_reset(avr);
            reset_cycle = avr->cycle;
            on_reset_state();
            next_feed = avr->cycle;
            wall0 = wall_us();
            cyc0 = avr->cycle;
            next_tick_us = 0;
            log_line("RESET %llu\n", (unsigned long long)sim_us());
        }
        for (int i = 0; i < BATCH; i++) {
            if (rx_len && !xoff && avr->cycle >= next_feed &&
                (avr->data[UCSR0B_ADDR] & (1u << RXEN0_BIT))) {
                uint8_t b = rxq[rx_head];
                rx_head = (rx_head + 1) % RX_MAX;
                rx_len--;
                next_feed = avr->cycle + cycles_per_byte;
                avr_raise_irq(uart_in, b);
            }
            int state = avr_run(avr);
            /* simavr's watchdog resets through avr_reset(): the PC returns to the
             * reset vector while the cycle counter runs on */
            if (avr->pc == 0 && avr->cycle != reset_cycle) {
                reset_cycle = avr->cycle;
                pwm_timer.level = pwm_pin.level = 0;
                pwm_timer.last_width = pwm_pin.last_width = 0;
                pwm_timer.prev_width = pwm_pin.prev_width = 0;
                log_line("RESET %llu\n", (unsigned long long)sim_us());
            }
            if (state == cpu_Done || state == cpu_Crashed) {
                fprintf(stderr, "rig: the AVR %s at %llu us\n",
                        state == cpu_Done ? "stopped" : "crashed",
                        (unsigned long long)sim_us());
                log_line("HALT %llu %s\n", (unsigned long long)sim_us(),
                         state == cpu_Done ? "done" : "crashed");
                status = 3;
                stop_requested = 1;
                break;
            }
        }
        if (sim_us() >= next_tick_us) {
            log_line("TICK %llu\n", (unsigned long long)sim_us());
            next_tick_us = sim_us() - sim_us() % 10000u + 10000u;
        }
        int wait_ms = 0;
        if (speed > 0) {
            double ahead_us = (double)(avr->cycle - cyc0) * 1e6 / freq / speed -
                              (double)(wall_us() - wall0);
            if (ahead_us > 1000) wait_ms = (int)(ahead_us / 1000);
        }
        if (service_pty(master, wait_ms)) {
            connected = 0; /* client closed the port: pause like a board nobody talks to */
            tx_len = 0;
            rx_len = 0;
        }
    }
    service_pty(master, 0);
    if (logf) fclose(logf);
    if (link_path) unlink(link_path);
    close(master);
    return status;
}
