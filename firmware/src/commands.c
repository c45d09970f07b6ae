/*
 * Dispatch of command lines: the first word picks a command_<name> handler
 * (case-insensitive) from the table command_list.h declares, the word count is
 * checked, the handler returns a status, and the one reply line is printed here.
 * Events the handler causes are held until after that line. The handlers live in
 * commands_motion.c, commands_query.c and commands_settings.c.
 */
#include "commands.h"

#include <stdint.h>

#include "command_handlers.h"
#include "events.h"
#include "hal_flash.h"
#include "parse.h"
#include "reply.h"

typedef status_t (*handler_t)(char **argv);

typedef struct {
    const char *name;
    uint8_t words; /* including the command itself */
    handler_t run;
} command_t;

#define COMMAND_NAME(name, words, handler, usage)                                         \
    static const char name_##handler[] FLASH_ATTR = name;
COMMAND_LIST_BUILT(COMMAND_NAME)
#undef COMMAND_NAME

#define COMMAND_ROW(name, words, handler, usage) {name_##handler, words, command_##handler},
static const command_t commands[] FLASH_ATTR = {COMMAND_LIST_BUILT(COMMAND_ROW)};
#undef COMMAND_ROW

#define COMMAND_COUNT (sizeof commands / sizeof commands[0])

/* The table entry whose name is `word`, or 0. */
static const command_t *command_find(const char *word)
{
    for (uint8_t i = 0; i < COMMAND_COUNT; i++) {
        if (parse_word_is(word, flash_read_ptr(&commands[i].name))) {
            return &commands[i];
        }
    }
    return 0;
}

void commands_execute(char *line)
{
    char *argv[PARSE_ARGS_MAX];
    uint8_t argc = parse_split(line, argv);
    const command_t *c = command_find(argv[0]);
    const char *name = 0;
    status_t status;
    reply_begin();
    events_hold();
    if (c == 0) {
        reply_ram(argv[0]);
        status = STATUS_UNKNOWN;
    } else if (argc != flash_read_u8(&c->words)) {
        name = flash_read_ptr(&c->name);
        status = STATUS_SYNTAX_ARGS;
    } else {
        name = flash_read_ptr(&c->name);
        status = ((handler_t)(uintptr_t)flash_read_ptr(&c->run))(argv);
    }
    reply_print(status, name);
    events_release();
}
