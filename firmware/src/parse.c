#include "parse.h"

#include "hal_flash.h"

uint8_t parse_split(char *line, char *words[PARSE_ARGS_MAX])
{
    uint8_t count = 0;
    while (*line != '\0') {
        if (*line == ' ') {
            *line++ = '\0';
            continue;
        }
        if (count == PARSE_ARGS_MAX) {
            return PARSE_ARGS_MAX + 1u;
        }
        words[count++] = line;
        while (*line != '\0' && *line != ' ') {
            line++;
        }
    }
    return count;
}

static char upper(char c) { return (c >= 'a' && c <= 'z') ? (char)(c - 'a' + 'A') : c; }

bool parse_word_is(const char *word, const char *flash_word)
{
    for (;; word++, flash_word++) {
        char want = (char)flash_read_u8(flash_word);
        if (upper(*word) != upper(want)) {
            return false;
        }
        if (want == '\0') {
            return true;
        }
    }
}

/* Accumulate decimal digits, saturating at PARSE_NUMBER_CAP. Returns the
 * position after the digits, or 0 when there was no digit. */
static const char *digits_read(const char *p, uint32_t *value)
{
    const char *start = p;
    for (; *p >= '0' && *p <= '9'; p++) {
        uint32_t next = *value * 10u + (uint32_t)(*p - '0');
        *value = (*value > PARSE_NUMBER_CAP / 10u || next > PARSE_NUMBER_CAP) ? PARSE_NUMBER_CAP
                                                                                : next;
    }
    return p == start ? 0 : p;
}

bool parse_uint(const char *word, uint32_t *value)
{
    *value = 0;
    const char *end = digits_read(word, value);
    return end != 0 && *end == '\0';
}

bool parse_tenths(const char *word, uint32_t *tenths)
{
    uint32_t whole = 0;
    const char *p = digits_read(word, &whole);
    if (p == 0) {
        return false;
    }
    uint32_t frac = 0;
    if (*p == '.') {
        p++;
        if (*p < '0' || *p > '9') {
            return false;
        }
        frac = (uint32_t)(*p++ - '0');
    }
    if (*p != '\0') {
        return false;
    }
    *tenths = whole >= PARSE_NUMBER_CAP / 10u ? PARSE_NUMBER_CAP : whole * 10u + frac;
    return true;
}
