/*
 * The one reply line per command: a handler adds fields and returns a status;
 * the dispatcher (commands.c) then prints "OK <WORD><fields>" or
 * "ERR <error text><fields>" (status.h), so no handler can print two replies or
 * none. Fields are held in a small buffer until then.
 */
#ifndef REPLY_H
#define REPLY_H

#include <stdbool.h>
#include <stdint.h>

#include "status.h"

/* Longest field text: INFO?'s (107 characters with every number at its widest;
 * 144 with a 2-D table's PRESSURES, LOW and HIGH). */
#define REPLY_FIELDS_MAX 144u

/* Start a new reply (no fields). */
void reply_begin(void);

/* Add one field, preceded by a blank: a flash string, a RAM string (a word
 * echoed from the line), an integer, tenths ("131.2"), eight hex digits. */
void reply_str(const char *flash_str);
void reply_ram(const char *s);
void reply_u32(uint32_t value);
void reply_tenths(uint32_t tenths);
void reply_hex8(uint32_t value);

/* The fields of ERR RANGE (as tenths or as integers); returns STATUS_RANGE. */
status_t reply_range(uint32_t lo, uint32_t hi, bool tenths);

/* Print the reply line: "OK " and `flash_command` up to any '?', or "ERR " and the
 * status's text; then the fields. */
void reply_print(status_t status, const char *flash_command);

#endif /* REPLY_H */
