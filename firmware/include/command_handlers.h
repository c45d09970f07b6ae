/* The command_<name> handlers the dispatch table in commands.c calls.
 * argv[0] is the command word; the dispatcher has checked argc. */
#ifndef COMMAND_HANDLERS_H
#define COMMAND_HANDLERS_H

#include <stdint.h>

/* commands_motion.c: everything that moves the valve or the servo */
void command_jump(uint8_t argc, char **argv);
void command_angle(uint8_t argc, char **argv);
void command_prime(uint8_t argc, char **argv);
void command_exhaust(uint8_t argc, char **argv);
void command_abort(uint8_t argc, char **argv);
#ifdef FW_TEST_HOOKS
void command_hang(uint8_t argc, char **argv);
#endif

/* commands_query.c: read-only reports */
void command_status(uint8_t argc, char **argv);
void command_info(uint8_t argc, char **argv);
void command_table(uint8_t argc, char **argv);
void command_id(uint8_t argc, char **argv);

/* commands_settings.c */
void command_set(uint8_t argc, char **argv);
void command_get(uint8_t argc, char **argv);
void command_save(uint8_t argc, char **argv);

#endif /* COMMAND_HANDLERS_H */
