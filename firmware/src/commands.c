/*
 * Parsing and dispatch of command lines. Words are case-insensitive; numbers
 * are tenths with at most one fractional digit. Hardware commands are refused
 * with ERR BUSY while a JUMP or an abort runs.
 */
#include "commands.h"

#include <stdint.h>

#include "fmt.h"
#include "fw.h"
#include "hal.h"
#include "hal_flash.h"
#include "jump_table.h"
#include "parse.h"
#include "sequencer.h"
#include "servo.h"
#include "settings.h"
#include "table_lookup.h"

#ifdef FW_TEST_HOOKS
#define TEST_COMMAND_COUNT 1u
#else
#define TEST_COMMAND_COUNT 0u
#endif

typedef void (*handler_t)(uint8_t argc, char **argv);

typedef struct {
    const char *name;
    uint8_t argc; /* words including the command itself */
    handler_t run;
} command_t;

static const char fw_name[] FLASH_ATTR = FW_NAME " " FW_VERSION;
static const char model[] FLASH_ATTR = JUMP_TABLE_MODEL;
static const char cal_sha[] FLASH_ATTR = JUMP_TABLE_CAL_SHA256;
static const char host_version[] FLASH_ATTR = JUMP_TABLE_HOST_VERSION;

static void reply_ok(const char *flash_what)
{
    fmt_str(FSTR("OK "));
    fmt_str(flash_what);
}

static void reply_error(const char *flash_code)
{
    fmt_str(FSTR("ERR "));
    fmt_str(flash_code);
    fmt_eol();
}

static void reply_range(uint32_t lo, uint32_t hi, bool tenths)
{
    fmt_str(FSTR("ERR RANGE "));
    if (tenths) {
        fmt_tenths(lo);
        fmt_char(' ');
        fmt_tenths(hi);
    } else {
        fmt_u32(lo);
        fmt_char(' ');
        fmt_u32(hi);
    }
    fmt_eol();
}

static bool refuse_busy(void)
{
    if (sequencer_busy()) {
        reply_error(FSTR("BUSY"));
        return true;
    }
    return false;
}

