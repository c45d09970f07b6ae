/* Handlers of the commands that move hardware: JUMP, ANGLE, PRIME, EXHAUST,
 * ABORT (and HANG in test builds). */
#include "command_handlers.h"
#include "fw.h"
#include "hal_flash.h"
#include "jump_table.h"
#include "parse.h"
#include "reply.h"
#include "sequencer.h"
#include "servo.h"
#include "supply.h"
#include "table_lookup.h"

status_t jump_start(uint32_t obstacle, uint16_t target, uint16_t angle)
{
    if (angle < servo_min_angle() || angle > servo_max_angle()) {
        reply_tenths(angle);
        return STATUS_LIMIT;
    }
    reply_tenths(obstacle);
    reply_str(FSTR("TARGET"));
    reply_tenths(target);
    reply_str(FSTR("ANGLE"));
    reply_tenths(angle);
    sequencer_jump(angle);
    return STATUS_OK;
}

status_t command_jump(char **argv)
{
    uint32_t obstacle;
    if (!parse_tenths(argv[1], &obstacle)) {
        return STATUS_SYNTAX_NUMBER;
    }
    if (sequencer_busy()) {
        return STATUS_BUSY;
    }
    if (!table_ok()) {
        return STATUS_TABLE_CRC;
    }
#ifdef JUMP_TABLE_PRESSURES
    return supply_jump(obstacle);
#else
    const uint32_t lowest = JUMP_TABLE_MIN_OBSTACLE_TENTHS; /* may be 0: no constant compare */
    if (obstacle < lowest || obstacle > JUMP_TABLE_MAX_OBSTACLE_TENTHS) {
        return reply_range(lowest, JUMP_TABLE_MAX_OBSTACLE_TENTHS, true);
    }
    if (sequencer_state() != SEQ_IDLE) {
        return STATUS_BUSY; /* a manual prime is running */
    }
    uint16_t target = (uint16_t)(obstacle + JUMP_TABLE_MARGIN_TENTHS);
    return jump_start(obstacle, target, table_lookup(target));
#endif
}

status_t command_angle(char **argv)
{
    uint32_t angle;
    if (!parse_tenths(argv[1], &angle)) {
        return STATUS_SYNTAX_NUMBER;
    }
    if (sequencer_busy()) {
        return STATUS_BUSY;
    }
    if (angle < servo_min_angle() || angle > servo_max_angle()) {
        return reply_range(servo_min_angle(), servo_max_angle(), true);
    }
    servo_move((uint16_t)angle);
    reply_tenths(angle);
    return STATUS_OK;
}

status_t command_prime(char **argv)
{
    (void)argv;
    if (sequencer_busy()) {
        return STATUS_BUSY;
    }
    sequencer_prime();
    return STATUS_OK;
}

status_t command_exhaust(char **argv)
{
    (void)argv;
    if (sequencer_busy()) {
        return STATUS_BUSY;
    }
    sequencer_exhaust();
    return STATUS_OK;
}

status_t command_abort(char **argv)
{
    (void)argv;
    sequencer_abort();
    return STATUS_OK;
}

#ifdef FW_TEST_HOOKS
status_t command_hang(char **argv)
{
    (void)argv;
    fw_test_hang_request();
    return STATUS_OK;
}
#endif
