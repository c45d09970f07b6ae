/*
 * libFuzzer target: the whole firmware core (parser, dispatch, sequencer,
 * settings) on the host HAL's virtual rig, fed an arbitrary byte stream.
 *
 * The input is a program for the rig. Most bytes go on the serial wire as
 * they are (0x18 included: the host HAL turns it into the realtime abort);
 * a few escape bytes instead drive the rig:
 *
 *   0xFF n   advance virtual time by n * 4 + 1 ms
 *   0xFE     advance virtual time by 1 ms
 *   0xFD a v poke EEPROM byte a % 64 = v (takes effect at the next reset)
 *   0xFC     power-on reset        0xFB     watchdog reset
 *   0xFA x   put the literal byte x on the wire (so 0xFA..0xFF can be sent)
 *
 * After the program the rig runs until the sequencer is idle. Every
 * millisecond the harness reads the new output changes (valve, servo angle)
 * and the transmitted lines, and checks the safety invariants against its own
 * models, independent of the firmware's code; a violation calls abort(), which
 * libFuzzer reports as a crash with the input that caused it:
 *
 *  1. exactly one reply (OK/ERR) per complete received line: the harness
 *     assembles lines itself from the delivered bytes (CR/LF/CRLF end a line,
 *     control bytes dropped, blanks trimmed, > 63 chars = one ERR TOO_LONG);
 *  2. the valve is never on SUPPLY longer than prime_timeout_ms;
 *  3. the valve never goes SUPPLY -> EXHAUST (other than by a manual EXHAUST or
 *     a reset) before the servo can have settled at its commanded angle, with
 *     the settle time taken from the farthest position the servo may still be
 *     at (a move that has not settled leaves it anywhere on its way);
 *  4. after ABORT or 0x18 the gate is commanded to minimum flow in the same
 *     tick, no new stroke starts, and the valve vents within the settle time;
 *  5. no OK for a hardware command while a JUMP or an abort runs (ERR BUSY);
 *  6. settings loaded at any reset obey the firmware's timing rule, and the
 *     core never stalls (no watchdog reset without a test hook).
 *
 * No dynamic allocation: all state is static and reset per input.
 */
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fw.h"
#include "sequencer.h"
#include "servo.h"
#include "settings.h"
#include "sim.h"

#define LINE_MAX_CHARS 63u
#define TAKE_MAX 4096u
#define DRAIN_LIMIT_MS 60000u /* longest possible tail: timeout + exhaust, with room */
#define TIME_BUDGET_MS 6000u /* cap on virtual time per input: ~1 us per simulated ms */


/* The SOFD gate: a move cut short leaves it anywhere between the angles commanded
 * since it last settled. When the move ends follows from the settle settings in
 * force when it is asked, so a settle time SET while the gate is still moving
 * applies to that move (the settings are the only description of the servo). */
typedef struct {
    uint16_t angle;    /* last commanded angle, 0.1 deg */
    uint32_t moved_at; /* when `angle` was commanded */
    uint32_t travel;   /* that move's travel from the farthest place, 0.1 deg */
    uint16_t lo, hi;   /* where the servo may be while moving */
} gate_t;

static struct {
    /* line model (invariant 1) */
    uint32_t line_len;
    bool line_overflow;
    uint32_t lines_expected; /* complete lines delivered since the last reset */
    uint32_t replies_seen;   /* OK/ERR lines transmitted since the last reset */
    /* transmit stream */
    char tx_line[256];
    uint32_t tx_len;
    /* outputs (invariants 2-4) */
    uint32_t now;
    bool supply;
    uint32_t supply_since;
    uint32_t supply_timeout_ms; /* prime_timeout_ms when the valve went to SUPPLY */
    uint32_t tick_settle_base, tick_settle_per_deg; /* the settle settings as a tick began */
    gate_t gate;             /* where the gate physically may be (safety checks) */
    gate_t known;            /* what the firmware can know of it (vent deadlines) */
    bool exempt_exhaust;     /* a manual EXHAUST reply was sent this tick */
    /* sequence tracking (invariants 4, 5) */
    bool in_jump;
    bool aborting;
    uint32_t abort_deadline;
    uint32_t time_used;
    bool watchdog_expected; /* the harness itself asked for a watchdog reset */
    bool booted;            /* past the first power-on (the gate's place is known) */
} h;

