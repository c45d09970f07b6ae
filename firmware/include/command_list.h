/*
 * The protocol's commands, declared once: X(name, words, handler, usage)
 *
 *   name     the command word as received ("STATUS?"); its OK reply repeats the
 *            word without the '?' ("OK STATUS ...")
 *   words    how many words the line has, the command word included
 *   handler  command_<handler>() in commands_*.c: checks the arguments, acts, adds
 *            the reply's fields and returns a status; commands.c prints the reply
 *   usage    the arguments, as the host shows them
 *
 * Everything else is derived from this list: the dispatch table and its length
 * (commands.c), the handler prototypes (command_handlers.h), the host's command
 * list (host/board/dictionary.py) and the fuzzer's dictionary
 * (benchmarks/fuzz_firmware.py). Adding a command is a row here plus its handler.
 */
#ifndef COMMAND_LIST_H
#define COMMAND_LIST_H

#define COMMAND_LIST(X)                                                                    \
    X("JUMP", 2, jump, "<obstacle_mm>")                                                    \
    X("ANGLE", 2, angle, "<deg>")                                                          \
    X("PRIME", 1, prime, "")                                                               \
    X("EXHAUST", 1, exhaust, "")                                                           \
    X("ABORT", 1, abort, "")                                                               \
    X("STATUS?", 1, status, "")                                                            \
    X("INFO?", 1, info, "")                                                                \
    X("TABLE?", 1, table, "")                                                              \
    X("ID?", 1, id, "")                                                                    \
    X("SET", 3, set, "<key> <value>")                                                      \
    X("GET", 2, get, "<key>")                                                              \
    X("SAVE", 1, save, "")                                                                 \
    X("PRESSURE?", 1, pressure, "")

/* Built with -DFW_TEST_HOOKS only (the host simulator, the fault tests): HANG stops
 * the main loop for good, so the watchdog must reset the MCU. */
#define COMMAND_LIST_TEST(X) X("HANG", 1, hang, "")

#ifdef FW_TEST_HOOKS
#define COMMAND_LIST_BUILT(X) COMMAND_LIST(X) COMMAND_LIST_TEST(X)
#else
#define COMMAND_LIST_BUILT(X) COMMAND_LIST(X)
#endif

#endif /* COMMAND_LIST_H */
