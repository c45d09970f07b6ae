/* Handlers of the read-only reports: STATUS?, INFO?, TABLE?, ID?. */
#include "command_handlers.h"
#include "fmt.h"
#include "fw.h"
#include "hal.h"
#include "hal_flash.h"
#include "jump_table.h"
#include "reply.h"
#include "pressure.h"
#include "sequencer.h"
#include "servo.h"
#include "table_lookup.h"

static const char fw_name[] FLASH_ATTR = FW_NAME " " FW_VERSION;
static const char model[] FLASH_ATTR = JUMP_TABLE_MODEL;
static const char cal_sha[] FLASH_ATTR = JUMP_TABLE_CAL_SHA256;
static const char host_version[] FLASH_ATTR = JUMP_TABLE_HOST_VERSION;

status_t command_status(char **argv)
{
    (void)argv;
    static const char idle[] FLASH_ATTR = "IDLE";
    static const char priming[] FLASH_ATTR = "PRIMING";
    static const char settling[] FLASH_ATTR = "SETTLING";
    static const char exhausting[] FLASH_ATTR = "EXHAUSTING";
    static const char *const names[] FLASH_ATTR = {idle, priming, settling, exhausting};
    reply_str(flash_read_ptr(&names[sequencer_state()]));
    reply_str(FSTR("ANGLE"));
    reply_tenths(servo_angle());
    reply_str(FSTR("VALVE"));
    reply_str(sequencer_valve_supply() ? FSTR("SUPPLY") : FSTR("EXHAUST"));
    return STATUS_OK;
}

status_t command_info(char **argv)
{
    (void)argv;
    reply_str(fw_name);
    reply_str(FSTR("TABLE"));
    reply_hex8(table_crc_at_boot());
    reply_str(FSTR("POINTS"));
    reply_u32(JUMP_TABLE_POINTS);
    reply_str(FSTR("MIN"));
    reply_tenths(JUMP_TABLE_MIN_OBSTACLE_TENTHS);
    reply_str(FSTR("MAX"));
    reply_tenths(JUMP_TABLE_MAX_OBSTACLE_TENTHS);
    reply_str(FSTR("MARGIN"));
    reply_tenths(JUMP_TABLE_MARGIN_TENTHS);
    reply_str(FSTR("SUPPLY"));
    reply_tenths(JUMP_TABLE_SUPPLY_KPA_TENTHS);
    reply_str(FSTR("PAYLOAD"));
    reply_tenths(JUMP_TABLE_PAYLOAD_G_TENTHS);
#ifdef JUMP_TABLE_PRESSURES
    reply_str(FSTR("PRESSURES"));
    reply_u32(JUMP_TABLE_PRESSURES);
    reply_str(FSTR("LOW"));
    reply_tenths(flash_read_u16(&jump_table_pressure[0]));
    reply_str(FSTR("HIGH"));
    reply_tenths(flash_read_u16(&jump_table_pressure[JUMP_TABLE_PRESSURES - 1u]));
#endif
    return STATUS_OK;
}

/* The ROW lines are data before the reply, written straight to the UART. */
status_t command_table(char **argv)
{
    (void)argv;
    if (sequencer_busy()) {
        return STATUS_BUSY; /* a long listing must not delay the sequencer */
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
    reply_u32(JUMP_TABLE_POINTS);
    reply_hex8(table_crc_at_boot());
    return STATUS_OK;
}

status_t command_id(char **argv)
{
    (void)argv;
    reply_str(FSTR("MODEL"));
    reply_str(model);
    reply_str(FSTR("CAL"));
    reply_str(cal_sha);
    reply_str(FSTR("HOST"));
    reply_str(host_version);
    return STATUS_OK;
}

status_t command_pressure(char **argv)
{
    (void)argv;
    uint16_t counts;
    reply_tenths(pressure_read(&counts));
    reply_str(FSTR("ADC"));
    reply_u32(counts);
    return STATUS_OK;
}