static uint32_t gate_settled_at(const gate_t *g);

static void fail(const char *what)
{
    fprintf(stderr, "INVARIANT VIOLATED at %u ms: %s\n", (unsigned)h.now, what);
    fprintf(stderr, "  model: supply %d since %u, angle %u settled at %u (span %u..%u), "
                    "jump %d abort %d vent by %u\n",
            h.supply, (unsigned)h.supply_since, h.gate.angle, (unsigned)gate_settled_at(&h.gate),
            h.gate.lo, h.gate.hi, h.in_jump, h.aborting, (unsigned)h.abort_deadline);
    abort();
}

/* The servo's mechanical range in 0.1 deg (the widest the limit settings allow). */
#define FULL_RANGE_TENTHS 1800u

static uint32_t settle_with(uint32_t base_ms, uint32_t per_deg, uint32_t travel_tenths)
{
    return base_ms + (per_deg * travel_tenths + 9u) / 10u;
}

static uint32_t settle_ms(uint32_t travel_tenths)
{
    return settle_with(settings_get(SETTING_SETTLE_BASE_MS),
                       settings_get(SETTING_SETTLE_MS_PER_DEG), travel_tenths);
}

static uint32_t dist(uint16_t a, uint16_t b) { return a > b ? (uint32_t)(a - b) : (uint32_t)(b - a); }

/* When the gate is sure to be at its commanded angle, under today's settings. */
static uint32_t gate_settled_at(const gate_t *g) { return g->moved_at + settle_ms(g->travel); }

/* Whether the move `g` holds had finished at `ms`, the time of the next command.
 * The firmware decides it with the settle settings in force at that command. The
 * harness sees the command only after the tick, and a settle SET may have come
 * in the same millisecond, before or after it. So either the settings as the
 * tick began or those now may have been the ones in force. */
static bool move_finished(const gate_t *g, uint32_t ms)
{
    uint32_t at_start = settle_with(h.tick_settle_base, h.tick_settle_per_deg, g->travel);
    return ms >= gate_settled_at(g) || ms >= g->moved_at + at_start;
}

/* ---- invariant 1: the harness's own line assembly --------------------------------- */

static void model_byte(uint8_t byte)
{
    if (byte == 0x18u) {
        return; /* realtime abort: taken by the RX interrupt, never part of a line */
    }
    if (byte == '\r' || byte == '\n') {
        if (h.line_overflow || h.line_len != 0u) {
            h.lines_expected++;
        }
        h.line_len = 0;
        h.line_overflow = false;
        return;
    }
    if (byte < 0x20u || byte == 0x7Fu) {
        return;
    }
    if (byte == ' ' && h.line_len == 0u) {
        return;
    }
    /* Trailing blanks are trimmed, but a line of only blanks cannot exist here
     * (leading blanks are skipped), so counting characters is enough to know
     * whether the line is non-empty; its length decides TOO_LONG. */
    if (h.line_len == LINE_MAX_CHARS) {
        h.line_overflow = true;
    } else {
        h.line_len++;
    }
}

/* ---- the transmit stream ------------------------------------------------------------ */

static bool starts(const char *line, const char *prefix)
{
    return strncmp(line, prefix, strlen(prefix)) == 0;
}

/* "EVT <ms> NAME ..." -> pointer to NAME, or NULL. */
static const char *event_name(const char *line)
{
    if (!starts(line, "EVT ")) {
        return NULL;
    }
    const char *p = line + 4;
    while (*p >= '0' && *p <= '9') {
        p++;
    }
    return *p == ' ' ? p + 1 : NULL;
}

static void tx_line_done(void)
{
    const char *line = h.tx_line;
    if (starts(line, "OK ") || starts(line, "ERR ")) {
        h.replies_seen++;
        if (h.replies_seen > h.lines_expected) {
            fail("a reply without a received line");
        }
        bool busy = h.in_jump || h.aborting;
        if (busy && (starts(line, "OK JUMP") || starts(line, "OK ANGLE") ||
                     starts(line, "OK PRIME") || starts(line, "OK EXHAUST") ||
                     starts(line, "OK SET") || starts(line, "OK SAVE") ||
                     starts(line, "OK TABLE"))) {
            fail("a hardware command was accepted during a sequence");
        }
        if (starts(line, "OK JUMP")) {
            h.in_jump = true;
        }
        if (starts(line, "OK EXHAUST")) {
            h.exempt_exhaust = true;
        }
        return;
    }
    const char *name = event_name(line);
    if (name == NULL) {
        return;
    }
    if (strcmp(name, "DONE") == 0 || strcmp(name, "ABORTED") == 0 ||
        strcmp(name, "TIMEOUT") == 0) {
        h.in_jump = false;
        if (strcmp(name, "TIMEOUT") != 0) {
            h.aborting = false;
        }
    }
    if (starts(name, "RESET WATCHDOG")) {
        if (!h.watchdog_expected) {
            fail("the watchdog fired: the main loop stalled");
        }
        h.watchdog_expected = false;
    }
}

