/* Servo pulses on D9 (OC1A): Timer1 fast PWM with TOP = ICR1, 0.5 us per
 * count (prescaler 8), 40000 counts = 20 ms = 50 Hz. The hardware keeps the
 * pulses going; software only changes the width. */
#include <avr/io.h>

#include "avr_hal.h"
#include "hal.h"

#define COUNTS_PER_US 2u
#define PERIOD_COUNTS 40000u
#define PULSE_MAX_US 3000u

void servo_pwm_init(void)
{
    DDRB |= _BV(PB1);
    ICR1 = PERIOD_COUNTS - 1u;
    TCCR1A = _BV(COM1A1) | _BV(WGM11);
    TCCR1B = _BV(WGM13) | _BV(WGM12) | _BV(CS11);
}

void hal_servo_write_us(uint16_t pulse_us)
{
    if (pulse_us > PULSE_MAX_US) {
        pulse_us = PULSE_MAX_US;
    }
    OCR1A = (uint16_t)(pulse_us * COUNTS_PER_US);
}
