#include "servo.h"

#include "hal.h"
#include "settings.h"

static uint16_t angle_now;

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

uint32_t servo_move(uint16_t angle)
{
    uint32_t travel = angle > angle_now ? angle - angle_now : angle_now - angle;
    angle_now = angle;
    hal_servo_write_us(pulse_of(angle));
    uint32_t per_deg = settings_get(SETTING_SETTLE_MS_PER_DEG);
    return settings_get(SETTING_SETTLE_BASE_MS) + (per_deg * travel + 9u) / 10u;
}

void servo_init(void)
{
    angle_now = servo_min_angle();
    hal_servo_write_us(pulse_of(angle_now));
}