static void tx_drain(void)
{
    static uint8_t buf[TAKE_MAX];
    uint32_t n;
    while ((n = sim_tx_take(buf, sizeof buf)) != 0u) {
        for (uint32_t i = 0; i < n; i++) {
            if (buf[i] == '\n') {
                h.tx_line[h.tx_len] = '\0';
                tx_line_done();
                h.tx_len = 0;
            } else if (h.tx_len + 1u < sizeof h.tx_line) {
                h.tx_line[h.tx_len++] = (char)buf[i];
            } else {
                fail("a transmitted line longer than 255 characters");
            }
        }
    }
}

/* ---- invariants 2-4 on the output timeline ---------------------------------------- */

/* The farthest of lo..hi from `angle`. */
static uint32_t travel_to(uint16_t angle, uint16_t lo, uint16_t hi)
{
    return dist(angle, lo) > dist(angle, hi) ? dist(angle, lo) : dist(angle, hi);
}

/* When a command to `angle` at `ms` is sure to have settled (spec:
 * settle_base_ms + settle_ms_per_deg * travel, travel from the farthest place the
 * servo may still be); its travel and the span the servo may occupy meanwhile go
 * to *travel, *lo and *hi. A command to the angle already commanded adds no
 * travel and leaves the move as it is. */
static uint32_t settle_deadline(const gate_t *g, uint32_t ms, uint16_t angle, uint32_t *travel,
                                uint16_t *lo, uint16_t *hi)
{
    *lo = g->lo;
    *hi = g->hi;
    *travel = g->travel;
    uint32_t previous_end = gate_settled_at(g);
    if (angle == g->angle) { /* already heading there: no new travel */
        return ms + settle_ms(0u) > previous_end ? ms + settle_ms(0u) : previous_end;
    }
    if (move_finished(g, ms)) {
        *lo = *hi = g->angle; /* the previous move finished */
    } else if (g->angle < *lo) {
        *lo = g->angle;
    } else if (g->angle > *hi) {
        *hi = g->angle;
    }
    *travel = travel_to(angle, *lo, *hi);
    return ms + settle_ms(*travel);
}

static void gate_command(gate_t *g, uint32_t ms, uint16_t angle)
{
    if (angle == g->angle) {
        return;
    }
    (void)settle_deadline(g, ms, angle, &g->travel, &g->lo, &g->hi);
    g->moved_at = ms;
    g->angle = angle;
}

static void servo_command(uint32_t ms, uint16_t angle)
{
    gate_command(&h.gate, ms, angle);
    gate_command(&h.known, ms, angle);
}

/* The firmware commands `angle` at boot; the gate is somewhere in lo..hi. */
static void gate_boot(gate_t *g, uint16_t angle, uint16_t lo, uint16_t hi)
{
    g->angle = angle;
    g->lo = angle < lo ? angle : lo;
    g->hi = angle > hi ? angle : hi;
    g->travel = travel_to(angle, g->lo, g->hi);
    g->moved_at = h.now;
}

static void timeline_drain(void)
{
    static sim_sample_t samples[256];
    uint32_t n;
    while ((n = sim_timeline_take(samples, 256u)) != 0u) {
        for (uint32_t i = 0; i < n; i++) {
            const sim_sample_t *s = &samples[i];
            if (s->angle != h.gate.angle) {
                servo_command(s->ms, s->angle);
            }
            if (s->valve && !h.supply) {
                h.supply = true;
                h.supply_since = s->ms;
                /* No SET is taken while primed, so this is the limit for the whole
                 * SUPPLY period, also when a reset ends it: the reset vents after
                 * loading its own settings, which must not judge the period. */
                h.supply_timeout_ms = settings_get(SETTING_PRIME_TIMEOUT_MS);
                if (h.aborting) {
                    fail("the valve went to SUPPLY during an abort");
                }
            } else if (!s->valve && h.supply) {
                h.supply = false;
                if (s->ms - h.supply_since > h.supply_timeout_ms) {
                    fail("SUPPLY longer than prime_timeout_ms");
                }
                if (!h.exempt_exhaust && s->ms < gate_settled_at(&h.gate)) {
                    fail("EXHAUST before the servo had settled");
                }
            }
        }
    }
}

