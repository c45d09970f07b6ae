/* Handlers of the commands that move hardware: JUMP, ANGLE, PRIME, EXHAUST,
 * ABORT (and HANG in test builds). */
#include "command_handlers.h"
#include "fmt.h"
#include "hal.h"
#include "hal_flash.h"
#include "jump_table.h"
#include "parse.h"
#include "reply.h"
#include "sequencer.h"
#include "servo.h"
#include "table_lookup.h"

void command_jump(uint8_t argc, char **argv)
{
    (void)argc;
    uint32_t obstacle;
    if (!parse_tenths(argv[1], &obstacle)) {
        reply_error(FSTR("SYNTAX NUMBER"));
        return;
    }
    if (reply_if_busy()) {
        return;
    }
    if (!table_ok()) {
        reply_error(FSTR("TABLE CRC"));
        return;
    }
    const uint32_t lowest = JUMP_TABLE_MIN_OBSTACLE_TENTHS; /* may be 0: no constant compare */
    if (obstacle < lowest || obstacle > JUMP_TABLE_MAX_OBSTACLE_TENTHS) {
        reply_range(lowest, JUMP_TABLE_MAX_OBSTACLE_TENTHS, true);
        return;
    }
    if (sequencer_state() != SEQ_IDLE) {
        reply_error(FSTR("BUSY")); /* a manual prime is running */
        return;
    }
    uint16_t target = (uint16_t)(obstacle + JUMP_TABLE_MARGIN_TENTHS);
    uint16_t angle = table_lookup(target);
    if (angle < servo_min_angle() || angle > servo_max_angle()) {
        fmt_str(FSTR("ERR LIMIT "));
        fmt_tenths(angle);
        fmt_eol();
        return;
    }
    reply_ok(FSTR("JUMP "));
    fmt_tenths(obstacle);
    fmt_str(FSTR(" TARGET "));
    fmt_tenths(target);
    fmt_str(FSTR(" ANGLE "));
    fmt_tenths(angle);
    fmt_eol();
    sequencer_jump(angle);
}

void command_angle(uint8_t argc, char **argv)
{
    (void)argc;
    uint32_t angle;
    if (!parse_tenths(argv[1], &angle)) {
        reply_error(FSTR("SYNTAX NUMBER"));
        return;
    }
    if (reply_if_busy()) {
        return;
    }
    if (angle < servo_min_angle() || angle > servo_max_angle()) {
        reply_range(servo_min_angle(), servo_max_angle(), true);
        return;
    }
    servo_move((uint16_t)angle);
    reply_ok(FSTR("ANGLE "));
    fmt_tenths(angle);
    fmt_eol();
}

void command_prime(uint8_t argc, char **argv)
{
    (void)argc;
    (void)argv;
    if (!reply_if_busy()) {
        reply_ok(FSTR("PRIME"));
        fmt_eol();
        sequencer_prime();
    }
}

void command_exhaust(uint8_t argc, char **argv)
{
    (void)argc;
    (void)argv;
    if (!reply_if_busy()) {
        reply_ok(FSTR("EXHAUST"));
        fmt_eol();
        sequencer_exhaust();
    }
}

void command_abort(uint8_t argc, char **argv)
{
    (void)argc;
    (void)argv;
    reply_ok(FSTR("ABORT"));
    fmt_eol();
    sequencer_abort();
}

#ifdef FW_TEST_HOOKS
void command_hang(uint8_t argc, char **argv)
{
    (void)argc;
    (void)argv;
    reply_ok(FSTR("HANG"));
    fmt_eol();
    hal_test_hang();
}
#endif
