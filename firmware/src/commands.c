/*
 * Dispatch of command lines: the first word picks a command_<name> handler
 * (case-insensitive) after the word count is checked. The handlers live in
 * commands_motion.c, commands_query.c and commands_settings.c.
 */
#include "commands.h"

#include <stdint.h>

#include "command_handlers.h"
#include "fmt.h"
#include "hal_flash.h"
#include "parse.h"
#include "reply.h"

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
