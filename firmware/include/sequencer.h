/*
 * The valve/servo state machine: JUMP (prime + servo, then exhaust), manual
 * PRIME/EXHAUST, and ABORT. Every transition leaves the valve in a defined
 * state, and the solenoid is never energised longer than prime_timeout_ms.
 */
#ifndef SEQUENCER_H
#define SEQUENCER_H

#include <stdbool.h>
#include <stdint.h>

typedef enum {
    SEQ_IDLE,
    SEQ_PRIMING,    /* priming time running (JUMP or manual PRIME) */
    SEQ_SETTLING,   /* valve at SUPPLY, waiting for the servo (JUMP or abort) */
    SEQ_EXHAUSTING, /* valve at EXHAUST, stroke running */
} seq_state_t;

/* Safe state: valve to EXHAUST, servo to the minimum-flow angle. */
void sequencer_init(void);

/* True while a JUMP or an abort runs: hardware commands get ERR BUSY. */
bool sequencer_busy(void);

/* Start a JUMP at `angle` (0.1 deg). Call only when not busy. */
void sequencer_jump(uint16_t angle);

/* Manual valve control. Call only when not busy. A manual prime ends by
 * itself (abort procedure) so the valve is at EXHAUST by prime_timeout_ms. */
void sequencer_prime(void);
void sequencer_exhaust(void);

/* Cancel everything: gate to minimum flow, then vent (docs/FIRMWARE.md). */
void sequencer_abort(void);

/* Advance the state machine; call every main-loop pass. */
void sequencer_poll(void);

seq_state_t sequencer_state(void);
bool sequencer_valve_supply(void);

#endif /* SEQUENCER_H */
