/* Reply lines shared by the command handlers. */
#include "reply.h"

#include "fmt.h"
#include "hal_flash.h"
#include "sequencer.h"

void reply_ok(const char *flash_what)
{
    fmt_str(FSTR("OK "));
    fmt_str(flash_what);
}

void reply_error(const char *flash_code)
{
    fmt_str(FSTR("ERR "));
    fmt_str(flash_code);
    fmt_eol();
}

void reply_range(uint32_t lo, uint32_t hi, bool tenths)
{
    fmt_str(FSTR("ERR RANGE "));
    if (tenths) {
        fmt_tenths(lo);
        fmt_char(' ');
        fmt_tenths(hi);
    } else {
        fmt_u32(lo);
        fmt_char(' ');
        fmt_u32(hi);
    }
    fmt_eol();
}

bool reply_if_busy(void)
{
    if (sequencer_busy()) {
        reply_error(FSTR("BUSY"));
        return true;
    }
    return false;
}

