/* Handlers of SET, GET and SAVE. Settings change only when idle, so the
 * timing rules hold for any running sequence. */
#include "command_handlers.h"
#include "hal_flash.h"
#include "parse.h"
#include "reply.h"
#include "sequencer.h"
#include "servo.h"
#include "settings.h"

static status_t reply_setting(setting_t key)
{
    reply_str(settings_name(key));
    reply_u32(settings_get(key));
    return STATUS_OK;
}

/* The key named by argv[1], or SETTING_COUNT after adding the unknown word to the reply. */
static setting_t key_find(char **argv)
{
    setting_t key = settings_find(argv[1]);
    if (key == SETTING_COUNT) {
        reply_ram(argv[1]);
    }
    return key;
}

status_t command_set(char **argv)
{
    setting_t key = key_find(argv);
    uint32_t value;
    if (key == SETTING_COUNT) {
        return STATUS_UNKNOWN;
    }
    if (!parse_uint(argv[2], &value)) {
        return STATUS_SYNTAX_NUMBER;
    }
    if (sequencer_state() != SEQ_IDLE) {
        return STATUS_BUSY;
    }
    switch (settings_set(key, value)) {
    case SETTINGS_OK:
        break;
    case SETTINGS_RANGE:
        return reply_range(settings_min(key), settings_max(key), false);
    case SETTINGS_ORDER:
        return STATUS_CONFLICT_ORDER;
    case SETTINGS_TIMING:
        return STATUS_CONFLICT_TIMING;
    }
    if (key == SETTING_SERVO_MIN_US || key == SETTING_SERVO_MAX_US) {
        servo_move(servo_angle()); /* new pulse scale applies now */
    } else if (servo_angle() < servo_min_angle()) {
        servo_move(servo_min_angle()); /* keep the gate inside the new limits: every */
    } else if (servo_angle() > servo_max_angle()) {
        servo_move(servo_max_angle()); /* settle budget assumes travel within them */
    }
    return reply_setting(key);
}

status_t command_get(char **argv)
{
    setting_t key = key_find(argv);
    return key == SETTING_COUNT ? STATUS_UNKNOWN : reply_setting(key);
}

status_t command_save(char **argv)
{
    (void)argv;
    if (sequencer_state() != SEQ_IDLE) {
        return STATUS_BUSY;
    }
    settings_save();
    return STATUS_OK;
}
