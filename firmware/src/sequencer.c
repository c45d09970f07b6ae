#include "sequencer.h"

#include "events.h"
#include "hal.h"
#include "hal_flash.h"
#include "jump_table.h"
#include "servo.h"
#include "settings.h"
#include "supply.h"

typedef enum {
    MODE_IDLE,
    MODE_JUMP_PRIME,   /* SUPPLY until max(prime_ms, servo settle) */
    MODE_JUMP_EXHAUST, /* EXHAUST for exhaust_ms, then DONE */
    MODE_MANUAL_PRIME, /* SUPPLY until EXHAUST, ABORT or the manual limit */
    MODE_ABORT_CLOSE,  /* SUPPLY while the gate closes, then EXHAUST */
} seq_mode_t;

static seq_mode_t mode;
static bool supply;
static uint32_t supply_since; /* when the valve last went to SUPPLY */
static uint32_t prime_end;    /* JUMP: end of the priming time */
static uint32_t deadline;     /* end of the current phase */
#ifdef JUMP_TABLE_PRESSURES
static bool aimed; /* JUMP: the servo was re-aimed at the primed pressure */
#endif

/* Wrap-safe "now is at or after t". */
static bool reached(uint32_t now, uint32_t t) { return (int32_t)(now - t) >= 0; }

static void valve_set(bool to_supply, uint32_t now)
{
    supply = to_supply;
    hal_valve_set(to_supply);
    if (to_supply) {
        supply_since = now;
    }
}

static void vent_and_finish(uint32_t now)
{
    valve_set(false, now);
    mode = MODE_IDLE;
    event_emit(now, FSTR("ABORTED"));
}

void sequencer_init(void)
{
    mode = MODE_IDLE;
    valve_set(false, hal_millis());
    servo_init();
}

bool sequencer_busy(void)
{
    return mode == MODE_JUMP_PRIME || mode == MODE_JUMP_EXHAUST || mode == MODE_ABORT_CLOSE;
}

void sequencer_jump(uint16_t angle)
{
    uint32_t now = hal_millis();
    valve_set(true, now);
    uint32_t settle = servo_move(angle);
    uint32_t prime = settings_get(SETTING_PRIME_MS);
    prime_end = now + prime;
    deadline = now + (prime > settle ? prime : settle);
    mode = MODE_JUMP_PRIME;
#ifdef JUMP_TABLE_PRESSURES
    aimed = false;
#endif
    event_emit(now, FSTR("PRIME"));
    event_emit_angle(now, FSTR("SERVO"), angle);
}

void sequencer_prime(void)
{
    if (mode == MODE_MANUAL_PRIME) {
        return; /* already primed: the timeout is not extended */
    }
    uint32_t now = hal_millis();
    valve_set(true, now);
    mode = MODE_MANUAL_PRIME;
    event_emit(now, FSTR("PRIME"));
}

void sequencer_exhaust(void)
{
    if (mode == MODE_MANUAL_PRIME) {
        uint32_t now = hal_millis();
        valve_set(false, now);
        mode = MODE_IDLE;
        event_emit(now, FSTR("EXHAUST"));
    }
}

void sequencer_abort(void)
{
    if (mode == MODE_ABORT_CLOSE) {
        return; /* already closing: keep the earlier deadline */
    }
    uint32_t now = hal_millis();
    uint32_t settle = servo_move(servo_min_angle());
    if (!supply) {
        vent_and_finish(now);
        return;
    }
    deadline = now + settle;
    mode = MODE_ABORT_CLOSE;
}

void sequencer_poll(void)
{
    uint32_t now = hal_millis();
    if (supply && reached(now, supply_since + settings_get(SETTING_PRIME_TIMEOUT_MS))) {
        valve_set(false, now); /* last line of defence; the settings rules make it unreachable */
        mode = MODE_IDLE;
        event_emit(now, FSTR("TIMEOUT"));
        return;
    }
    switch (mode) {
    case MODE_JUMP_PRIME:
#ifdef JUMP_TABLE_PRESSURES
        if (reached(now, deadline) && !aimed) {
            /* the tube holds the pressure its stroke starts from: aim for it */
            aimed = true;
            uint16_t angle = servo_angle();
            if (!supply_primed(now, &angle)) {
                sequencer_abort(); /* gate to minimum flow, then vent */
                break;
            }
            if (angle != servo_angle()) {
                deadline = now + servo_move(angle);
                event_emit_angle(now, FSTR("SERVO"), angle);
                break;
            }
        }
#endif
        if (reached(now, deadline)) {
            valve_set(false, now);
            deadline = now + settings_get(SETTING_EXHAUST_MS);
            mode = MODE_JUMP_EXHAUST;
            event_emit(now, FSTR("EXHAUST"));
        }
        break;
    case MODE_JUMP_EXHAUST:
        if (reached(now, deadline)) {
            mode = MODE_IDLE;
            event_emit(now, FSTR("DONE"));
        }
        break;
    case MODE_MANUAL_PRIME:
        if (reached(now, supply_since + settings_get(SETTING_PRIME_TIMEOUT_MS) -
                             settings_settle_max_ms())) {
            event_emit(now, FSTR("TIMEOUT"));
            sequencer_abort();
        }
        break;
    case MODE_ABORT_CLOSE:
        if (reached(now, deadline)) {
            vent_and_finish(now);
        }
        break;
    case MODE_IDLE:
        break;
    }
}

seq_state_t sequencer_state(void)
{
    switch (mode) {
    case MODE_JUMP_PRIME:
        return reached(hal_millis(), prime_end) ? SEQ_SETTLING : SEQ_PRIMING;
    case MODE_MANUAL_PRIME:
        return SEQ_PRIMING;
    case MODE_ABORT_CLOSE:
        return SEQ_SETTLING;
    case MODE_JUMP_EXHAUST:
        return SEQ_EXHAUSTING;
    case MODE_IDLE:
        break;
    }
    return SEQ_IDLE;
}

bool sequencer_valve_supply(void) { return supply; }
