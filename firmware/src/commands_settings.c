/* Handlers of SET, GET and SAVE. Settings change only when idle, so the
 * timing rules hold for any running sequence. */
#include "command_handlers.h"
#include "fmt.h"
#include "hal_flash.h"
#include "parse.h"
#include "reply.h"
#include "sequencer.h"
#include "servo.h"
#include "settings.h"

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

void command_set(uint8_t argc, char **argv)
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
        } else if (servo_angle() < servo_min_angle()) {
            servo_move(servo_min_angle()); /* keep the gate inside the new limits: every */
        } else if (servo_angle() > servo_max_angle()) {
            servo_move(servo_max_angle()); /* settle budget assumes travel within them */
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

void command_get(uint8_t argc, char **argv)
{
    (void)argc;
    setting_t key = key_find(argv);
    if (key != SETTING_COUNT) {
        reply_setting(FSTR("GET "), key);
    }
}

void command_save(uint8_t argc, char **argv)
{
    (void)argc;
    (void)argv;
    if (!refuse_unless_idle()) {
        settings_save();
        reply_ok(FSTR("SAVE"));
        fmt_eol();
    }
}
