/* Splitting a command line into words and reading its numbers. */
#ifndef PARSE_H
#define PARSE_H

#include <stdbool.h>
#include <stdint.h>

#define PARSE_ARGS_MAX 4u
#define PARSE_NUMBER_CAP 9999999UL /* larger inputs saturate here (then fail range) */

/* Split `line` in place on blanks into at most PARSE_ARGS_MAX words.
 * Returns the word count, or PARSE_ARGS_MAX + 1 when there are more. */
uint8_t parse_split(char *line, char *words[PARSE_ARGS_MAX]);

/* Case-insensitive comparison of a received word with a flash string. */
bool parse_word_is(const char *word, const char *flash_word);

/* Unsigned decimal with at most one fractional digit, in tenths
 * ("120" -> 1200, "87.3" -> 873). False on anything else. */
bool parse_tenths(const char *word, uint32_t *tenths);

/* Unsigned decimal integer. False on anything else. */
bool parse_uint(const char *word, uint32_t *value);

#endif /* PARSE_H */