static void command_jump(uint8_t argc, char **argv)
{
    (void)argc;
    uint32_t obstacle;
    if (!parse_tenths(argv[1], &obstacle)) {
        reply_error(FSTR("SYNTAX NUMBER"));
        return;
    }
    if (refuse_busy()) {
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

static void command_angle(uint8_t argc, char **argv)
{
    (void)argc;
    uint32_t angle;
    if (!parse_tenths(argv[1], &angle)) {
        reply_error(FSTR("SYNTAX NUMBER"));
        return;
    }
    if (refuse_busy()) {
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

static void command_prime(uint8_t argc, char **argv)
{
    (void)argc;
    (void)argv;
    if (!refuse_busy()) {
        reply_ok(FSTR("PRIME"));
        fmt_eol();
        sequencer_prime();
    }
}

static void command_exhaust(uint8_t argc, char **argv)
{
    (void)argc;
    (void)argv;
    if (!refuse_busy()) {
        reply_ok(FSTR("EXHAUST"));
        fmt_eol();
        sequencer_exhaust();
    }
}

static void command_abort(uint8_t argc, char **argv)
{
    (void)argc;
    (void)argv;
    reply_ok(FSTR("ABORT"));
    fmt_eol();
    sequencer_abort();
}

static void command_status(uint8_t argc, char **argv)
{
    (void)argc;
    (void)argv;
    static const char idle[] FLASH_ATTR = "IDLE";
    static const char priming[] FLASH_ATTR = "PRIMING";
    static const char settling[] FLASH_ATTR = "SETTLING";
    static const char exhausting[] FLASH_ATTR = "EXHAUSTING";
    static const char *const names[] FLASH_ATTR = {idle, priming, settling, exhausting};
    reply_ok(FSTR("STATUS "));
    fmt_str(flash_read_ptr(&names[sequencer_state()]));
    fmt_str(FSTR(" ANGLE "));
    fmt_tenths(servo_angle());
    fmt_str(sequencer_valve_supply() ? FSTR(" VALVE SUPPLY") : FSTR(" VALVE EXHAUST"));
    fmt_eol();
}

static void command_info(uint8_t argc, char **argv)
{
    (void)argc;
    (void)argv;
    reply_ok(FSTR("INFO "));
    fmt_str(fw_name);
    fmt_str(FSTR(" TABLE "));
    fmt_hex8(table_crc_at_boot());
    fmt_str(FSTR(" POINTS "));
    fmt_u32(JUMP_TABLE_POINTS);
    fmt_str(FSTR(" MIN "));
    fmt_tenths(JUMP_TABLE_MIN_OBSTACLE_TENTHS);
    fmt_str(FSTR(" MAX "));
    fmt_tenths(JUMP_TABLE_MAX_OBSTACLE_TENTHS);
    fmt_str(FSTR(" MARGIN "));
    fmt_tenths(JUMP_TABLE_MARGIN_TENTHS);
    fmt_str(FSTR(" SUPPLY "));
    fmt_tenths(JUMP_TABLE_SUPPLY_KPA_TENTHS);
    fmt_str(FSTR(" PAYLOAD "));
    fmt_tenths(JUMP_TABLE_PAYLOAD_G_TENTHS);
    fmt_eol();
}

static void command_table(uint8_t argc, char **argv)
{
    (void)argc;
    (void)argv;
    if (refuse_busy()) {
        return; /* a long listing must not delay the sequencer */
    }
    for (uint8_t i = 0; i < JUMP_TABLE_POINTS; i++) {
        fmt_str(FSTR("ROW "));
        fmt_u32(i);
        fmt_char(' ');
        fmt_tenths(flash_read_u16(&jump_table_apex[i]));
        fmt_char(' ');
        fmt_tenths(flash_read_u16(&jump_table_angle[i]));
        fmt_eol();
        hal_watchdog_kick();
    }
    reply_ok(FSTR("TABLE "));
    fmt_u32(JUMP_TABLE_POINTS);
    fmt_char(' ');
    fmt_hex8(table_crc_at_boot());
    fmt_eol();
}

static void command_id(uint8_t argc, char **argv)
{
    (void)argc;
    (void)argv;
    reply_ok(FSTR("ID MODEL "));
    fmt_str(model);
    fmt_str(FSTR(" CAL "));
    fmt_str(cal_sha);
    fmt_str(FSTR(" HOST "));
    fmt_str(host_version);
    fmt_eol();
}

static void reply_setting(const char *flash_verb, setting_t key)
{
    reply_ok(flash_verb);
    fmt_str(settings_name(key));
    fmt_char(' ');
    fmt_u32(settings_get(key));
    fmt_eol();
}

/* The key named by argv[1], or SETTING_COUNT after replying ERR UNKNOWN. */
static setting_t key_find(char **argv)
{
    setting_t key = settings_find(argv[1]);
    if (key == SETTING_COUNT) {
        fmt_str(FSTR("ERR UNKNOWN "));
        fmt_ram(argv[1]);
        fmt_eol();
    }
    return key;
}

static bool refuse_unless_idle(void)
{
    if (sequencer_state() != SEQ_IDLE) {
        reply_error(FSTR("BUSY"));
        return true;
    }
    return false;
}

static void command_set(uint8_t argc, char **argv)
{
    (void)argc;
    setting_t key = key_find(argv);
    uint32_t value;
    if (key == SETTING_COUNT) {
        return;
    }
    if (!parse_uint(argv[2], &value)) {
        reply_error(FSTR("SYNTAX NUMBER"));
        return;
    }
    if (refuse_unless_idle()) {
        return;
    }
    switch (settings_set(key, value)) {
    case SETTINGS_OK:
        if (key == SETTING_SERVO_MIN_US || key == SETTING_SERVO_MAX_US) {
            servo_move(servo_angle()); /* new pulse scale applies now */
        }
        reply_setting(FSTR("SET "), key);
        break;
    case SETTINGS_RANGE:
        reply_range(settings_min(key), settings_max(key), false);
        break;
    case SETTINGS_ORDER:
        reply_error(FSTR("CONFLICT ORDER"));
        break;
    case SETTINGS_TIMING:
        reply_error(FSTR("CONFLICT TIMING"));
        break;
    }
}

static void command_get(uint8_t argc, char **argv)
{
    (void)argc;
    setting_t key = key_find(argv);
    if (key != SETTING_COUNT) {
        reply_setting(FSTR("GET "), key);
    }
}

static void command_save(uint8_t argc, char **argv)
{
    (void)argc;
    (void)argv;
    if (!refuse_unless_idle()) {
        settings_save();
        reply_ok(FSTR("SAVE"));
        fmt_eol();
    }
}

#ifdef FW_TEST_HOOKS
static void command_hang(uint8_t argc, char **argv)
{
    (void)argc;
    (void)argv;
    reply_ok(FSTR("HANG"));
    fmt_eol();
    hal_test_hang();
}
#endif

static const char name_jump[] FLASH_ATTR = "JUMP";
static const char name_angle[] FLASH_ATTR = "ANGLE";
static const char name_prime[] FLASH_ATTR = "PRIME";
static const char name_exhaust[] FLASH_ATTR = "EXHAUST";
static const char name_abort[] FLASH_ATTR = "ABORT";
static const char name_status[] FLASH_ATTR = "STATUS?";
static const char name_info[] FLASH_ATTR = "INFO?";
static const char name_table[] FLASH_ATTR = "TABLE?";
static const char name_id[] FLASH_ATTR = "ID?";
static const char name_set[] FLASH_ATTR = "SET";
static const char name_get[] FLASH_ATTR = "GET";
static const char name_save[] FLASH_ATTR = "SAVE";
#ifdef FW_TEST_HOOKS
static const char name_hang[] FLASH_ATTR = "HANG";
#endif

#define COMMAND_COUNT (12u + TEST_COMMAND_COUNT)

static const command_t commands[COMMAND_COUNT] FLASH_ATTR = {
    {name_jump, 2u, command_jump},       {name_angle, 2u, command_angle},
    {name_prime, 1u, command_prime},     {name_exhaust, 1u, command_exhaust},
    {name_abort, 1u, command_abort},     {name_status, 1u, command_status},
    {name_info, 1u, command_info},       {name_table, 1u, command_table},
    {name_id, 1u, command_id},           {name_set, 3u, command_set},
    {name_get, 2u, command_get},         {name_save, 1u, command_save},
#ifdef FW_TEST_HOOKS
    {name_hang, 1u, command_hang},
#endif
};

void commands_execute(char *line)
{
    char *argv[PARSE_ARGS_MAX];
    uint8_t argc = parse_split(line, argv);
    for (uint8_t i = 0; i < COMMAND_COUNT; i++) {
        const command_t *c = &commands[i];
        if (parse_word_is(argv[0], flash_read_ptr(&c->name))) {
            if (argc != flash_read_u8(&c->argc)) {
                reply_error(FSTR("SYNTAX ARGS"));
                return;
            }
            ((handler_t)(uintptr_t)flash_read_ptr(&c->run))(argc, argv);
            return;
        }
    }
    fmt_str(FSTR("ERR UNKNOWN "));
    fmt_ram(argv[0]);
    fmt_eol();
}