static void check_tick(void)
{
    uint32_t ran = h.now - 1u; /* the millisecond that just ran (h.now is the next one) */
    if (h.supply && ran - h.supply_since > h.supply_timeout_ms) {
        fail("still on SUPPLY after prime_timeout_ms");
    }
    if (h.aborting && (int32_t)(ran - h.abort_deadline) > 0 && h.supply) {
        fail("not vented within the settle time after an abort");
    }
    if (sim_lost() != 0u) {
        fail("a queue overflowed (bytes lost)");
    }
    if (sim_hung()) {
        fail("the core hung");
    }
}

/* ---- driving the rig -------------------------------------------------------------- */

static void settings_rule_check(void)
{
    uint32_t settle = settings_settle_max_ms();
    uint32_t prime = settings_get(SETTING_PRIME_MS);
    if (prime < settle) {
        prime = settle;
    }
    if (prime + settle > settings_get(SETTING_PRIME_TIMEOUT_MS)) {
        fail("settings loaded that break the timing rule");
    }
    if (settings_get(SETTING_SERVO_MIN_DEG) >= settings_get(SETTING_SERVO_MAX_DEG)) {
        fail("settings loaded with servo min >= max");
    }
}

static void after_reset(void)
{
    /* A reset drops the receive queue and any partial line; outputs go safe. */
    h.line_len = 0;
    h.line_overflow = false;
    h.lines_expected = 0;
    h.replies_seen = 0;
    h.in_jump = false;
    h.aborting = false;
    h.exempt_exhaust = true; /* the reset itself vents */
    timeline_drain();
    tx_drain();
    h.exempt_exhaust = false;
    if (h.supply) {
        fail("SUPPLY after a reset");
    }
    if (h.tx_len != 0u) {
        fail("a partial line left after boot");
    }
    settings_rule_check();
    /* A reset does not move the gate: it is wherever the last commands left it,
     * which may be outside the limits the reset loaded (limits SET but not
     * saved). The first power-on knows nothing: anywhere in 0..180 deg. The
     * firmware cannot know where the gate stopped either, so its deadlines
     * (`known`) start from the whole range. It then commands minimum flow. */
    uint16_t lo = 0u, hi = FULL_RANGE_TENTHS;
    if (h.booted) {
        lo = h.gate.lo < h.gate.angle ? h.gate.lo : h.gate.angle;
        hi = h.gate.hi > h.gate.angle ? h.gate.hi : h.gate.angle;
        if (h.now >= gate_settled_at(&h.gate)) {
            lo = hi = h.gate.angle; /* the last move had finished */
        }
    }
    h.booted = true;
    gate_boot(&h.gate, servo_angle(), lo, hi);
    gate_boot(&h.known, servo_angle(), 0u, FULL_RANGE_TENTHS);
}

/* One millisecond of virtual time, then every check. `abort_sent` says an ABORT
 * line or a 0x18 byte (and nothing after it) was delivered in this tick. */
static void tick_checked(bool abort_sent)
{
    /* An abort re-commands the minimum-flow angle even when the gate is already
     * on its way there; the vent deadline is that command's settle time. */
    uint16_t lo, hi;
    uint32_t travel;
    h.tick_settle_base = settings_get(SETTING_SETTLE_BASE_MS);
    h.tick_settle_per_deg = settings_get(SETTING_SETTLE_MS_PER_DEG);
    uint32_t vent_by = settle_deadline(&h.known, h.now, servo_min_angle(), &travel, &lo, &hi);
    sim_run(1);
    h.time_used++;
    h.exempt_exhaust = false;
    tx_drain(); /* replies first: they mark the manual EXHAUST exemption */
    timeline_drain();
    h.now = sim_millis();
    if (abort_sent) {
        /* Invariant 4: within this tick the gate is commanded shut and nothing
         * but the abort's own settle-then-vent may still run. */
        if (servo_angle() != servo_min_angle()) {
            fail("the gate was not commanded to minimum flow after an abort");
        }
        if (sequencer_busy() && sequencer_state() != SEQ_SETTLING) {
            fail("the sequence went on after an abort");
        }
        h.in_jump = false;
        h.aborting = sequencer_busy();
        uint32_t known_end = gate_settled_at(&h.known);
        h.abort_deadline = vent_by > known_end ? vent_by : known_end;
        if (!h.aborting && h.supply) {
            fail("an abort left the valve on SUPPLY with nothing to end it");
        }
    }
    if (!sequencer_busy()) {
        h.aborting = false;
    }
    check_tick();
}

