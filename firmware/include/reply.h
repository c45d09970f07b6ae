/* Reply lines shared by the command handlers (docs/PROTOCOL.md). */
#ifndef REPLY_H
#define REPLY_H

#include <stdbool.h>
#include <stdint.h>

/* "OK <what>" without the end of line: the handler appends its fields. */
void reply_ok(const char *flash_what);

/* A whole "ERR <code>" line. */
void reply_error(const char *flash_code);

/* A whole "ERR RANGE <lo> <hi>" line, as tenths or as integers. */
void reply_range(uint32_t lo, uint32_t hi, bool tenths);

/* Replies ERR BUSY and returns true while a JUMP or an abort runs. */
bool reply_if_busy(void);

#endif /* REPLY_H */
