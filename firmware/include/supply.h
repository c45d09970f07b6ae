/*
 * JUMP on a 2-D table (obstacle x supply pressure, built when the calibration
 * spans several supply pressures): the sensor is read when the JUMP arrives,
 * to refuse a tank below the lowest tabled pressure before the valve moves and
 * to send the servo towards its angle while the tube primes; and again at the
 * end of priming, when the tube holds the pressure its stroke will start from,
 * to re-aim the servo at the angle for that pressure (docs/PROTOCOL.md, "JUMP
 * on a 2-D table"). Nothing here is compiled for a 1-D table.
 */
#ifndef SUPPLY_H
#define SUPPLY_H

#include <stdbool.h>
#include <stdint.h>

#include "status.h"

/* Defined only for a 2-D table (jump_table.h says JUMP_TABLE_PRESSURES).
 *
 * The rest of JUMP after its syntax, busy and table checks: reads the sensor,
 * checks the pressure and the obstacle range at it, adds the reply's fields and
 * starts the sequence. */
status_t supply_jump(uint32_t obstacle_tenths);

/* Called by the sequencer at the end of priming (valve at SUPPLY): reads the
 * sensor again (EVT SUPPLY <kPa>) and sets `angle` for the pressure the tube now
 * holds. False when the jump must not go on (EVT PRESSURE LOW <kPa> below the
 * lowest row, EVT RANGE <max> when the obstacle is no longer clearable): the
 * sequencer then runs the abort procedure. */
bool supply_primed(uint32_t now, uint16_t *angle);

#endif /* SUPPLY_H */