static void tick(void) { tick_checked(false); }

static void advance(uint32_t ms)
{
    for (uint32_t i = 0; i < ms && h.time_used < TIME_BUDGET_MS; i++) {
        tick();
    }
}

static void wire_put(uint8_t byte)
{
    while (sim_rx_push(&byte, 1u) == 0u) {
        tick(); /* the wire is full: let the board catch up */
    }
    model_byte(byte);
}

/* Whether the line being sent so far is exactly ABORT (any case). */
static uint8_t word[8];
static uint32_t word_len;

static bool abort_line_ends(uint8_t byte)
{
    if (byte == '\r' || byte == '\n') {
        bool is_abort = word_len == 5u && memcmp(word, "ABORT", 5) == 0;
        word_len = 0;
        return is_abort;
    }
    if (byte == 0x18u || (byte == ' ' && word_len == 0u)) {
        return false;
    }
    if (word_len < sizeof word) {
        word[word_len] = (uint8_t)((byte >= 'a' && byte <= 'z') ? byte - 32 : byte);
    }
    word_len++;
    return false;
}

/* A data byte for the wire. An abort (0x18, or the end of an ABORT line) is
 * delivered in a tick of its own, so its effect can be checked exactly. */
static void feed(uint8_t byte)
{
    bool is_abort = byte == 0x18u || abort_line_ends(byte);
    if (is_abort) {
        tick();
    }
    wire_put(byte);
    if (is_abort) {
        tick_checked(true);
    }
}

static void replies_check(void)
{
    if (h.replies_seen != h.lines_expected) {
        fprintf(stderr, "lines %u replies %u\n", (unsigned)h.lines_expected,
                (unsigned)h.replies_seen);
        fail("not exactly one reply per complete line");
    }
}

static void do_reset(bool watchdog)
{
    tick(); /* deliver what is on the wire first; the reset clears the wire */
    replies_check();
    h.watchdog_expected = watchdog;
    sim_reset(watchdog);
    h.now = sim_millis();
    word_len = 0;
    after_reset();
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    memset(&h, 0, sizeof h);
    word_len = 0;
    sim_init();
    h.now = sim_millis();
    h.tick_settle_base = settings_get(SETTING_SETTLE_BASE_MS);
    h.tick_settle_per_deg = settings_get(SETTING_SETTLE_MS_PER_DEG);
    after_reset();

    for (size_t i = 0; i < size; i++) {
        uint8_t b = data[i];
        switch (b) {
        case 0xFFu:
            advance(i + 1u < size ? (uint32_t)data[++i] * 4u + 1u : 1u);
            break;
        case 0xFEu:
            advance(1u);
            break;
        case 0xFDu:
            if (i + 2u < size) {
                sim_eeprom_poke((uint16_t)(data[i + 1u] % 64u), data[i + 2u]);
                i += 2u;
            }
            break;
        case 0xFCu:
        case 0xFBu:
            do_reset(b == 0xFBu);
            break;
        case 0xFAu:
            if (i + 1u < size) {
                feed(data[++i]);
            }
            break;
        default:
            feed(b);
            break;
        }
    }
    /* Let everything finish: deliver the wire (even past the time budget), then
     * run until idle and vented. */
    tick();
    for (uint32_t ms = 0; ms < DRAIN_LIMIT_MS; ms++) {
        if (!sequencer_busy() && sequencer_state() == SEQ_IDLE && !h.supply) {
            break;
        }
        tick();
    }
    if (sequencer_busy() || h.supply) {
        fail("the sequence never finished (a hang)");
    }
    tx_drain();
    replies_check();
    return 0;
}
