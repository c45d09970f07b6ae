/* Command dispatch: one `command_<name>` handler per protocol command. */
#ifndef COMMANDS_H
#define COMMANDS_H

/* Execute one complete line; writes exactly one reply line (TABLE? writes
 * its ROW lines first). The line is modified in place. */
void commands_execute(char *line);

#endif /* COMMANDS_H */
