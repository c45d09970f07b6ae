#include "supply.h"

#include "jump_table.h"

#ifdef JUMP_TABLE_PRESSURES
#include "events.h"
#include "hal_flash.h"
#include "pressure.h"
#include "command_handlers.h"
#include "reply.h"
#include "sequencer.h"
#include "servo.h"
#include "table_lookup.h"

static uint16_t jump_obstacle; /* of the JUMP now priming */

/* The target apex and its angle for `obstacle` at `at`. */
static uint16_t aim(const table_at_t *at, uint16_t obstacle, uint16_t *angle)
{
    uint16_t target = (uint16_t)(obstacle + table_margin_at(at));
    *angle = table_lookup_at(at, target);
    return target;
}

status_t supply_jump(uint32_t obstacle)
{
    uint16_t kpa = pressure_read(0);
    table_at_t at;
    if (!table_at_pressure(kpa, &at)) {
        reply_tenths(kpa);
        reply_tenths(flash_read_u16(&jump_table_pressure[0]));
        return STATUS_PRESSURE_LOW;
    }
    uint16_t lowest = table_min_obstacle_at(&at);
    uint16_t highest = table_max_obstacle_at(&at);
    if (obstacle < lowest || obstacle > highest) {
        return reply_range(lowest, highest, true);
    }
    if (sequencer_state() != SEQ_IDLE) {
        return STATUS_BUSY; /* a manual prime is running */
    }
    uint16_t angle;
    uint16_t target = aim(&at, (uint16_t)obstacle, &angle);
    jump_obstacle = (uint16_t)obstacle;
    status_t status = jump_start(obstacle, target, angle);
    if (status == STATUS_OK) {
        reply_str(FSTR("SUPPLY"));
        reply_tenths(kpa);
    }
    return status;
}

bool supply_primed(uint32_t now, uint16_t *angle)
{
    uint16_t kpa = pressure_read(0);
    table_at_t at;
    if (!table_at_pressure(kpa, &at)) {
        event_emit_tenths(now, FSTR("PRESSURE LOW"), kpa);
        return false;
    }
    event_emit_tenths(now, FSTR("SUPPLY"), kpa);
    uint16_t highest = table_max_obstacle_at(&at);
    if (jump_obstacle > highest || jump_obstacle < table_min_obstacle_at(&at)) {
        event_emit_tenths(now, FSTR("RANGE"), highest);
        return false;
    }
    aim(&at, jump_obstacle, angle);
    return *angle >= servo_min_angle() && *angle <= servo_max_angle();
}
#endif
