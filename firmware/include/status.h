/*
 * How a command line ends: STATUS_OK, or one of the errors, each printed in one
 * place (reply.c) as "ERR <text>[ <detail>]". X(id, text); the host reads this
 * list (host/board/dictionary.py) and docs/PROTOCOL.md documents every entry.
 */
#ifndef STATUS_H
#define STATUS_H

#define STATUS_ERRORS(X)                                                                   \
    X(SYNTAX_NUMBER, "SYNTAX NUMBER")                                                      \
    X(SYNTAX_ARGS, "SYNTAX ARGS")                                                          \
    X(UNKNOWN, "UNKNOWN")                                                                  \
    X(RANGE, "RANGE")                                                                      \
    X(BUSY, "BUSY")                                                                        \
    X(TOO_LONG, "TOO_LONG")                                                                \
    X(LIMIT, "LIMIT")                                                                      \
    X(TABLE_CRC, "TABLE CRC")                                                              \
    X(CONFLICT_ORDER, "CONFLICT ORDER")                                                    \
    X(CONFLICT_TIMING, "CONFLICT TIMING")                                                  \
    X(PRESSURE_LOW, "PRESSURE LOW")

typedef enum {
    STATUS_OK,
#define STATUS_ENUM(id, text) STATUS_##id,
    STATUS_ERRORS(STATUS_ENUM)
#undef STATUS_ENUM
} status_t;

#endif /* STATUS_H */
