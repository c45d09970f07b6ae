/* Reply formatting straight to the UART: integers, 0.1 fixed point, hex.
 * No printf, which would cost more flash than the rest of the firmware. */
#ifndef FMT_H
#define FMT_H

#include <stdint.h>

void fmt_char(char c);
/* Send what follows into `buf` (at most `size` bytes, `*length` counting them)
 * instead of the UART, until called with a NULL `buf`: how a reply's fields are
 * held until the whole line is known (reply.c). Past `size` bytes are dropped. */
void fmt_capture(char *buf, uint8_t size, uint8_t *length);
/* A string kept in flash (FSTR("...") or a FLASH_ATTR array). */
void fmt_str(const char *flash_str);
/* A string in RAM (for example a word echoed from the received line). */
void fmt_ram(const char *s);
void fmt_u32(uint32_t value);
/* Tenths as "<int>.<digit>", e.g. 1312 -> "131.2". */
void fmt_tenths(uint32_t tenths);
/* Eight lower-case hex digits. */
void fmt_hex8(uint32_t value);
void fmt_eol(void);
/* Starts an event line: "EVT <ms> <name>"; `ms` is when the event happened. */
void fmt_event(uint32_t ms, const char *flash_name);

#endif /* FMT_H */
