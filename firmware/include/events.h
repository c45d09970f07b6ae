/*
 * EVT lines. An event carries the ms of the action it reports, taken when the
 * action happened. While a command runs its events are held, so they follow
 * the command's reply line (the reply is printed after the handler returns).
 */
#ifndef EVENTS_H
#define EVENTS_H

#include <stdint.h>

/* "EVT <ms> <name>", or "EVT <ms> <name> <angle>" (tenths) for the _angle form. */
void event_emit(uint32_t ms, const char *flash_name);
void event_emit_angle(uint32_t ms, const char *flash_name, uint16_t angle);

/* "EVT <ms> <name> <value>" for any value in tenths (a pressure in 0.1 kPa). */
#define event_emit_tenths event_emit_angle

/* Hold events from now on; release prints the held ones, in order. */
void events_hold(void);
void events_release(void);

#endif /* EVENTS_H */
