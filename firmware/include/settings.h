/* Tunable timing and servo limits, kept in EEPROM with a version and a CRC. */
#ifndef SETTINGS_H
#define SETTINGS_H

#include <stdbool.h>
#include <stdint.h>

typedef enum {
    SETTING_PRIME_MS,
    SETTING_PRIME_TIMEOUT_MS,
    SETTING_SETTLE_BASE_MS,
    SETTING_SETTLE_MS_PER_DEG,
    SETTING_EXHAUST_MS,
    SETTING_SERVO_MIN_US,
    SETTING_SERVO_MAX_US,
    SETTING_SERVO_MIN_DEG,
    SETTING_SERVO_MAX_DEG,
    SETTING_COUNT
} setting_t;

typedef enum {
    SETTINGS_OK,
    SETTINGS_RANGE,    /* outside the key's own bounds */
    SETTINGS_ORDER,    /* a min would not stay below its max */
    SETTINGS_TIMING,   /* the priming timeout could no longer be kept */
} settings_result_t;

#define SETTINGS_VERSION 1u

/* Load from EEPROM; false when defaults had to be used (bad version/CRC/value). */
bool settings_load(void);
void settings_save(void);

uint16_t settings_get(setting_t key);
settings_result_t settings_set(setting_t key, uint32_t value);

/* The key with this (case-insensitive) name, or SETTING_COUNT when unknown. */
setting_t settings_find(const char *name);
const char *settings_name(setting_t key); /* flash string */
uint16_t settings_min(setting_t key);
uint16_t settings_max(setting_t key);

/* Longest servo travel time the settings allow (full range), in ms. */
uint32_t settings_settle_max_ms(void);

#endif /* SETTINGS_H */
