/* The reply line, printed in one place: "OK <WORD> ..." or "ERR <text> ...". */
#include "reply.h"

#include "fmt.h"
#include "hal_flash.h"

#define STATUS_TEXT(id, text) static const char status_text_##id[] FLASH_ATTR = text;
STATUS_ERRORS(STATUS_TEXT)
#undef STATUS_TEXT

#define STATUS_ROW(id, text) status_text_##id,
static const char *const status_texts[] FLASH_ATTR = {STATUS_ERRORS(STATUS_ROW)};
#undef STATUS_ROW

static char fields[REPLY_FIELDS_MAX];
static uint8_t length;

void reply_begin(void) { length = 0; }

/* The fields go through fmt's formatting into the buffer, not to the UART. */
static void field_begin(void)
{
    fmt_capture(fields, sizeof fields, &length);
    fmt_char(' ');
}

static void field_end(void) { fmt_capture(0, 0u, 0); }

void reply_str(const char *flash_str)
{
    field_begin();
    fmt_str(flash_str);
    field_end();
}

void reply_ram(const char *s)
{
    field_begin();
    fmt_ram(s);
    field_end();
}

void reply_u32(uint32_t value)
{
    field_begin();
    fmt_u32(value);
    field_end();
}

void reply_tenths(uint32_t tenths)
{
    field_begin();
    fmt_tenths(tenths);
    field_end();
}

void reply_hex8(uint32_t value)
{
    field_begin();
    fmt_hex8(value);
    field_end();
}

status_t reply_range(uint32_t lo, uint32_t hi, bool tenths)
{
    if (tenths) {
        reply_tenths(lo);
        reply_tenths(hi);
    } else {
        reply_u32(lo);
        reply_u32(hi);
    }
    return STATUS_RANGE;
}

void reply_print(status_t status, const char *flash_command)
{
    if (status == STATUS_OK) {
        fmt_str(FSTR("OK "));
        char c;
        while ((c = (char)flash_read_u8(flash_command)) != '\0' && c != '?') {
            fmt_char(c);
            flash_command++;
        }
    } else {
        fmt_str(FSTR("ERR "));
        fmt_str(flash_read_ptr(&status_texts[status - 1]));
    }
    for (uint8_t i = 0; i < length; i++) {
        fmt_char(fields[i]);
    }
    fmt_eol();
}
