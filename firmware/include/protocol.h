/* Line assembly: bytes in, whole command lines out (docs/PROTOCOL.md). */
#ifndef PROTOCOL_H
#define PROTOCOL_H

#include <stdint.h>

#define PROTOCOL_LINE_MAX 63u

typedef enum {
    PROTOCOL_PENDING,  /* no complete line yet (or a blank line, ignored) */
    PROTOCOL_LINE,     /* protocol_line() holds a complete, trimmed line */
    PROTOCOL_TOO_LONG, /* a line over PROTOCOL_LINE_MAX ended; it was discarded */
} protocol_result_t;

void protocol_init(void);

/* Feed one received byte. CR, LF and CRLF end a line; other control bytes are
 * dropped; leading and trailing blanks are not part of the line. */
protocol_result_t protocol_feed(uint8_t byte);

/* The line completed by the last PROTOCOL_LINE result, NUL-terminated and
 * writable (the parser splits it in place). Valid until the next feed. */
char *protocol_line(void);

#endif /* PROTOCOL_H */
