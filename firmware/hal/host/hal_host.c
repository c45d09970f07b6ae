/*
 * The host HAL: a virtual 1 ms clock, byte queues for the UART, an in-memory
 * EEPROM, a software watchdog and a timeline of every output change.
 *
 * Received bytes wait on a "wire" and reach the firmware one at a time, as the
 * UART interrupt would deliver them: 0x18 raises the abort flag, any other
 * byte enters a 64-byte ring like the AVR's, and the core is polled after
 * each byte, so the order of lines and realtime aborts is kept.
 */
#include <string.h>

#include "fw.h"
#include "hal.h"
#include "servo.h"
#include "jump_table.h"
#include "sim.h"
#include "table_lookup.h"

#define WIRE_SIZE 4096u
#define RX_SIZE 64u /* as hal/avr/uart.c */
#define BITS_PER_BYTE 10u /* 8N1 */
#define TX_SIZE 65536u
#define TIMELINE_SIZE 8192u
#define EEPROM_SIZE 1024u
#define POLLS_PER_MS_MAX 16u

static struct {
    uint32_t now;
    uint32_t kicked;
    bool hung;
    bool watchdog_reset;
    volatile bool abort_flag;
    uint8_t wire[WIRE_SIZE];
    uint32_t wire_head, wire_tail;
    uint32_t baud;   /* 0: every waiting byte arrives in the current ms */
    uint32_t credit; /* bit times accumulated towards the next byte */
    uint8_t rx[RX_SIZE];
    uint32_t rx_head, rx_tail;
    uint8_t tx[TX_SIZE];
    uint32_t tx_length;
    sim_sample_t timeline[TIMELINE_SIZE];
    uint32_t timeline_length;
    sim_sample_t outputs;
    uint32_t lost;
    uint8_t eeprom[EEPROM_SIZE];
    uint16_t adc_exhaust[SIM_ADC_CHANNELS]; /* counts while the valve is at EXHAUST */
    uint16_t adc_supply[SIM_ADC_CHANNELS];  /* counts once it is at SUPPLY */
} rig;

static void outputs_record(void)
{
    rig.outputs.ms = rig.now;
    rig.outputs.angle = servo_angle();
    if (rig.timeline_length == TIMELINE_SIZE) {
        rig.lost++;
        return;
    }
    rig.timeline[rig.timeline_length++] = rig.outputs;
}

uint32_t hal_millis(void) { return rig.now; }

void hal_uart_write(uint8_t byte)
{
    if (rig.tx_length == TX_SIZE) {
        rig.lost++;
        return;
    }
    rig.tx[rig.tx_length++] = byte;
}

int16_t hal_uart_read(void)
{
    if (rig.rx_head == rig.rx_tail) {
        return -1;
    }
    uint8_t byte = rig.rx[rig.rx_tail];
    rig.rx_tail = (rig.rx_tail + 1u) % RX_SIZE;
    return byte;
}

bool hal_abort_take(void)
{
    bool raised = rig.abort_flag;
    rig.abort_flag = false;
    return raised;
}

void hal_valve_set(bool supply)
{
    rig.outputs.valve = supply;
    outputs_record();
}

void hal_servo_write_us(uint16_t pulse_us)
{
    rig.outputs.pulse_us = pulse_us;
    outputs_record();
}

void hal_led_set(bool on)
{
    if (rig.outputs.led != on) {
        rig.outputs.led = on;
        outputs_record();
    }
}

uint16_t hal_adc_read(uint8_t channel)
{
    channel &= SIM_ADC_CHANNELS - 1u;
    return rig.outputs.valve ? rig.adc_supply[channel] : rig.adc_exhaust[channel];
}

void sim_set_adc(uint8_t channel, uint16_t exhaust_counts, uint16_t supply_counts)
{
    channel &= SIM_ADC_CHANNELS - 1u;
    rig.adc_exhaust[channel] = exhaust_counts & 0x3FFu;
    rig.adc_supply[channel] = supply_counts & 0x3FFu;
}

uint8_t hal_eeprom_read(uint16_t addr) { return addr < EEPROM_SIZE ? rig.eeprom[addr] : 0xFFu; }

void hal_eeprom_write(uint16_t addr, uint8_t value)
{
    if (addr < EEPROM_SIZE) {
        rig.eeprom[addr] = value;
    }
}

void hal_watchdog_kick(void) { rig.kicked = rig.now; }
bool hal_reset_was_watchdog(void) { return rig.watchdog_reset; }
void hal_test_hang(void) { rig.hung = true; }

void sim_init(void)
{
    memset(&rig, 0, sizeof rig);
    memset(rig.eeprom, 0xFF, sizeof rig.eeprom); /* an erased part */
    sim_reset(false);
}

