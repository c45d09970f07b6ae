/*
 * AVR program for the lookup cycle benchmark (benchmarks/firmware_budget.py).
 * For each input it writes a start marker to GPIOR0, calls table_lookup()
 * (kept in another translation unit and built without LTO, so it is a real
 * call that cannot be moved across the markers), writes an end marker, then
 * publishes the result in GPIOR1/GPIOR2. lookup_cycles.c counts the cycles.
 * With a 2-D table each input is a (pressure, target) pair and the timed call
 * is table_at_pressure() then table_lookup_at(), what a 2-D JUMP runs.
 */
#include <avr/io.h>
#include <avr/interrupt.h>
#include <avr/pgmspace.h>
#include <avr/sleep.h>

#include "bench_inputs.h"
#include "jump_table.h"
#include "table_lookup.h"

#define MARK_START 1u
#define MARK_END 2u

int main(void)
{
    for (uint16_t i = 0; i < BENCH_INPUT_COUNT; i++) {
        uint16_t target = pgm_read_word(&bench_inputs[i]);
#ifdef JUMP_TABLE_PRESSURES
        /* a 2-D table: where the pressure lies between the rows, then the lookup */
        uint16_t kpa = pgm_read_word(&bench_pressures[i]);
        GPIOR0 = MARK_START;
        table_at_t at;
        uint16_t angle = table_at_pressure(kpa, &at) ? table_lookup_at(&at, target) : 0xFFFFu;
        GPIOR0 = MARK_END;
#else
        GPIOR0 = MARK_START;
        uint16_t angle = table_lookup(target);
        GPIOR0 = MARK_END;
#endif
        GPIOR1 = (uint8_t)angle;
        GPIOR2 = (uint8_t)(angle >> 8);
    }
    cli();
    sleep_enable();
    sleep_cpu(); /* sleeping with interrupts off ends the simulation */
    return 0;
}
