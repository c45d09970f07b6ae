/*
 * ATmega328P entry point and the small pin-level HAL functions: solenoid on
 * D7 (PD7, HIGH = SUPPLY), status LED on D13 (PB5), watchdog, reset cause.
 */
#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/wdt.h>

#include "avr_hal.h"
#include "fw.h"
#include "hal.h"

#define VALVE_BIT PD7
#define LED_BIT PB5

static uint8_t reset_cause __attribute__((section(".noinit")));

/* Runs before main() and before .data/.bss are set up: keep the solenoid
 * driven LOW (EXHAUST) from the first microseconds, remember why we reset,
 * and stop a watchdog that survived the reset from firing again. */
void boot_early(void) __attribute__((naked, used, section(".init3")));
void boot_early(void)
{
    PORTD &= (uint8_t)~_BV(VALVE_BIT);
    DDRD |= _BV(VALVE_BIT);
    reset_cause = MCUSR;
    MCUSR = 0;
    wdt_disable();
}

void hal_valve_set(bool supply)
{
    if (supply) {
        PORTD |= _BV(VALVE_BIT);
    } else {
        PORTD &= (uint8_t)~_BV(VALVE_BIT);
    }
}

void hal_led_set(bool on)
{
    if (on) {
        PORTB |= _BV(LED_BIT);
    } else {
        PORTB &= (uint8_t)~_BV(LED_BIT);
    }
}

void hal_watchdog_kick(void) { wdt_reset(); }
bool hal_reset_was_watchdog(void) { return (reset_cause & _BV(WDRF)) != 0; }

#ifdef FW_TEST_HOOKS
void hal_test_hang(void)
{
    for (;;) {
    }
}
#endif

int main(void)
{
    DDRB |= _BV(LED_BIT);
    uart_init();
    tick_init();
    servo_pwm_init();
    sei();
    wdt_enable(WDTO_500MS);
    fw_init();
    for (;;) {
        fw_poll();
    }
}