void sim_reset(bool watchdog)
{
    rig.rx_head = rig.rx_tail = 0;
    rig.wire_head = rig.wire_tail = 0;
    rig.credit = 0;
    rig.abort_flag = false;
    rig.hung = false;
    rig.watchdog_reset = watchdog;
    rig.kicked = rig.now;
    rig.outputs.valve = 0; /* pins float at reset; the gate pull-down vents */
    rig.outputs.led = 0;
    outputs_record();
    fw_init();
}

void sim_set_baud(uint32_t baud)
{
    rig.baud = baud;
    rig.credit = 0;
}

uint32_t sim_rx_push(const uint8_t *data, uint32_t length)
{
    uint32_t accepted = 0;
    for (; accepted < length; accepted++) {
        uint32_t next = (rig.wire_head + 1u) % WIRE_SIZE;
        if (next == rig.wire_tail) {
            break;
        }
        rig.wire[rig.wire_head] = data[accepted];
        rig.wire_head = next;
    }
    return accepted;
}

/* What the receive interrupt does with one byte. */
static void rx_interrupt(uint8_t byte)
{
    if (byte == 0x18u) {
        rig.abort_flag = true;
        return;
    }
    uint32_t next = (rig.rx_head + 1u) % RX_SIZE;
    if (next == rig.rx_tail) {
        rig.lost++;
        return;
    }
    rig.rx[rig.rx_head] = byte;
    rig.rx_head = next;
}

static void poll(void)
{
    if (!rig.hung) {
        fw_poll();
    }
}

/* Deliver the bytes that arrive during this millisecond, polling after each. */
static void wire_deliver(void)
{
    if (rig.baud != 0u) {
        rig.credit += rig.baud / 1000u;
    }
    while (rig.wire_tail != rig.wire_head &&
           (rig.baud == 0u || rig.credit >= BITS_PER_BYTE)) {
        if (rig.baud != 0u) {
            rig.credit -= BITS_PER_BYTE;
        }
        rx_interrupt(rig.wire[rig.wire_tail]);
        rig.wire_tail = (rig.wire_tail + 1u) % WIRE_SIZE;
        poll();
    }
    if (rig.wire_tail == rig.wire_head) {
        rig.credit = 0; /* an idle line banks no time */
    }
}

void sim_run(uint32_t ms)
{
    for (uint32_t i = 0; i < ms; i++) {
        if (rig.now - rig.kicked >= SIM_WATCHDOG_MS) {
            sim_reset(true);
        }
        wire_deliver();
        for (uint32_t n = 0; n < POLLS_PER_MS_MAX; n++) {
            poll();
            if (rig.rx_head == rig.rx_tail && !rig.abort_flag) {
                break;
            }
        }
        rig.now++;
    }
}

bool sim_idle(uint32_t ms)
{
    if (rig.wire_tail != rig.wire_head || rig.rx_head != rig.rx_tail || rig.abort_flag) {
        return false;
    }
    rig.now += ms;
    rig.kicked = rig.now;
    return true;
}

uint32_t sim_run_until_output(uint32_t max_ms)
{
    uint32_t ran = 0;
    while (ran < max_ms && rig.tx_length == 0u) {
        sim_run(1u);
        ran++;
    }
    return ran;
}

uint32_t sim_tx_take(uint8_t *out, uint32_t max)
{
    uint32_t n = rig.tx_length < max ? rig.tx_length : max;
    memcpy(out, rig.tx, n);
    memmove(rig.tx, rig.tx + n, rig.tx_length - n);
    rig.tx_length -= n;
    return n;
}

uint32_t sim_timeline_take(sim_sample_t *out, uint32_t max)
{
    uint32_t n = rig.timeline_length < max ? rig.timeline_length : max;
    memcpy(out, rig.timeline, n * sizeof *out);
    memmove(rig.timeline, rig.timeline + n, (rig.timeline_length - n) * sizeof *out);
    rig.timeline_length -= n;
    return n;
}

uint32_t sim_lost(void) { return rig.lost; }
uint32_t sim_millis(void) { return rig.now; }
bool sim_hung(void) { return rig.hung; }
uint8_t sim_eeprom_peek(uint16_t addr) { return hal_eeprom_read(addr); }
void sim_eeprom_poke(uint16_t addr, uint8_t value) { hal_eeprom_write(addr, value); }
uint16_t sim_eeprom_size(void) { return EEPROM_SIZE; }

int32_t sim_lookup_at(uint16_t kpa_tenths, uint16_t target)
{
#ifdef JUMP_TABLE_PRESSURES
    table_at_t at;
    if (!table_at_pressure(kpa_tenths, &at)) {
        return -1;
    }
    return table_lookup_at(&at, target);
#else
    (void)kpa_tenths;
    return table_lookup(target);
#endif
}

int32_t sim_margin_at(uint16_t kpa_tenths)
{
#ifdef JUMP_TABLE_PRESSURES
    table_at_t at;
    if (!table_at_pressure(kpa_tenths, &at)) {
        return -1;
    }
    return table_margin_at(&at);
#else
    (void)kpa_tenths;
    return JUMP_TABLE_MARGIN_TENTHS;
#endif
}
