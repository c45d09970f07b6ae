#include "servo.h"

#include "hal.h"
#include "settings.h"

/* The servo's mechanical range in 0.1 deg: the widest the limit settings allow. */
#define SERVO_FULL_RANGE_TENTHS 1800u

static uint16_t angle_now;
/* Where the servo may physically be while a move has not settled: a move cut
 * short by the next one leaves it anywhere between the angles commanded since it
 * last settled, so travel times are taken from the far end of that span. */
static uint16_t span_lo, span_hi;
/* The last move: when it was commanded and its travel (0.1 deg). When it ends is
 * derived from the settle settings in force, never stored: a settle time SET
 * while the gate is still on its way (ANGLE, then SET settle_ms_per_deg, then a
 * JUMP to the same angle) applies to that move too, so a slower servo declared
 * late is still waited for. */
static uint32_t moved_at;
static uint16_t travel_of_move;

uint16_t servo_min_angle(void) { return (uint16_t)(settings_get(SETTING_SERVO_MIN_DEG) * 10u); }
uint16_t servo_max_angle(void) { return (uint16_t)(settings_get(SETTING_SERVO_MAX_DEG) * 10u); }
uint16_t servo_angle(void) { return angle_now; }

/* servo_min_us at 0 deg, servo_max_us at 180 deg, linear in between. */
static uint16_t pulse_of(uint16_t angle)
{
    uint32_t lo = settings_get(SETTING_SERVO_MIN_US);
    uint32_t span = settings_get(SETTING_SERVO_MAX_US) - lo;
    return (uint16_t)(lo + (span * angle + 900u) / 1800u);
}

static uint32_t settle_of(uint32_t travel)
{
    uint32_t per_deg = settings_get(SETTING_SETTLE_MS_PER_DEG);
    return settings_get(SETTING_SETTLE_BASE_MS) + (per_deg * travel + 9u) / 10u;
}

static uint32_t distance(uint16_t a, uint16_t b) { return a > b ? a - b : b - a; }

/* Milliseconds until the last move ends (0 once it has). Measured as time elapsed
 * since the move, unsigned, and never as a signed look at a stored deadline: a
 * deadline left in the past goes "in the future" again 24.8 days later, and a
 * bench left idle that long would then wait as long again for its gate. Elapsed
 * time is exact for 49.7 days of idle, and beyond that the wait it can give is
 * still at most one settle time. */
static uint32_t settle_left(uint32_t now)
{
    uint32_t need = settle_of(travel_of_move);
    uint32_t since = now - moved_at;
    return since >= need ? 0u : need - since;
}

uint32_t servo_move(uint16_t angle)
{
    uint32_t now = hal_millis();
    uint32_t left = settle_left(now);
    bool settled = left == 0u;
    if (settled) {
        span_lo = span_hi = angle_now; /* the last move finished */
    }
    if (angle == angle_now) {
        /* Already there or on its way (an abort re-commands the closed gate): the
         * gate does not move, so when it is there stays as it was; the caller
         * waits for that, and at least the base time of a zero travel. */
        hal_servo_write_us(pulse_of(angle));
        return left > settle_of(0u) ? left : settle_of(0u);
    }
    if (angle_now < span_lo) {
        span_lo = angle_now;
    } else if (angle_now > span_hi) {
        span_hi = angle_now;
    }
    uint32_t from_lo = distance(angle, span_lo);
    uint32_t from_hi = distance(angle, span_hi);
    angle_now = angle;
    moved_at = now;
    travel_of_move = (uint16_t)(from_lo > from_hi ? from_lo : from_hi);
    hal_servo_write_us(pulse_of(angle)); /* after angle_now: the host HAL logs both */
    return settle_of(travel_of_move);
}

/* After a reset the servo is wherever it was last commanded (a watchdog reset
 * can come mid-JUMP), and that may be outside the limits the reset loaded:
 * limits SET but not saved are gone after a reset, the gate they moved is not.
 * So it may be anywhere in 0..180 deg until one travel from the far end passed. */
void servo_init(void)
{
    angle_now = servo_min_angle();
    span_lo = 0u;
    span_hi = SERVO_FULL_RANGE_TENTHS;
    hal_servo_write_us(pulse_of(angle_now));
    uint32_t from_lo = distance(angle_now, span_lo);
    uint32_t from_hi = distance(angle_now, span_hi);
    moved_at = hal_millis();
    travel_of_move = (uint16_t)(from_lo > from_hi ? from_lo : from_hi);
}
