/* The command_<name> handlers, one per row of command_list.h. argv[0] is the
 * command word; the dispatcher has checked the word count. A handler adds its
 * reply's fields (reply.h) and returns a status; it never prints the reply. */
#ifndef COMMAND_HANDLERS_H
#define COMMAND_HANDLERS_H

#include "command_list.h"
#include "status.h"

#define COMMAND_PROTOTYPE(name, words, handler, usage) status_t command_##handler(char **argv);
COMMAND_LIST_BUILT(COMMAND_PROTOTYPE)
#undef COMMAND_PROTOTYPE

/* The end of every JUMP (1-D in commands_motion.c, 2-D in supply.c): ERR LIMIT
 * when `angle` is outside the servo limits, else the reply's OBSTACLE TARGET
 * ANGLE fields and the sequence started. */
#include <stdint.h>
status_t jump_start(uint32_t obstacle, uint16_t target, uint16_t angle);

#endif /* COMMAND_HANDLERS_H */
