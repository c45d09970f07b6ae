/*
 * The hardware interface the portable core calls. One implementation per
 * target: hal/avr (ATmega328P) and hal/host (virtual rig for tests). The core
 * never includes anything else that touches hardware.
 */
#ifndef HAL_H
#define HAL_H

#include <stdbool.h>
#include <stdint.h>

/* Milliseconds since reset; wraps after 49.7 days (compare with differences). */
uint32_t hal_millis(void);

/* Queue one byte for transmission; waits for room when the queue is full. */
void hal_uart_write(uint8_t byte);

/* Next received byte, or -1 when none is waiting. */
int16_t hal_uart_read(void);

/* True once after a realtime abort byte (0x18) arrived; the receive
 * interrupt sets the flag and never queues the byte. */
bool hal_abort_take(void);

/* Solenoid: true = SUPPLY (prime), false = EXHAUST (safe). */
void hal_valve_set(bool supply);

/* Servo pulse width in microseconds, repeated at 50 Hz. */
void hal_servo_write_us(uint16_t pulse_us);

void hal_led_set(bool on);

/* One 10-bit conversion of ADC channel `channel` (0..7) against AVcc: the
 * reading of a ratiometric sensor powered from the same 5 V (0..1023). */
uint16_t hal_adc_read(uint8_t channel);

uint8_t hal_eeprom_read(uint16_t addr);
void hal_eeprom_write(uint16_t addr, uint8_t value);

/* Proves the main loop is alive; the watchdog resets the MCU otherwise. */
void hal_watchdog_kick(void);

/* True when the last reset came from the watchdog. */
bool hal_reset_was_watchdog(void);

#ifdef FW_TEST_HOOKS
/* Test builds only: stop the main loop for good so the watchdog must fire. */
void hal_test_hang(void);
#endif

#endif /* HAL_H */
