#include "events.h"

#include <stdbool.h>

#include "fmt.h"

/* One command causes at most two events (JUMP: PRIME and SERVO). */
#define HELD_MAX 4u

typedef struct {
    uint32_t ms;
    const char *name;
    uint16_t angle;
    bool has_angle;
} event_t;

static event_t held[HELD_MAX];
static uint8_t held_count;
static bool holding;

static void print(const event_t *e)
{
    fmt_event(e->ms, e->name);
    if (e->has_angle) {
        fmt_char(' ');
        fmt_tenths(e->angle);
    }
    fmt_eol();
}

static void emit(uint32_t ms, const char *flash_name, bool has_angle, uint16_t angle)
{
    event_t e = {ms, flash_name, angle, has_angle};
    if (holding && held_count < HELD_MAX) {
        held[held_count++] = e;
    } else {
        print(&e); /* never lost: past HELD_MAX (unreachable) it goes out at once */
    }
}

void event_emit(uint32_t ms, const char *flash_name) { emit(ms, flash_name, false, 0u); }

void event_emit_angle(uint32_t ms, const char *flash_name, uint16_t angle)
{
    emit(ms, flash_name, true, angle);
}

void events_hold(void) { holding = true; }

void events_release(void)
{
    holding = false;
    for (uint8_t i = 0; i < held_count; i++) {
        print(&held[i]);
    }
    held_count = 0;
}
