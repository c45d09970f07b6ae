#include "protocol.h"

#include <stdbool.h>

static char line[PROTOCOL_LINE_MAX + 1u];
static uint8_t length;
static bool overflow;

void protocol_init(void)
{
    length = 0;
    overflow = false;
}

static protocol_result_t line_end(void)
{
    protocol_result_t result = PROTOCOL_PENDING;
    if (overflow) {
        result = PROTOCOL_TOO_LONG;
    } else {
        while (length != 0u && line[length - 1u] == ' ') {
            length--;
        }
        if (length != 0u) {
            result = PROTOCOL_LINE;
        }
    }
    line[length] = '\0';
    length = 0;
    overflow = false;
    return result;
}

protocol_result_t protocol_feed(uint8_t byte)
{
    if (byte == '\r' || byte == '\n') {
        return line_end(); /* CRLF: the LF then ends a blank line, ignored */
    }
    if (byte < 0x20u || byte == 0x7Fu || (byte == ' ' && length == 0u)) {
        return PROTOCOL_PENDING;
    }
    if (length == PROTOCOL_LINE_MAX) {
        overflow = true;
    } else {
        line[length++] = (char)byte;
    }
    return PROTOCOL_PENDING;
}

char *protocol_line(void) { return line; }
