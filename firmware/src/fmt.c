#include "fmt.h"

#include "hal.h"
#include "hal_flash.h"

static char *capture;
static uint8_t capture_size;
static uint8_t *capture_length;

void fmt_capture(char *buf, uint8_t size, uint8_t *length)
{
    capture = buf;
    capture_size = size;
    capture_length = length;
}

void fmt_char(char c)
{
    if (capture == 0) {
        hal_uart_write((uint8_t)c);
    } else if (*capture_length < capture_size) {
        capture[(*capture_length)++] = c;
    }
}

void fmt_str(const char *flash_str)
{
    for (char c; (c = (char)flash_read_u8(flash_str)) != '\0'; flash_str++) {
        fmt_char(c);
    }
}

void fmt_ram(const char *s)
{
    while (*s != '\0') {
        fmt_char(*s++);
    }
}

void fmt_u32(uint32_t value)
{
    char digits[10];
    uint8_t n = 0;
    do {
        digits[n++] = (char)('0' + value % 10u);
        value /= 10u;
    } while (value != 0u);
    while (n != 0u) {
        fmt_char(digits[--n]);
    }
}

void fmt_tenths(uint32_t tenths)
{
    fmt_u32(tenths / 10u);
    fmt_char('.');
    fmt_char((char)('0' + tenths % 10u));
}

void fmt_hex8(uint32_t value)
{
    for (int8_t shift = 28; shift >= 0; shift -= 4) {
        uint8_t nibble = (uint8_t)((value >> shift) & 0xFu);
        fmt_char((char)(nibble < 10u ? '0' + nibble : 'a' - 10 + nibble));
    }
}

void fmt_eol(void) { fmt_char('\n'); }

void fmt_event(uint32_t ms, const char *flash_name)
{
    fmt_str(FSTR("EVT "));
    fmt_u32(ms);
    fmt_char(' ');
    fmt_str(flash_name);
}
