/* The SOFD gate servo: angle in 0.1 deg -> pulse width, and travel time. */
#ifndef SERVO_H
#define SERVO_H

#include <stdint.h>

/* Command the minimum-flow angle (the lower servo limit). */
void servo_init(void);

/* Command `angle` (0.1 deg, within the servo limits); returns the settle time
 * in ms for the travel from the farthest place the servo may still be: the
 * previous angle, or anywhere on an unfinished move (or, after a reset, anywhere
 * in 0..180 deg until a travel from the far end has passed). */
uint32_t servo_move(uint16_t angle);

/* The angle last commanded, in 0.1 deg. */
uint16_t servo_angle(void);

/* The lower and upper servo limits in 0.1 deg (from the settings). */
uint16_t servo_min_angle(void);
uint16_t servo_max_angle(void);

#endif /* SERVO_H */
