/*
 * C API of the host build: the firmware core on a virtual rig, driven by
 * host/sim/firmware.py through ctypes. Time is virtual: nothing happens
 * between calls to sim_run(). One instance per loaded library.
 */
#ifndef SIM_H
#define SIM_H

#include <stdbool.h>
#include <stdint.h>

/* One change of the outputs: valve (1 = SUPPLY), LED, servo pulse and the
 * angle the core commanded (0.1 deg). */
typedef struct {
    uint32_t ms;
    uint8_t valve;
    uint8_t led;
    uint16_t pulse_us;
    uint16_t angle;
} sim_sample_t;

#define SIM_WATCHDOG_MS 500u /* same period as the AVR build (WDTO_500MS) */

/* A new board: erased EEPROM, clock at 0, empty queues, then power-on reset. */
void sim_init(void);

/* Reset the MCU: power-on (watchdog false) or watchdog reset. EEPROM, the
 * clock and already transmitted bytes survive; the receive queue does not. */
void sim_reset(bool watchdog);

/* Put bytes on the wire towards the board; sim_run() delivers them to the
 * UART interrupt (0x18 raises the realtime abort). Returns how many bytes
 * fitted (the wire holds 4095). */
uint32_t sim_rx_push(const uint8_t *data, uint32_t length);

/* Pace delivery at `baud` (8N1, 10 bit times per byte); 0 (the default)
 * delivers every waiting byte within the current millisecond. */
void sim_set_baud(uint32_t baud);

/* Advance virtual time by `ms`, polling the core every millisecond. */
void sim_run(uint32_t ms);

/* Let `ms` pass with the board idle, without polling: as if every poll in that
 * stretch had found nothing to do and kicked the watchdog. Refused (returns
 * false, nothing changes) while bytes wait on the wire or in the receive buffer;
 * the caller must know no sequence is running. It lets a test reach the clock's
 * 24.8- and 49.7-day turns without 2^31 polls. */
bool sim_idle(uint32_t ms);

/* Advance virtual time 1 ms at a time until the firmware has transmitted
 * something (bytes not yet taken), at most `max_ms`; returns the ms run.
 * What a serial read with a timeout does, without a round trip per ms. */
uint32_t sim_run_until_output(uint32_t max_ms);

/* Move transmitted bytes out; returns the count. */
uint32_t sim_tx_take(uint8_t *out, uint32_t max);

/* Move recorded output changes out; returns the count. */
uint32_t sim_timeline_take(sim_sample_t *out, uint32_t max);

/* Bytes lost because a queue was full (receive, transmit, timeline). */
uint32_t sim_lost(void);

uint32_t sim_millis(void);
bool sim_hung(void);
uint8_t sim_eeprom_peek(uint16_t addr);
void sim_eeprom_poke(uint16_t addr, uint8_t value);
uint16_t sim_eeprom_size(void);

/* The analog inputs (a new board reads 0 on every channel). A channel reads
 * `exhaust_counts` while the valve is at EXHAUST and `supply_counts` while it is
 * at SUPPLY: a supply-pressure sensor on a tank sees the tank before a prime
 * draws from it, then the pressure tank and tube settle at together (the bench's
 * tank model computes both). Counts are 10-bit. */
#define SIM_ADC_CHANNELS 8u
void sim_set_adc(uint8_t channel, uint16_t exhaust_counts, uint16_t supply_counts);

/* The table at a supply pressure (0.1 kPa): the angle for a target apex and the
 * margin; -1 below a 2-D table's lowest row. A 1-D table ignores the pressure. */
int32_t sim_lookup_at(uint16_t kpa_tenths, uint16_t target);
int32_t sim_margin_at(uint16_t kpa_tenths);

#endif /* SIM_H */
