/* Tunable timing and servo limits, kept in EEPROM with a version and a CRC. */
#ifndef SETTINGS_H
#define SETTINGS_H

#include <stdbool.h>
#include <stdint.h>

/* The settings, declared once: X(id, key, default, min, max). The enum, the key
 * names, the defaults and bounds (settings.c), the EEPROM image's layout and the
 * host's list of keys (host/board/dictionary.py) all come from this list. The
 * servo limits default to the table's stamp (jump_table.h, included by settings.c).
 * The pressure_* keys describe the supply-pressure sensor (pressure.c): a
 * ratiometric gauge sensor on ADC channel pressure_pin whose output is
 * pressure_zero_mv at 0 kPa and pressure_full_mv at pressure_full_kpa, both in mV
 * at a 5.000 V supply (defaults: the common 0.5-4.5 V, 0-700 kPa part); each
 * reading averages pressure_samples conversions. */
#define SETTING_LIST(X)                                                                    \
    X(PRIME_MS, "prime_ms", 1000u, 10u, 10000u)                                            \
    X(PRIME_TIMEOUT_MS, "prime_timeout_ms", 3000u, 100u, 20000u)                           \
    X(SETTLE_BASE_MS, "settle_base_ms", 50u, 0u, 2000u)                                    \
    X(SETTLE_MS_PER_DEG, "settle_ms_per_deg", 3u, 0u, 50u)                                 \
    X(EXHAUST_MS, "exhaust_ms", 500u, 10u, 10000u)                                         \
    X(SERVO_MIN_US, "servo_min_us", 500u, 400u, 2600u)                                     \
    X(SERVO_MAX_US, "servo_max_us", 2400u, 400u, 2600u)                                    \
    X(SERVO_MIN_DEG, "servo_min_deg", JUMP_TABLE_SERVO_MIN_DEG, 0u, 180u)                  \
    X(SERVO_MAX_DEG, "servo_max_deg", JUMP_TABLE_SERVO_MAX_DEG, 0u, 180u)                  \
    X(PRESSURE_PIN, "pressure_pin", 0u, 0u, 7u)                                            \
    X(PRESSURE_ZERO_MV, "pressure_zero_mv", 500u, 0u, 5000u)                               \
    X(PRESSURE_FULL_MV, "pressure_full_mv", 4500u, 0u, 5000u)                              \
    X(PRESSURE_FULL_KPA, "pressure_full_kpa", 700u, 1u, 2000u)                             \
    X(PRESSURE_SAMPLES, "pressure_samples", 16u, 1u, 64u)

typedef enum {
#define SETTING_ENUM(id, key, fallback, lo, hi) SETTING_##id,
    SETTING_LIST(SETTING_ENUM)
#undef SETTING_ENUM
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
