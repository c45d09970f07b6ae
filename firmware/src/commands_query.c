/* Handlers of the read-only reports: STATUS?, INFO?, TABLE?, ID?. */
#include "command_handlers.h"
#include "fmt.h"
#include "fw.h"
#include "hal.h"
#include "hal_flash.h"
#include "jump_table.h"
#include "reply.h"
#include "sequencer.h"
#include "servo.h"
#include "table_lookup.h"

static const char fw_name[] FLASH_ATTR = FW_NAME " " FW_VERSION;
static const char model[] FLASH_ATTR = JUMP_TABLE_MODEL;
static const char cal_sha[] FLASH_ATTR = JUMP_TABLE_CAL_SHA256;
static const char host_version[] FLASH_ATTR = JUMP_TABLE_HOST_VERSION;

void command_status(uint8_t argc, char **argv)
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

void command_info(uint8_t argc, char **argv)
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

void command_table(uint8_t argc, char **argv)
{
    (void)argc;
    (void)argv;
    if (reply_if_busy()) {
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

void command_id(uint8_t argc, char **argv)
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
