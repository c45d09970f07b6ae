/*
 * Boot and the main loop of the portable core. The platform's main() sets up
 * the hardware, then calls fw_init() once and fw_poll() forever.
 */
#include "fw.h"

#include "commands.h"
#include "events.h"
#include "fmt.h"
#include "hal.h"
#include "hal_flash.h"
#include "protocol.h"
#include "reply.h"
#include "sequencer.h"
#include "settings.h"
#include "table_lookup.h"

#define LED_IDLE_HALF_PERIOD_MS 500u
#define LED_FAULT_HALF_PERIOD_MS 100u

void fw_init(void)
{
    bool settings_valid = settings_load(); /* the servo limits come from here */
    sequencer_init(); /* no supply (the platform drove it LOW at reset), minimum-flow gate */
    protocol_init();
    bool table_valid = table_init();
    fmt_str(FSTR("READY " FW_NAME " " FW_VERSION " TABLE "));
    fmt_hex8(table_crc_at_boot());
    fmt_eol();
    if (hal_reset_was_watchdog()) {
        event_emit(hal_millis(), FSTR("RESET WATCHDOG"));
    }
    if (!settings_valid) {
        event_emit(hal_millis(), FSTR("SETTINGS DEFAULTS"));
    }
    if (!table_valid) {
        event_emit(hal_millis(), FSTR("TABLE BAD"));
    }
}

/* On while a sequence or a manual prime runs; otherwise a heartbeat, fast
 * when the table failed its CRC. */
static void led_update(void)
{
    if (sequencer_state() != SEQ_IDLE) {
        hal_led_set(true);
        return;
    }
    uint32_t half = table_ok() ? LED_IDLE_HALF_PERIOD_MS : LED_FAULT_HALF_PERIOD_MS;
    hal_led_set((hal_millis() / half) & 1u);
}

static void input_take(void)
{
    int16_t byte;
    while ((byte = hal_uart_read()) >= 0) {
        switch (protocol_feed((uint8_t)byte)) {
        case PROTOCOL_LINE:
            commands_execute(protocol_line());
            return; /* one line per pass keeps the sequencer polled */
        case PROTOCOL_TOO_LONG:
            reply_begin();
            reply_print(STATUS_TOO_LONG, 0);
            return;
        case PROTOCOL_PENDING:
            break;
        }
    }
}

#ifdef FW_TEST_HOOKS
static bool hang_requested;

void fw_test_hang_request(void) { hang_requested = true; }
#endif

void fw_poll(void)
{
    if (hal_abort_take()) {
        sequencer_abort();
    }
    input_take();
    sequencer_poll();
    led_update();
    hal_watchdog_kick();
#ifdef FW_TEST_HOOKS
    if (hang_requested) { /* after the pass, so OK HANG went out first */
        hang_requested = false;
        hal_test_hang();
    }
#endif
}
